// The Gallouët–Mérigot time step, header-only. The stepper always holds a state and the OT solve at it:
// constructing it solves at the initial positions, and one step k -> k+1 (docs/math.md, eq. (S1)-(S2)) is
//   v_{k+1} = v_k + dt (g + (c_i − x_i) / (ε² ρ_i))      c_i the centroids of the solve at x_k
//   x_{k+1} = x_k + dt v_{k+1}                            (symplectic Euler)
//   walls reflect (mirrored position, normal velocity × −restitution)
//   solve the OT at x_{k+1}, started from the weights at x_k moved by the first-order predictor (S4)
// With max_cfl set, a step whose largest move would exceed max_cfl cell sizes is split into equal
// sub-steps, each all of the above (S5). Each phase is timed into the StepReport's profile.
#pragma once

#include <algorithm>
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

// What each solve of a step starts from (docs/math.md, (S4)).
enum class WarmStart {
    previous,      // the weights of the solve before the step
    extrapolated,  // linear in time: 2 w_k − w_{k−1} (State::previous_weights)
    predicted,     // the first-order predictor: w_k + δw with J_w δw = λ − |C| − J_y δy (S4)
};
inline constexpr std::array<EnumName<WarmStart>, 3> warm_start_names{
    {{WarmStart::previous, "previous"}, {WarmStart::extrapolated, "extrapolated"}, {WarmStart::predicted, "predicted"}}};
constexpr std::span<const EnumName<WarmStart>> names_of(WarmStart) { return warm_start_names; }
constexpr std::string_view kind_of(WarmStart) { return "warm start"; }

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
    double max_cfl = 0.0;                 // > 0: largest move per (sub-)step in cell sizes sqrt(λ_i) (S5); 0: none
    WarmStart warm_start = WarmStart::predicted;
    SolverDef solver;                     // how every OT solve is done
    std::vector<Obstacle> obstacles;      // fixed, inside the box: the fluid domain is the box minus these
};

// The most sub-steps a step is split into: a blown-up velocity must not make a step take forever.
inline constexpr int max_substeps = 64;

// The OT problem every solve of a stepper with this definition poses (for a solve outside the stepper).
inline OtDef ot_def(const StepperDef& def, bool keep_boundaries = false) {
    OtDef ot;
    ot.box = def.box;
    ot.free_surface = def.free_surface;
    ot.keep_boundaries = keep_boundaries;
    ot.edge_midpoints = def.warm_start == WarmStart::predicted;   // the next step's predictor reads them
    ot.solver = def.solver;
    ot.obstacles = def.obstacles;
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
    std::vector<double> previous_weights; // of the solve one (sub-)step before: the extrapolated warm start;
                                          // set to `weights` by the initial solve when there is none
    long step = 0;
    double time = 0.0;

    friend bool operator==(const State&, const State&) = default;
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
    v("previous_weight", state.previous_weights);
    v("step", state.step);
    v("time", state.time);
}

// What a step is asked to produce besides the next state.
struct StepOptions {
    bool keep_boundaries = false;         // the solve at the new positions keeps cell boundaries (pictures)
};

