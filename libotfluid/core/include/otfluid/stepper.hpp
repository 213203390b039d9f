// The Gallouët–Mérigot time step, header-only. The stepper always holds a state and the OT solve at it:
// constructing it solves at the initial positions, and one step k -> k+1 (docs/math.md, eq. (S1)-(S2)) is
//   v_{k+1} = v_k + dt (g + (c_i − x_i) / (ε² ρ_i))      c_i the centroids of the solve at x_k
//   x_{k+1} = x_k + dt v_{k+1}                            (symplectic Euler)
//   walls reflect (mirrored position, normal velocity × −restitution)
//   solve the OT at x_{k+1}, warm-started from the weights at x_k
// Each phase is timed into the StepReport's profile.
#pragma once

#include <array>
#include <chrono>
#include <cmath>
#include <concepts>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/names.hpp"
#include "otfluid/ot_solver.hpp"

namespace otfluid {

// Everything a step needs that does not change during a run.
struct StepperDef {
    Box box;
    bool free_surface = false;            // the fluid does not fill the box: cells are cut by their disks
    Vec2 gravity{0.0, -9.81};
    double epsilon = 0.01;                // spring length scale ε
    double dt = 0.002;
    std::vector<double> densities{1.0};   // per fluid; one entry: a single fluid (no per-fluid work)
    std::vector<double> target_areas;     // per particle, absolute areas λ_i
    double restitution = 0.5;             // walls: normal velocity multiplied by −restitution
    SolverDef solver;                     // how every OT solve is done
};

// The OT problem every solve of a stepper with this definition poses (for a solve outside the stepper).
inline OtDef ot_def(const StepperDef& def, bool keep_boundaries = false) {
    OtDef ot;
    ot.box = def.box;
    ot.free_surface = def.free_surface;
    ot.keep_boundaries = keep_boundaries;
    ot.solver = def.solver;
    return ot;
}

// The full state; together with StepperDef it determines the rest of the run bit for bit. Everything in
// State is dumped (otfluid/state_io.hpp), which is what lets a run resume from a dump: a new field is
// listed in visit_state_fields below, and the dump code checks at compile time that every field is.
struct State {
    std::vector<Vec2> positions;
    std::vector<Vec2> velocities;
    std::vector<int> fluid;               // per particle, 0-based (all 0 with one fluid)
    std::vector<double> weights;          // of the solve at `positions` (or its warm start); empty: cold start
    long step = 0;
    double time = 0.0;
};

// Every field of State with its name in a dump: v(column, field) for a per-particle vector of numbers,
// v(column_x, column_y, field) for one of Vec2, v(name, field) for a scalar (a "# name=value" line).
template <class S, class Visitor>
    requires std::same_as<std::remove_const_t<S>, State>
constexpr void visit_state_fields(S& state, Visitor&& v) {
    v("fluid", state.fluid);
    v("x", "y", state.positions);
    v("vx", "vy", state.velocities);
    v("weight", state.weights);
    v("step", state.step);
    v("time", state.time);
}

// What a step is asked to produce besides the next state.
struct StepOptions {
    bool keep_boundaries = false;         // the solve at the new positions keeps cell boundaries (pictures)
};

// Where a step's time went, in milliseconds; `solve` breaks solve_ms down (OtProfile).
struct StepProfile {
    double integrate_ms = 0.0;
    double walls_ms = 0.0;
    double solve_ms = 0.0;
    OtProfile solve;
};

enum class StepStatus { ok, solve_failed, non_finite, left_box };
inline constexpr std::array<EnumName<StepStatus>, 4> step_status_names{{{StepStatus::ok, "ok"},
                                                                         {StepStatus::solve_failed, "solve_failed"},
                                                                         {StepStatus::non_finite, "non_finite"},
                                                                         {StepStatus::left_box, "left_box"}}};
constexpr std::span<const EnumName<StepStatus>> names_of(StepStatus) { return step_status_names; }
constexpr std::string_view kind_of(StepStatus) { return "step status"; }

struct [[nodiscard]] StepReport {
    StepStatus status = StepStatus::ok;
    std::string message;                  // why the step failed; empty when ok
    long step = 0;                        // the step the state is at after this report (its index k)
    double time = 0.0;                    // and its time k dt
    StepProfile profile;

