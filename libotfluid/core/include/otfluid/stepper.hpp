// The Gallouët–Mérigot time step: the method's table of contents. The stepper always holds a state and the
// OT solve at it: constructing it solves at the initial positions, and one step k -> k+1 of length dt is
//   split into sub-steps τ where needed                     fixed by max_cfl (S5), or adaptive (S8)
//   each sub-step, with a = accelerations(x): gravity + spring (c_i − x_i)/(ε² ρ_i), c_i from the solve at x
//     (+ StepperDef::body_force at x and the sub-step's time, when there is one)
//     euler   v += τ a(x);   x += τ v                       (S1)-(S2), symplectic Euler
//     verlet  v += τ/2 a(x); x += τ v; ...; v += τ/2 a(x')  (S7), kick-drift-kick, still one solve
//     walls: mirrored position, normal velocity × −restitution
//     solve the OT at x', started from the weights moved by the predictor (S4), or from their quadratic fit
//     in the sites after a move of over a cell size relative to a neighbour (S9); an adaptive sub-step whose
//     start hides cells is rejected and halved (S8)
// Each phase is timed into the StepReport's profile. The physical rules are the named functions below; their
// loops live in libotfluid/core/src/stepper.cpp.
#pragma once

#include <array>
#include <chrono>
#include <cmath>
#include <concepts>
#include <functional>
#include <span>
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

// How positions and velocities advance between solves (docs/math.md, (S1)-(S2) and (S7)).
enum class Integrator {
    euler,   // symplectic Euler: first order
    verlet,  // velocity Verlet (kick-drift-kick): second order, the same one solve per (sub-)step
};
inline constexpr std::array<EnumName<Integrator>, 2> integrator_names{
    {{Integrator::euler, "euler"}, {Integrator::verlet, "verlet"}}};
constexpr std::span<const EnumName<Integrator>> names_of(Integrator) { return integrator_names; }
constexpr std::string_view kind_of(Integrator) { return "integrator"; }

// The physics and time stepping a scene's [simulation] table sets (docs/scenes.md, the same names): the
// scene's SimulationDef is this plus the run's length and seed, and StepperDef is this plus the problem, so
// a new stepper parameter is one field here and one schema line, and cannot be lost between them.
struct DynamicsDef {
    Vec2 gravity{0.0, -9.81};
    double epsilon = 0.01;                // spring length scale ε
    double dt = 0.002;                    // the step; with `adaptive`, the output interval the sub-steps fill
    double restitution = 0.5;             // walls: normal velocity multiplied by −restitution
    double max_cfl = 0.0;                 // > 0: largest move per (sub-)step in cell sizes sqrt(λ_i) (S5); 0: none
    Integrator integrator = Integrator::euler;
    bool adaptive = false;                // sub-steps chosen per step by relative move and ω τ (S8)
    double max_relative_move = 0.5;       // adaptive: largest move relative to a neighbour, in cell sizes (S8)

    friend bool operator==(const DynamicsDef&, const DynamicsDef&) = default;
};

// A body acceleration beyond the constant gravity, depending on time and position (a shaken tank's
// g(t) − g: a scene's gravity expressions in t, docs/scenes.md): body_force(t, positions, accelerations)
// adds to accelerations[i] the acceleration at time t of the particle at positions[i]. It sees neither the
// velocities nor the cells, so velocity Verlet keeps its order at one solve per (sub-)step; the stepper calls
// it, from one thread, wherever it evaluates the accelerations: at the start of every (sub-)step, and at its
// end. What it captures may change between steps (the documented way to change the forces of a running
// Stepper); it must be deterministic for a run to be.
using BodyForce = std::function<void(double time, std::span<const Vec2> positions, std::span<Vec2> accelerations)>;

// Everything a step needs that does not change during a run.
struct StepperDef : DynamicsDef {
    Box box;
    bool free_surface = false;            // the fluid does not fill the box: cells are cut by their disks
    std::vector<double> densities{1.0};   // per fluid; one entry: a single fluid (no per-fluid work)
    std::vector<double> target_areas;     // per particle, absolute areas λ_i
    WarmStart warm_start = WarmStart::predicted;
    SolverDef solver;                     // how every OT solve is done
    std::vector<Obstacle> obstacles;      // fixed, inside the box: the fluid domain is the box minus these
    BodyForce body_force;                 // empty: none; not a DynamicsDef field, so not a [simulation] key
    std::vector<double> surface_tensions; // per fluid σ ≥ 0 (N/m), or one for all; empty or all 0: none (C1)
};

