// The Gallouët–Mérigot time step, header-only. One step k (docs/math.md, eq. (S1)-(S2)):
//   solve the OT at x_k (warm start from the previous weights) -> centroids c_i
//   v_{k+1} = v_k + dt (g + (c_i − x_i) / (ε² ρ_i))          (symplectic Euler)
//   x_{k+1} = x_k + dt v_{k+1}, then walls reflect (mirrored position, normal velocity × −restitution).
// The report of step k describes the state at the *start* of step k (x_k, v_k, t_k = k dt) and the solve at x_k.
#pragma once

#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/ot_solver.hpp"

namespace otfluid {

// Everything a step needs that does not change during a run.
struct StepperDef {
    Box box;
    Vec2 gravity{0.0, -9.81};
    double epsilon = 0.01;                // spring length scale ε
    double dt = 0.002;
    std::vector<double> densities{1.0};   // per fluid; one entry: a single fluid (no per-fluid work)
    std::vector<double> target_areas;     // per particle, absolute areas λ_i
    double restitution = 0.5;             // walls: normal velocity multiplied by −restitution
    OtDef ot;                             // the solver; ot.box is kept equal to box
};

// The full state; together with StepperDef it determines the rest of the run bit for bit.
struct State {
    std::vector<Vec2> positions;
    std::vector<Vec2> velocities;
    std::vector<int> fluid;               // per particle, 0-based; empty when there is one fluid
    std::vector<double> weights;          // of the last solve (warm start); empty: cold start
    double air_weight = 0.0;
    long step = 0;
    double time = 0.0;
};

struct StepProfile {
    double solve_ms = 0.0;
    double integrate_ms = 0.0;
    double walls_ms = 0.0;
};

enum class StepStatus { ok, solve_failed, non_finite, left_box };

inline std::string_view to_string(StepStatus status) {
    switch (status) {
        case StepStatus::ok: return "ok";
        case StepStatus::solve_failed: return "solve_failed";
        case StepStatus::non_finite: return "non_finite";
        case StepStatus::left_box: return "left_box";
    }
    return "unknown";
}

struct StepReport {
    StepStatus status = StepStatus::ok;
    std::string message;                  // why the step failed; empty when ok
    long step = 0;                        // k: the report describes the state at the start of step k
    double time = 0.0;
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
    Stepper(StepperDef def, State state) : def_(std::move(def)), state_(std::move(state)) {
        const std::size_t n = state_.positions.size();
        if (n == 0) throw Error("stepper: no particles");
        if (state_.velocities.size() != n || def_.target_areas.size() != n)
            throw Error("stepper: positions, velocities and target areas differ in size");
        if (def_.densities.empty()) throw Error("stepper: no fluid densities");
        if (def_.densities.size() > 1 && state_.fluid.size() != n)
            throw Error("stepper: several fluids need a fluid index per particle");
        if (!(def_.dt > 0.0) || !(def_.epsilon > 0.0)) throw Error("stepper: dt and epsilon must be positive");
        def_.ot.box = def_.box;
    }

    const StepperDef& def() const { return def_; }
    const State& state() const { return state_; }

    double density_of(std::size_t i) const {
        return def_.densities.size() == 1 ? def_.densities[0] : def_.densities[state_.fluid[i]];
    }

    // The OT solve at the current positions, computed once and kept until the positions move.
    const OtResult& solve() {
        if (!solved_) {
            const auto start = Clock::now();
            solve_ = solve_ot(state_.positions, def_.target_areas, def_.ot, state_.weights);
            last_solve_ms_ = milliseconds_since(start);
            solved_ = true;
        }
        return solve_;
    }

    // Whether solves keep cell boundaries (needed for a picture only). Turning it on drops a solve
    // made without them, so call it before solve() / step() of a step that draws.
    void set_keep_boundaries(bool keep) {
        if (keep && !def_.ot.keep_boundaries) solved_ = false;
        def_.ot.keep_boundaries = keep;
    }

    // Advances from x_k to x_{k+1}. On failure the state is left at x_k (with its solve) and the report
    // says why; a failed step is final for the run.
    StepReport step() {
        StepReport report;
        report.step = state_.step;
        report.time = state_.time;
        const bool needed_solve = !solved_;
        const OtResult& ot = solve();
        report.profile.solve_ms = needed_solve ? last_solve_ms_ : 0.0;
        if (!ot.converged()) {
            report.status = StepStatus::solve_failed;
            report.message = "OT solve " + std::string(to_string(ot.status)) + ": " + ot.reason;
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
            const Vec2 pull = ot.diagram.cells[i].centroid - positions[i];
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

        state_.positions = std::move(positions);
        state_.velocities = std::move(velocities);
        state_.weights = ot.weights;
        state_.air_weight = ot.air_weight;
        state_.step += 1;
        state_.time = static_cast<double>(state_.step) * dt;
        solved_ = false;
        return report;
    }

    Energies energies() {
        const OtResult& ot = solve();
        Energies e;
        // Potential −m g·(x − x_ref) about the box corner lowest along g, so it is ≥ 0; with g = (0, −|g|)
        // it is m |g| (y − y_min).
        const Vec2 g = def_.gravity;
        const Vec2 reference{g.x < 0.0 ? def_.box.min.x : def_.box.max.x, g.y < 0.0 ? def_.box.min.y : def_.box.max.y};
        const double inverse_2eps2 = 0.5 / (def_.epsilon * def_.epsilon);
        for (std::size_t i = 0; i < state_.positions.size(); ++i) {
            const double mass = density_of(i) * def_.target_areas[i];
            e.kinetic += 0.5 * mass * squared_norm(state_.velocities[i]);
            e.potential -= mass * dot(g, state_.positions[i] - reference);
            e.spring += ot.diagram.cells[i].second_moment * inverse_2eps2;
        }
        return e;
    }

private:
    using Clock = std::chrono::steady_clock;
    static double milliseconds_since(Clock::time_point start) {
        return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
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
    OtResult solve_;
    bool solved_ = false;
    double last_solve_ms_ = 0.0;
};

}  // namespace otfluid