    bool ok() const { return status == StepStatus::ok; }
};

// Energies of a state and its solve (docs/math.md, eq. (S3)): kinetic Σ ½ρ_iλ_i|v_i|², potential
// −Σ ρ_iλ_i g·(x_i − x_ref) (= Σ ρ_iλ_i|g|(y_i − y_min) for downward gravity) and spring
// Σ ∫_{C_i}|x − x_i|² dx / (2ε²).
struct Energies {
    double kinetic = 0.0;
    double potential = 0.0;
    double spring = 0.0;
    double total() const { return kinetic + potential + spring; }
};

class Stepper {
public:
    // Checks the definition against the state (otfluid::Error on a mismatch) and solves the OT at the
    // initial positions; a solve that failed is in initial_report() and makes step() fail at once.
    Stepper(StepperDef def, State state, const StepOptions& options = {})
        : def_(std::move(def)), state_(std::move(state)) {
        const std::size_t n = state_.positions.size();
        if (n == 0) throw Error("stepper: no particles");
        if (state_.velocities.size() != n || def_.target_areas.size() != n)
            throw Error("stepper: positions, velocities and target areas differ in size");
        if (def_.densities.empty()) throw Error("stepper: no fluid densities");
        if (state_.fluid.empty()) state_.fluid.assign(n, 0);
        if (state_.fluid.size() != n) throw Error("stepper: the fluid index list differs in size from the positions");
        for (const int f : state_.fluid)
            if (f < 0 || static_cast<std::size_t>(f) >= def_.densities.size())
                throw Error("stepper: fluid index " + std::to_string(f) + " has no density");
        if (!(def_.dt > 0.0) || !(def_.epsilon > 0.0)) throw Error("stepper: dt and epsilon must be positive");
        initial_report_.step = state_.step;
        initial_report_.time = state_.time;
        const auto start = Clock::now();
        solve_ = solver_.solve(state_.positions, def_.target_areas, ot_def(def_, options.keep_boundaries), state_.weights);
        initial_report_.profile.solve_ms = milliseconds_since(start);
        initial_report_.profile.solve = solve_.profile;
        if (solve_.converged()) {
            state_.weights = solve_.weights;
        } else {
            initial_report_.status = StepStatus::solve_failed;
            initial_report_.message = solve_failure(solve_, state_.step);
        }
    }

    const StepperDef& def() const { return def_; }
    const State& state() const { return state_; }
    // The OT solve at state().positions.
    const OtResult& solve() const { return solve_; }
    // The report of the solve made by the constructor (step state().step at construction).
    const StepReport& initial_report() const { return initial_report_; }

    double density_of(std::size_t i) const {
        return def_.densities.size() == 1 ? def_.densities[0] : def_.densities[static_cast<std::size_t>(state_.fluid[i])];
    }
    double mass_of(std::size_t i) const { return density_of(i) * def_.target_areas[i]; }