// The most sub-steps a step is split into: a blown-up velocity must not make a step take forever.
inline constexpr int max_substeps = 64;
// The adaptive step's bound on ω τ (S8), half the ω dt up to which the stability maps found every run of
// either integrator stable (docs/validation.md, "Where the methods fail").
inline constexpr double adaptive_omega_dt = 0.5;
// Rejections (halvings) of one adaptive sub-step before its solve repairs the hidden cells itself (S8).
inline constexpr int max_rejections = 3;
// A sub-step that moves a particle more than this many cell sizes relative to a neighbour starts its solve
// from the smooth part of the warm start (S9): in drop, dam-break and two-drops such predicted starts hid
// cells in 171 steps of 185.
inline constexpr double smooth_start_move = 1.0;

// Whether some fluid has surface tension σ > 0 (docs/math.md, (C1)): else none of it is computed.
bool has_surface_tension(const StepperDef& def);

// The OT problem every solve of a stepper with this definition poses (for a solve outside the stepper).
inline OtDef ot_def(const StepperDef& def, bool keep_boundaries = false) {
    OtDef ot;
    ot.box = def.box;
    ot.free_surface = def.free_surface;
    ot.keep_boundaries = keep_boundaries;
    ot.edge_midpoints = def.warm_start == WarmStart::predicted;   // the next step's predictor reads them
    ot.edge_midpoints = ot.edge_midpoints || has_surface_tension(def);   // (C7)
    ot.solver = def.solver;
    ot.obstacles = def.obstacles;
    return ot;
}

// The full state; together with StepperDef it determines the rest of the run bit for bit. Everything in
// State is dumped (otfluid/state_io.hpp), which is what lets a run resume from a dump: a new field is
// listed in visit_state_fields below, and the dump code checks at compile time that every field is.
// Velocity Verlet needs nothing more: its half kicks use the accelerations at x_k, which the solve at
// `positions` (rebuilt from `weights` on resuming) gives.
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
    int substeps = 1;                     // solves the step made and kept (S5), (S8)
    int rejected_substeps = 0;            // adaptive sub-steps rejected for a start that hid cells (S8)
    double max_relative_move = 0.0;       // the largest move relative to a neighbour of any sub-step, in cell
                                          // sizes (S8), after the walls
    int evaluations = 0;                  // diagrams they built, the rejected sub-steps' included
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
// Σ ∫_{C_i}|x − x_i|² dx / (2ε²), and with surface tension the surface Σ σ_i L_i^arc (C1), else 0.
struct Energies {
    double kinetic = 0.0;
    double potential = 0.0;
    double spring = 0.0;
    double surface = 0.0;
    double total() const { return kinetic + potential + spring + surface; }
};

// ---- The physical rules, one function each (libotfluid/core/src/stepper.cpp). A new force is one more
// add_* function, called in Stepper::accelerations.

// Checks a definition against a state (sizes, fluid indices, dt and ε): otfluid::Error on a mismatch.
void check_stepper_input(const StepperDef& def, State& state);
// ρ_i of particle i.
inline double density_of(const StepperDef& def, std::span<const int> fluid, std::size_t i) {
    return def.densities.size() == 1 ? def.densities[0] : def.densities[static_cast<std::size_t>(fluid[i])];
}
// Gravity, the same acceleration g for every particle.
void add_gravity(const StepperDef& def, std::span<Vec2> accelerations);
// def.body_force at `time`, when there is one (nothing is computed without).
void add_body_force(const StepperDef& def, double time, std::span<const Vec2> positions, std::span<Vec2> accelerations);
// (S1): the spring (c_i − x_i) / (ε² ρ_i) towards each cell's centroid in `diagram` (the solve at `positions`).
void add_spring(const StepperDef& def, std::span<const int> fluid, const PowerDiagram& diagram,
                std::span<const Vec2> positions, std::span<Vec2> accelerations);
// The tensions against the definition: one per fluid (or one), finite and ≥ 0, and σ > 0 only with a free
// surface and no obstacles; otfluid::Error naming the fluid and value otherwise.
void check_surface_tension(const StepperDef& def);
// Surface tension (docs/math.md, (C1)-(C10); otfluid/surface_tension.hpp): the force −dE/dx_i / m_i of
// E = Σ σ_i L_i^arc through the transport, at `solve` (the solve at `positions`); nothing without σ > 0.
// Its J_w factorisation is the one the next predictor reuses.
void add_surface_tension(const StepperDef& def, std::span<const int> fluid, OtSolver& solver, const OtResult& solve,
                         std::span<const Vec2> positions, std::span<Vec2> accelerations);
