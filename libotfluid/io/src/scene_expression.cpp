// Initial velocities as expressions in x and y, parsed and evaluated by muparser (Debian's libmuparser-dev;
// docs/scenes.md, "Initial velocity" lists the functions and constants). The only file that sees muparser.
#include <cmath>
#include <string>
#include <vector>

#include <muParser.h>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "scene_internal.hpp"

namespace otfluid::detail {

namespace {

// One component: x and y bound to `position`, the constants pi and e besides muparser's _pi and _e.
class Component {
public:
    explicit Component(const std::string& expression) {
        parser_.DefineVar("x", &x_);
        parser_.DefineVar("y", &y_);
        parser_.DefineConst("pi", 3.14159265358979323846);
        parser_.DefineConst("e", 2.71828182845904523536);
        parser_.SetExpr(expression);
    }
    double at(Vec2 p) {
        x_ = p.x;
        y_ = p.y;
        return parser_.Eval();
    }
    int results() { return parser_.GetNumResults(); }

private:
    double x_ = 0.0;
    double y_ = 0.0;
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

std::string velocity_error(const VelocityDef& velocity) {
    for (const auto& [name, expression] : {std::pair{"x", &velocity.x}, std::pair{"y", &velocity.y}}) {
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
        } catch (const mu::Parser::exception_type& e) {
            return component + " " + quoted + ": " + reason(e);
        }
    }
    return {};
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