    // Advances from x_k to x_{k+1} and solves there. On failure the state stays at x_k with its solve,
    // the report says why, and every later step fails the same way.
    StepReport step(const StepOptions& options = {}) {
        StepReport report;
        report.step = state_.step + 1;
        report.time = static_cast<double>(report.step) * def_.dt;
        if (!solve_.converged()) {
            report.status = StepStatus::solve_failed;
            report.message = solve_failure(solve_, state_.step);
            return report;
        }

        auto start = Clock::now();
        const std::size_t n = state_.positions.size();
        std::vector<Vec2> positions = state_.positions;
        std::vector<Vec2> velocities = state_.velocities;
        const double dt = def_.dt;
        const double inverse_eps2 = 1.0 / (def_.epsilon * def_.epsilon);
        const bool one_fluid = def_.densities.size() == 1;
        const double spring_one_fluid = inverse_eps2 / def_.densities[0];
        for (std::size_t i = 0; i < n; ++i) {
            const double spring = one_fluid ? spring_one_fluid : inverse_eps2 / density_of(i);
            const Vec2 pull = solve_.diagram.cells[i].centroid - positions[i];
            velocities[i] += dt * (def_.gravity + spring * pull);
            positions[i] += dt * velocities[i];
        }
        report.profile.integrate_ms = milliseconds_since(start);

        start = Clock::now();
        for (std::size_t i = 0; i < n; ++i) {
            if (!std::isfinite(positions[i].x) || !std::isfinite(positions[i].y) || !std::isfinite(velocities[i].x) ||
                !std::isfinite(velocities[i].y)) {
                report.status = StepStatus::non_finite;
                report.message = "particle " + std::to_string(i) + " has a non-finite position or velocity";
                return report;
            }
            if (!reflect_at_walls(positions[i], velocities[i])) {
                report.status = StepStatus::left_box;
                report.message = "particle " + std::to_string(i) +
                                 " moved more than a box size in one step (the time step is too large)";
                return report;
            }
        }
        report.profile.walls_ms = milliseconds_since(start);

        start = Clock::now();
        OtResult next = solver_.solve(positions, def_.target_areas, ot_def(def_, options.keep_boundaries), state_.weights);
        report.profile.solve_ms = milliseconds_since(start);
        report.profile.solve = next.profile;
        if (!next.converged()) {
            report.status = StepStatus::solve_failed;
            report.message = solve_failure(next, report.step);
            return report;
        }
        state_.positions = std::move(positions);
        state_.velocities = std::move(velocities);
        state_.weights = next.weights;
        state_.step = report.step;
        state_.time = report.time;
        solve_ = std::move(next);
        return report;
    }

    Energies energies() const {
        Energies e;
        // Potential −m g·(x − x_ref) about the box corner lowest along g, so it is ≥ 0; with g = (0, −|g|)
        // it is m |g| (y − y_min).
        const Vec2 g = def_.gravity;
        const Vec2 reference{g.x < 0.0 ? def_.box.min.x : def_.box.max.x, g.y < 0.0 ? def_.box.min.y : def_.box.max.y};
        const double inverse_2eps2 = 0.5 / (def_.epsilon * def_.epsilon);
        for (std::size_t i = 0; i < state_.positions.size(); ++i) {
            const double mass = mass_of(i);
            e.kinetic += 0.5 * mass * squared_norm(state_.velocities[i]);
            e.potential -= mass * dot(g, state_.positions[i] - reference);
            e.spring += solve_.diagram.cells[i].second_moment * inverse_2eps2;
        }
        return e;
    }

    // The centre of mass Σ m_i x_i / Σ m_i, masses ρ_i λ_i.
    Vec2 centre_of_mass() const {
        double mass = 0.0;
        Vec2 moment;
        for (std::size_t i = 0; i < state_.positions.size(); ++i) {
            mass += mass_of(i);
            moment += mass_of(i) * state_.positions[i];
        }
        return moment / mass;
    }

private:
    using Clock = std::chrono::steady_clock;
    static double milliseconds_since(Clock::time_point start) {
        return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    }

    static std::string solve_failure(const OtResult& solve, long step) {
        return "the OT solve at step " + std::to_string(step) + " " + std::string(to_string(solve.status)) + ": " +
               solve.reason;
    }

    // Mirror across the wall once; false if the particle is still outside (it moved more than a box).
    bool reflect_at_walls(Vec2& p, Vec2& v) const {
        const Box& b = def_.box;
        const double r = def_.restitution;
        if (p.x < b.min.x) { p.x = 2.0 * b.min.x - p.x; v.x = -r * v.x; }
        else if (p.x > b.max.x) { p.x = 2.0 * b.max.x - p.x; v.x = -r * v.x; }
        if (p.y < b.min.y) { p.y = 2.0 * b.min.y - p.y; v.y = -r * v.y; }
        else if (p.y > b.max.y) { p.y = 2.0 * b.max.y - p.y; v.y = -r * v.y; }
        return b.contains(p);
    }

    StepperDef def_;
    State state_;
    OtSolver solver_;
    OtResult solve_;
    StepReport initial_report_;
};

}  // namespace otfluid