// Σ σ_i L_i^arc of a diagram (C1); 0 without surface tension.
double surface_energy_of(const StepperDef& def, std::span<const int> fluid, const PowerDiagram& diagram);
// v += τ a: a kick (a half kick of velocity Verlet with τ/2).
void kick(double tau, std::span<const Vec2> accelerations, std::span<Vec2> velocities);
// x += τ v: a drift.
void drift(double tau, std::span<const Vec2> velocities, std::span<Vec2> positions);
// The box walls for one particle: mirror across the wall once, normal velocity × −restitution; false if it is
// still outside (it moved more than a box).
bool reflect_at_walls(const Box& box, double restitution, Vec2& p, Vec2& v);
// The walls for every particle: non-finite values fail with StepStatus::non_finite, a particle still outside
// after its mirror with left_box, and so is one still inside an obstacle after the obstacles' wall rule
// (keep_out_of_obstacles); `message` then names the particle.
StepStatus keep_inside_walls(const StepperDef& def, std::span<Vec2> positions, std::span<Vec2> velocities,
                             std::string& message);
// (S8): the largest move relative to a neighbour, max over the diagram's shared edges of
// |Δx_i − Δx_j| / sqrt(min(λ_i, λ_j)), with Δx the moves a sub-step of τ would make by `integrator`
// (τ v + τ² a for Euler, τ v + τ²/2 a for Verlet).
double relative_move(const PowerDiagram& diagram, std::span<const double> target_areas, Integrator integrator,
                     double tau, std::span<const Vec2> velocities, std::span<const Vec2> accelerations);
// The same measure for moves already made, `after` − `before`.
double relative_move(const PowerDiagram& diagram, std::span<const double> target_areas, std::span<const Vec2> before,
                     std::span<const Vec2> after);
// (S5): the equal sub-steps that keep every particle's move within max_cfl cell sizes, judged by the whole
// step's move dt (v + dt a); 1 without max_cfl, at most max_substeps.
int fixed_substeps(const StepperDef& def, std::span<const Vec2> velocities, std::span<const Vec2> accelerations);
// (S8): the next adaptive sub-step out of `remaining` (of the step def.dt): remaining / n for the least n
// that keeps ω τ within adaptive_omega_dt and the predicted relative move within max_relative_move, with
// τ no shorter than about dt / max_substeps; exactly `remaining` when n = 1.
double adaptive_substep(const StepperDef& def, const PowerDiagram& diagram, double remaining,
                        std::span<const Vec2> velocities, std::span<const Vec2> accelerations);
// (S4): the starting weights of the solve at `after`; `solve` is the one at `before`.
std::vector<double> warm_start(const StepperDef& def, OtSolver& solver, const OtResult& solve,
                               std::span<const Vec2> before, std::span<const Vec2> after,
                               std::span<const double> weights, std::span<const double> previous_weights,
                               const OtDef& ot);
// Energies (S3) of a state and the solve at it.
Energies energies_of(const StepperDef& def, const State& state, const PowerDiagram& diagram);
// Σ m_i x_i / Σ m_i, masses ρ_i λ_i.
Vec2 centre_of_mass_of(const StepperDef& def, const State& state);

class Stepper {
public:
    // Checks the definition against the state (otfluid::Error on a mismatch) and solves the OT at the
    // initial positions; a solve that failed is in initial_report() and makes step() fail at once.
    Stepper(StepperDef def, State state, const StepOptions& options = {});

    const StepperDef& def() const { return def_; }
    const State& state() const { return state_; }
    // The OT solve at state().positions.
    const OtResult& solve() const { return solve_; }
    // The report of the solve made by the constructor (step state().step at construction).
    const StepReport& initial_report() const { return initial_report_; }

    double density_of(std::size_t i) const { return otfluid::density_of(def_, state_.fluid, i); }
    double mass_of(std::size_t i) const { return density_of(i) * def_.target_areas[i]; }