// Where a step's time went, in milliseconds, summed over its sub-steps; `solve` breaks solve_ms down
// (OtProfile).
struct StepProfile {
    int substeps = 1;                     // solves the step made (S5)
    int evaluations = 0;                  // diagrams they built
    double integrate_ms = 0.0;
    double walls_ms = 0.0;
    double predict_ms = 0.0;              // the warm starts (S4)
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
        initial_report_.profile.evaluations = solve_.evaluations;
        if (solve_.converged()) {
            state_.weights = solve_.weights;
            // No step before the first: the extrapolation 2w − w is then w itself, bit for bit.
            if (state_.previous_weights.size() != n) state_.previous_weights = state_.weights;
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

    // Advances from x_k to x_{k+1} and solves there, in sub-steps when max_cfl asks for them (S5). On
    // failure the state stays at x_k with its solve, the report says why, and every later step fails the
    // same way.
    StepReport step(const StepOptions& options = {}) {
        StepReport report;
        report.step = state_.step + 1;
        report.time = static_cast<double>(report.step) * def_.dt;
        if (!solve_.converged()) {
            report.status = StepStatus::solve_failed;
            report.message = solve_failure(solve_, state_.step);
            return report;
        }
        std::vector<Vec2> positions = state_.positions;
        std::vector<Vec2> velocities = state_.velocities;
        std::vector<double> weights = state_.weights;
        std::vector<double> previous_weights = state_.previous_weights;
        const int substeps = substeps_needed();
        report.profile.substeps = substeps;
        const double dt = def_.dt / substeps;
        const OtResult* at = &solve_;   // the solve at `positions`
        OtResult held;
        for (int sub = 0; sub < substeps; ++sub) {
            const std::vector<Vec2> before = positions;
            auto start = Clock::now();
            integrate(*at, dt, positions, velocities);
            report.profile.integrate_ms += milliseconds_since(start);

            start = Clock::now();
            if (!reflect_all(positions, velocities, report)) return report;
            report.profile.walls_ms += milliseconds_since(start);

            start = Clock::now();
            const OtDef ot = ot_def(def_, options.keep_boundaries && sub + 1 == substeps);
            std::vector<double> initial = warm_start(*at, before, positions, weights, previous_weights, ot);
            report.profile.predict_ms += milliseconds_since(start);

            start = Clock::now();
            OtResult next = solver_.solve(positions, def_.target_areas, ot, initial);
            report.profile.solve_ms += milliseconds_since(start);
            report.profile.solve += next.profile;
            report.profile.evaluations += next.evaluations;
            if (!next.converged()) {
                report.status = StepStatus::solve_failed;
                report.message = solve_failure(next, report.step);
                return report;
            }
            previous_weights = std::move(weights);
            weights = next.weights;
            held = std::move(next);
            at = &held;
        }
        state_.positions = std::move(positions);
        state_.velocities = std::move(velocities);
        state_.weights = std::move(weights);
        state_.previous_weights = std::move(previous_weights);
        state_.step = report.step;
        state_.time = report.time;
        solve_ = std::move(held);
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

    // (S1): the acceleration of particle i from the solve at the current positions.
    Vec2 acceleration(const OtResult& solve, const std::vector<Vec2>& positions, std::size_t i) const {
        const double inverse_eps2 = 1.0 / (def_.epsilon * def_.epsilon);
        const double spring = inverse_eps2 / density_of(i);
        return def_.gravity + spring * (solve.diagram.cells[i].centroid - positions[i]);
    }

    // (S1)-(S2) over dt, symplectic Euler.
    void integrate(const OtResult& solve, double dt, std::vector<Vec2>& positions, std::vector<Vec2>& velocities) const {
        for (std::size_t i = 0; i < positions.size(); ++i) {
            velocities[i] += dt * acceleration(solve, positions, i);
            positions[i] += dt * velocities[i];
        }
    }

    // (S5): the equal sub-steps that keep every particle's move within max_cfl cell sizes, judged by the
    // velocities a whole step would give, v_k + dt a_k; at most max_substeps.
    int substeps_needed() const {
        if (!(def_.max_cfl > 0.0)) return 1;
        double largest = 0.0;
        for (std::size_t i = 0; i < state_.positions.size(); ++i) {
            const Vec2 v = state_.velocities[i] + def_.dt * acceleration(solve_, state_.positions, i);
            largest = std::max(largest, def_.dt * norm(v) / std::sqrt(def_.target_areas[i]));
        }
        const double needed = std::ceil(largest / def_.max_cfl);
        return needed > 1.0 ? static_cast<int>(std::min<double>(needed, max_substeps)) : 1;
    }

    // The starting weights of the solve at `after` (S4); `solve` is the one at `before`.
    std::vector<double> warm_start(const OtResult& solve, const std::vector<Vec2>& before, const std::vector<Vec2>& after,
                                   const std::vector<double>& weights, const std::vector<double>& previous_weights,
                                   const OtDef& ot) {
        if (def_.warm_start == WarmStart::extrapolated && previous_weights.size() == weights.size()) {
            std::vector<double> w(weights.size());
            for (std::size_t i = 0; i < w.size(); ++i) w[i] = 2.0 * weights[i] - previous_weights[i];
            return w;
        }
        if (def_.warm_start != WarmStart::predicted) return weights;
        std::vector<Vec2> moves(after.size());
        for (std::size_t i = 0; i < moves.size(); ++i) moves[i] = after[i] - before[i];
        WeightPrediction prediction = solver_.predict_weights(solve, before, moves, def_.target_areas, ot);
        return prediction.solved ? std::move(prediction.weights) : weights;
    }

    // Non-finite values and particles that left the box fail the step, with the report saying which.
    bool reflect_all(std::vector<Vec2>& positions, std::vector<Vec2>& velocities, StepReport& report) const {
        for (std::size_t i = 0; i < positions.size(); ++i) {
            if (!std::isfinite(positions[i].x) || !std::isfinite(positions[i].y) || !std::isfinite(velocities[i].x) ||
                !std::isfinite(velocities[i].y)) {
                report.status = StepStatus::non_finite;
                report.message = "particle " + std::to_string(i) + " has a non-finite position or velocity";
                return false;
            }
            if (!reflect_at_walls(positions[i], velocities[i])) {
                report.status = StepStatus::left_box;
                report.message = "particle " + std::to_string(i) +
                                 " moved more than a box size in one step (the time step is too large)";
                return false;
            }
            if (!def_.obstacles.empty() &&
                !keep_out_of_obstacles(def_.obstacles, def_.box, def_.restitution, positions[i], velocities[i])) {
                report.status = StepStatus::left_box;
                report.message = "particle " + std::to_string(i) + " is still inside an obstacle after its wall rule "
                                 "(it moved too far in one step: the time step is too large)";
                return false;
            }
        }
        return true;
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
