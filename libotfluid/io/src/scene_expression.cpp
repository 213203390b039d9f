// Initial velocities as expressions in x and y, and a time-dependent gravity as expressions in t, parsed and
// evaluated by muparser (Debian's libmuparser-dev; docs/scenes.md, "Initial velocity" lists the functions
// and constants). The only file that sees muparser.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <muParser.h>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "scene_internal.hpp"

namespace otfluid::detail {

namespace {

// One component: x, y and t bound to its variables, the constants pi and e besides muparser's _pi and _e.
// Every expression may name all three; which of them it may use is checked apart (uses).
class Component {
public:
    explicit Component(const std::string& expression) {
        parser_.DefineVar("x", &x_);
        parser_.DefineVar("y", &y_);
        parser_.DefineVar("t", &t_);
        parser_.DefineConst("pi", 3.14159265358979323846);
        parser_.DefineConst("e", 2.71828182845904523536);
        parser_.SetExpr(expression);
    }
    double at(Vec2 p) {
        x_ = p.x;
        y_ = p.y;
        return parser_.Eval();
    }
    double at_time(double t) {
        t_ = t;
        return parser_.Eval();
    }
    int results() { return parser_.GetNumResults(); }
    bool uses(const std::string& variable) const { return parser_.GetUsedVar().count(variable) > 0; }

private:
    double x_ = 0.0;
    double y_ = 0.0;
    double t_ = 0.0;
    mu::Parser parser_;
};

std::string reason(const mu::Parser::exception_type& e) {
    std::string message = e.GetMsg();
    // muparser ends its messages with a full stop; ours go on.
    if (!message.empty() && message.back() == '.') message.pop_back();
    return message;
}

}  // namespace

// The longest expression read: far beyond any formula of x and y, and short enough to quote in a message.
constexpr std::size_t max_expression_length = 4096;

namespace {

// Why a key's two components (x, y) cannot be evaluated as expressions in `allowed` (the other variables
// of x, y, t refused by name), or "".
std::string components_error(const std::string& x, const std::string& y, const std::vector<std::string>& allowed) {
    for (const auto& [name, expression] : {std::pair{"x", &x}, std::pair{"y", &y}}) {
        const std::string component = std::string("its ") + name + " component";
        if (expression->find_first_not_of(" \t") == std::string::npos) return component + " is empty";
        if (expression->size() > max_expression_length)
            return component + " has " + std::to_string(expression->size()) + " characters, more than the " +
                   std::to_string(max_expression_length) + " an expression may have";
        // muparser reads up to the first NUL, and a message would end there: no control character is read.
        for (std::size_t k = 0; k < expression->size(); ++k)
            if (const auto c = static_cast<unsigned char>((*expression)[k]); c < 0x20 && c != '\t')
                return component + " holds the control character " + quoted_string(std::string(1, static_cast<char>(c))) +
                       " at character " + std::to_string(k + 1);
        std::string quoted = "\"";
        quoted += elided(*expression);
        quoted += '"';
        try {
            Component parsed(*expression);
            (void)parsed.at(Vec2{});
            // "1, 2" is muparser's list of two results, of which it would keep the last.
            if (const int results = parsed.results(); results != 1)
                return component + " " + quoted + " is a list of " + std::to_string(results) +
                       " values (a comma separates them); give one expression per component";
            for (const std::string variable : {"x", "y", "t"}) {
                if (!parsed.uses(variable) || std::find(allowed.begin(), allowed.end(), variable) != allowed.end()) continue;
                std::string names;
                for (const std::string& a : allowed) names += (names.empty() ? "" : " and ") + a;
                return component + " " + quoted + " names " + variable + ": this key's expressions are in " + names +
                       " only";
            }
        } catch (const mu::Parser::exception_type& e) {
            return component + " " + quoted + ": " + reason(e);
        }
    }
    return {};
}

}  // namespace

std::string velocity_error(const VelocityDef& velocity) { return components_error(velocity.x, velocity.y, {"x", "y"}); }

std::string gravity_error(const GravityExpressions& gravity) {
    if (gravity.empty()) return {};
    if (std::string why = components_error(gravity.x, gravity.y, {"t"}); !why.empty()) return why;
    const Vec2 g0 = evaluate_gravity(gravity, 0.0);
    if (!std::isfinite(g0.x) || !std::isfinite(g0.y)) return "its value at t = 0, " + vec_text(g0) + ", is not finite";
    return {};
}

bool depends_on_time(const GravityExpressions& gravity) {
    if (gravity.empty()) return false;
    try {
        return Component(gravity.x).uses("t") || Component(gravity.y).uses("t");
    } catch (const mu::Parser::exception_type&) {
        return false;   // gravity_error reports it
    }
}

Vec2 evaluate_gravity(const GravityExpressions& gravity, double t) {
    try {
        Component x(gravity.x);
        Component y(gravity.y);
        return {x.at_time(t), y.at_time(t)};
    } catch (const mu::Parser::exception_type& e) {
        throw Error("simulation.gravity at t = " + number_text(t) + ": " + reason(e));
    }
}

BodyForce gravity_change(const GravityExpressions& gravity, Vec2 constant_part) {
    // A parser per call: Stepper copies share the function, and a call costs microseconds against a
    // step's solve of milliseconds. A gravity that is not finite at some t makes the positions so, which the
    // step reports (StepStatus::non_finite) instead of throwing out of it.
    return [gravity, constant_part](double t, std::span<const Vec2>, std::span<Vec2> accelerations) {
        Vec2 g{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
        try {
            g = evaluate_gravity(gravity, t);
        } catch (const Error&) {
        }
        const Vec2 change = g - constant_part;
        for (Vec2& a : accelerations) a += change;
    };
}

std::vector<Vec2> evaluate_velocity(const VelocityDef& velocity, std::span<const Vec2> positions,
                                    const std::string& where) {
    std::vector<Vec2> velocities(positions.size());
    try {
        Component x(velocity.x);
        Component y(velocity.y);
        for (std::size_t i = 0; i < positions.size(); ++i) {
            velocities[i] = {x.at(positions[i]), y.at(positions[i])};
            if (!std::isfinite(velocities[i].x) || !std::isfinite(velocities[i].y))
                throw Error(where + ": [" + number_text(velocities[i].x) + ", " + number_text(velocities[i].y) +
                            "] at the particle at " + vec_text(positions[i]) + ": an initial velocity must be finite");
        }
    } catch (const mu::Parser::exception_type& e) {
        throw Error(where + ": " + reason(e));
    }
    return velocities;
}

}  // namespace otfluid::detail