    // Advances from x_k to x_{k+1} = x_k at time (k+1) dt and solves there, in sub-steps when max_cfl or
    // adaptive asks for them. On failure the state stays at x_k with its solve, the report says why, and
    // every later step fails the same way.
    StepReport step(const StepOptions& options = {}) {
        StepReport report;
        report.step = state_.step + 1;
        report.time = static_cast<double>(report.step) * def_.dt;
        if (!solve_.converged()) return failed(report, StepStatus::solve_failed, solve_failure(solve_, state_.step));
        Motion m{state_.positions, state_.velocities, state_.weights, state_.previous_weights,
                 opening_accelerations(), {}, {}, state_.time};
        const OtResult* at = &solve_;   // the solve at m.positions
        OtResult held;
        const int fixed = def_.adaptive ? 0 : fixed_substeps(def_, m.velocities, m.accelerations);
        report.profile.substeps = 0;
        double done = 0.0;   // adaptive: the time the kept sub-steps covered
        for (int sub = 0; def_.adaptive ? done < def_.dt : sub < fixed; ++sub) {
            const double remaining = def_.dt - done;
            double tau = def_.adaptive ? adaptive_substep(def_, at->diagram, remaining, m.velocities, m.accelerations)
                                       : def_.dt / fixed;
            const auto last = [&] { return def_.adaptive ? tau == remaining : sub + 1 == fixed; };
            OtResult next = substep(m, *at, tau, options.keep_boundaries && last(), def_.adaptive, report);
            // (S8): a start that hides cells; half the sub-step moves half as far from where the predictor
            // is exact. The last try repairs the cells itself.
            for (int rejected = 0; report.ok() && hid_cells(next) && rejected < max_rejections; ++rejected) {
                ++report.profile.rejected_substeps;
                tau *= 0.5;
                next = substep(m, *at, tau, options.keep_boundaries && last(), rejected + 1 < max_rejections, report);
            }
            if (!report.ok()) return report;
            if (!next.converged()) return failed(report, StepStatus::solve_failed, solve_failure(next, report.step));
            m.time = last() ? report.time : state_.time + done + tau;
            accept(m, next, tau, report.profile);
            done = last() ? def_.dt : done + tau;
            ++report.profile.substeps;
            held = std::move(next);
            at = &held;
        }
        state_.positions = std::move(m.positions);
        state_.velocities = std::move(m.velocities);
        state_.weights = std::move(m.weights);
        state_.previous_weights = std::move(m.previous_weights);
        state_.step = report.step;
        state_.time = report.time;
        solve_ = std::move(held);
        closing_accelerations_ = std::move(m.accelerations);
        return report;
    }

    Energies energies() const { return energies_of(def_, state_, solve_.diagram); }
    // The centre of mass Σ m_i x_i / Σ m_i, masses ρ_i λ_i.
    Vec2 centre_of_mass() const { return centre_of_mass_of(def_, state_); }

private:
    // Where a step stands between its sub-steps: positions, velocities and weights, and the accelerations
    // at the positions (the opening kick of the next sub-step; Verlet's closing kick of the last).
    struct Motion {
        std::vector<Vec2> positions;
        std::vector<Vec2> velocities;
        std::vector<double> weights;
        std::vector<double> previous_weights;
        std::vector<Vec2> accelerations;
        std::vector<Vec2> trial_positions;     // the sub-step being tried
        std::vector<Vec2> trial_velocities;
        double time = 0.0;                     // of `positions`, at which `accelerations` are
    };

    // The accelerations at `positions` and `time`, whose solve is `solve`: every force, one line each (not
    // const: surface tension solves with the solver's Jacobian).
    std::vector<Vec2> accelerations(const OtResult& solve, std::span<const Vec2> positions, double time) {
        std::vector<Vec2> a(positions.size());
        add_gravity(def_, a);
        add_spring(def_, state_.fluid, solve.diagram, positions, a);
        add_body_force(def_, time, positions, a);
        add_surface_tension(def_, state_.fluid, solver_, solve, positions, a);
        return a;
    }

    // The accelerations a step opens with, at state().positions and time: those the last step closed with
    // (the same function of the same solve, positions and time, so the same bits), unless a body force is
    // set, which its owner may have changed since (design.md): then evaluated again. Surface tension's
    // extra solve is then made once per step, not twice.
    std::vector<Vec2> opening_accelerations() {
        if (!closing_accelerations_.empty() && !def_.body_force) return closing_accelerations_;
        return accelerations(solve_, state_.positions, state_.time);
    }

    // One sub-step of τ from m into m.trial_*: the integrator's kicks and drift, the walls, the predictor and
    // the solve at the new positions. `stop_at_hidden_start`: an adaptive sub-step's solve gives up at once
    // when its start hides cells (S8), so that the step can be halved.
    OtResult substep(Motion& m, const OtResult& at, double tau, bool keep_boundaries, bool stop_at_hidden_start,
                     StepReport& report);
    // Whether a solve gave up because its start hid cells (OtDef::stop_at_hidden_start).
    static bool hid_cells(const OtResult& solve) { return solve.stopped_at_hidden_start; }
    // Takes the tried sub-step: its positions, velocities (Verlet: with the closing half kick) and weights.
    void accept(Motion& m, const OtResult& next, double tau, StepProfile& profile);

    static StepReport& failed(StepReport& report, StepStatus status, std::string message) {
        report.status = status;
        report.message = std::move(message);
        return report;
    }
    static std::string solve_failure(const OtResult& solve, long step) {
        return "the OT solve at step " + std::to_string(step) + " " + std::string(to_string(solve.status)) + ": " +
               solve.reason;
    }

    StepperDef def_;
    State state_;
    OtSolver solver_;
    OtResult solve_;
    StepReport initial_report_;
    std::vector<Vec2> closing_accelerations_;   // of the last step's last sub-step; empty before the first
};

}  // namespace otfluid
