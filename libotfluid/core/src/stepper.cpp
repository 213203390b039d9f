// The loops of the stepper's physical rules (stepper.hpp lists them): forces, kicks and drifts, walls, the
// sub-step choices (S5), (S8), the warm start (S4) and the energies (S3); and Stepper's sub-step.
#include "otfluid/stepper.hpp"

#include "otfluid/obstacles.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace otfluid {

namespace {

using Clock = std::chrono::steady_clock;
double milliseconds_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Δx of a sub-step of τ before the walls: τ v + τ² a (Euler: the kick first), τ v + τ²/2 a (Verlet's half kick).
Vec2 predicted_move(Integrator integrator, double tau, Vec2 v, Vec2 a) {
    const double kick = integrator == Integrator::verlet ? 0.5 * tau : tau;
    return tau * (v + kick * a);
}

// max over shared edges of |Δ_i − Δ_j| / sqrt(min(λ_i, λ_j)), Δ given per particle by move(i).
template <class Move>
double largest_relative_move(const PowerDiagram& diagram, std::span<const double> target_areas, Move&& move) {
    double largest = 0.0;
    for (const SharedEdge& e : diagram.edges) {
        const auto i = static_cast<std::size_t>(e.i), j = static_cast<std::size_t>(e.j);
        const double h2 = std::min(target_areas[i], target_areas[j]);
        largest = std::max(largest, squared_norm(move(i) - move(j)) / h2);
    }
    return std::sqrt(largest);
}

}  // namespace

void check_stepper_input(const StepperDef& def, State& state) {
    const std::size_t n = state.positions.size();
    if (n == 0) throw Error("stepper: no particles");
    if (state.velocities.size() != n || def.target_areas.size() != n)
        throw Error("stepper: positions, velocities and target areas differ in size");
    if (def.densities.empty()) throw Error("stepper: no fluid densities");
    if (state.fluid.empty()) state.fluid.assign(n, 0);
    if (state.fluid.size() != n) throw Error("stepper: the fluid index list differs in size from the positions");
    for (const int f : state.fluid)
        if (f < 0 || static_cast<std::size_t>(f) >= def.densities.size())
            throw Error("stepper: fluid index " + std::to_string(f) + " has no density");
    if (!(def.dt > 0.0) || !(def.epsilon > 0.0)) throw Error("stepper: dt and epsilon must be positive");
    if (def.adaptive && !(def.max_relative_move > 0.0)) throw Error("stepper: max_relative_move must be positive");
    check_surface_tension(def);
}

void add_gravity(const StepperDef& def, std::span<Vec2> accelerations) {
    for (Vec2& a : accelerations) a += def.gravity;
}

void add_body_force(const StepperDef& def, double time, std::span<const Vec2> positions, std::span<Vec2> accelerations) {
    if (def.body_force) def.body_force(time, positions, accelerations);
}

void add_spring(const StepperDef& def, std::span<const int> fluid, const PowerDiagram& diagram,
                std::span<const Vec2> positions, std::span<Vec2> accelerations) {
    const double inverse_eps2 = 1.0 / (def.epsilon * def.epsilon);
    for (std::size_t i = 0; i < positions.size(); ++i) {
        const double spring = inverse_eps2 / density_of(def, fluid, i);
        accelerations[i] += spring * (diagram.cells[i].centroid - positions[i]);
    }
}

void kick(double tau, std::span<const Vec2> accelerations, std::span<Vec2> velocities) {
    for (std::size_t i = 0; i < velocities.size(); ++i) velocities[i] += tau * accelerations[i];
}

void drift(double tau, std::span<const Vec2> velocities, std::span<Vec2> positions) {
    for (std::size_t i = 0; i < positions.size(); ++i) positions[i] += tau * velocities[i];
}

bool reflect_at_walls(const Box& b, double r, Vec2& p, Vec2& v) {
    if (p.x < b.min.x) { p.x = 2.0 * b.min.x - p.x; v.x = -r * v.x; }
    else if (p.x > b.max.x) { p.x = 2.0 * b.max.x - p.x; v.x = -r * v.x; }
    if (p.y < b.min.y) { p.y = 2.0 * b.min.y - p.y; v.y = -r * v.y; }
    else if (p.y > b.max.y) { p.y = 2.0 * b.max.y - p.y; v.y = -r * v.y; }
    return b.contains(p);
}

StepStatus keep_inside_walls(const StepperDef& def, std::span<Vec2> positions, std::span<Vec2> velocities,
                             std::string& message) {
    for (std::size_t i = 0; i < positions.size(); ++i) {
        Vec2& p = positions[i];
        Vec2& v = velocities[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(v.x) || !std::isfinite(v.y)) {
            message = "particle " + std::to_string(i) + " has a non-finite position or velocity";
            return StepStatus::non_finite;
        }
        if (!reflect_at_walls(def.box, def.restitution, p, v)) {
            message = "particle " + std::to_string(i) + " moved more than a box size in one step (the time step is too large)";
            return StepStatus::left_box;
        }
        // Obstacle walls: the same mirror and restitution (obstacles.hpp), after the box's.
        if (!def.obstacles.empty() && !keep_out_of_obstacles(def.obstacles, def.box, def.restitution, p, v)) {
            message = "particle " + std::to_string(i) +
                      " is still inside an obstacle after its wall rule (it moved too far in one step: the time step "
                      "is too large)";
            return StepStatus::left_box;
        }
    }
    return StepStatus::ok;
}

double relative_move(const PowerDiagram& diagram, std::span<const double> target_areas, Integrator integrator,
                     double tau, std::span<const Vec2> velocities, std::span<const Vec2> accelerations) {
    return largest_relative_move(diagram, target_areas, [&](std::size_t i) {
        return predicted_move(integrator, tau, velocities[i], accelerations[i]);
    });
}

double relative_move(const PowerDiagram& diagram, std::span<const double> target_areas, std::span<const Vec2> before,
                     std::span<const Vec2> after) {
    return largest_relative_move(diagram, target_areas, [&](std::size_t i) { return after[i] - before[i]; });
}

int fixed_substeps(const StepperDef& def, std::span<const Vec2> velocities, std::span<const Vec2> accelerations) {
    if (!(def.max_cfl > 0.0)) return 1;
    double largest = 0.0;
    for (std::size_t i = 0; i < velocities.size(); ++i) {
        const Vec2 v = velocities[i] + def.dt * accelerations[i];
        largest = std::max(largest, def.dt * norm(v) / std::sqrt(def.target_areas[i]));
    }
    const double needed = std::ceil(largest / def.max_cfl);
    return needed > 1.0 ? static_cast<int>(std::min<double>(needed, max_substeps)) : 1;
}

double adaptive_substep(const StepperDef& def, const PowerDiagram& diagram, double remaining,
                        std::span<const Vec2> velocities, std::span<const Vec2> accelerations) {
    // No shorter than dt / max_substeps (a blown-up velocity must not stall the step): n ≤ this.
    const double most = std::max(1.0, std::ceil(remaining * max_substeps / def.dt));
    // ω τ ≤ adaptive_omega_dt for the stiffest fluid, ω = 1 / (ε √ρ).
    const double densest = *std::min_element(def.densities.begin(), def.densities.end());
    const double omega = 1.0 / (def.epsilon * std::sqrt(densest));
    double n = std::min(most, std::max(1.0, std::ceil(omega * remaining / adaptive_omega_dt)));
    // The relative move is τ|A| + τ²|B|-like, so n from the ratio can still be short: a few rounds.
    for (int round = 0; round < 4 && n < most; ++round) {
        const double move = relative_move(diagram, def.target_areas, def.integrator, remaining / n, velocities, accelerations);
        if (move <= def.max_relative_move) break;
        n = std::min(most, std::max(n + 1.0, std::ceil(n * move / def.max_relative_move)));
    }
    return n == 1.0 ? remaining : remaining / n;
}

std::vector<double> warm_start(const StepperDef& def, OtSolver& solver, const OtResult& solve,
                               std::span<const Vec2> before, std::span<const Vec2> after,
                               std::span<const double> weights, std::span<const double> previous_weights,
                               const OtDef& ot) {
    if (def.warm_start == WarmStart::extrapolated && previous_weights.size() == weights.size()) {
        std::vector<double> w(weights.size());
        for (std::size_t i = 0; i < w.size(); ++i) w[i] = 2.0 * weights[i] - previous_weights[i];
        return w;
    }
    if (def.warm_start != WarmStart::predicted) return {weights.begin(), weights.end()};
    std::vector<Vec2> moves(after.size());
    for (std::size_t i = 0; i < moves.size(); ++i) moves[i] = after[i] - before[i];
    WeightPrediction prediction = solver.predict_weights(solve, before, moves, def.target_areas, ot);
    return prediction.solved ? std::move(prediction.weights) : std::vector<double>(weights.begin(), weights.end());
}

Energies energies_of(const StepperDef& def, const State& state, const PowerDiagram& diagram) {
    Energies e;
    // Potential −m g·(x − x_ref) about the box corner lowest along g, so it is ≥ 0; with g = (0, −|g|)
    // it is m |g| (y − y_min).
    const Vec2 g = def.gravity;
    const Vec2 reference{g.x < 0.0 ? def.box.min.x : def.box.max.x, g.y < 0.0 ? def.box.min.y : def.box.max.y};
    const double inverse_2eps2 = 0.5 / (def.epsilon * def.epsilon);
    for (std::size_t i = 0; i < state.positions.size(); ++i) {
        const double mass = density_of(def, state.fluid, i) * def.target_areas[i];
        e.kinetic += 0.5 * mass * squared_norm(state.velocities[i]);
        e.potential -= mass * dot(g, state.positions[i] - reference);
        e.spring += diagram.cells[i].second_moment * inverse_2eps2;
    }
    e.surface = surface_energy_of(def, state.fluid, diagram);
    return e;
}

Vec2 centre_of_mass_of(const StepperDef& def, const State& state) {
    double mass = 0.0;
    Vec2 moment;
    for (std::size_t i = 0; i < state.positions.size(); ++i) {
        const double m = density_of(def, state.fluid, i) * def.target_areas[i];
        mass += m;
        moment += m * state.positions[i];
    }
    return moment / mass;
}

Stepper::Stepper(StepperDef def, State state, const StepOptions& options)
    : def_(std::move(def)), state_(std::move(state)) {
    check_stepper_input(def_, state_);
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
        if (state_.previous_weights.size() != state_.positions.size()) state_.previous_weights = state_.weights;
    } else {
        initial_report_.status = StepStatus::solve_failed;
        initial_report_.message = solve_failure(solve_, state_.step);
    }
}

OtResult Stepper::substep(Motion& m, const OtResult& at, double tau, bool keep_boundaries, bool stop_at_hidden_start,
                          StepReport& report) {
    auto start = Clock::now();
    m.trial_velocities = m.velocities;
    m.trial_positions = m.positions;
    // Symplectic Euler kicks by τ (S1), Verlet by τ/2 (S7); both then drift by τ with the kicked velocity.
    kick(def_.integrator == Integrator::verlet ? 0.5 * tau : tau, m.accelerations, m.trial_velocities);
    drift(tau, m.trial_velocities, m.trial_positions);
    report.profile.integrate_ms += milliseconds_since(start);

    start = Clock::now();
    const StepStatus walls = keep_inside_walls(def_, m.trial_positions, m.trial_velocities, report.message);
    report.profile.walls_ms += milliseconds_since(start);
    if (walls != StepStatus::ok) {
        report.status = walls;
        return {};
    }
    const double moved = relative_move(at.diagram, def_.target_areas, m.positions, m.trial_positions);
    report.profile.max_relative_move = std::max(report.profile.max_relative_move, moved);

    start = Clock::now();
    OtDef ot = ot_def(def_, keep_boundaries);
    ot.stop_at_hidden_start = stop_at_hidden_start;
    // (S9): after a move this large relative to the neighbours the predicted start hides cells, and its
    // diagram would be built only to be replaced.
    ot.smooth_start = moved > smooth_start_move;
    const std::vector<double> initial =
        warm_start(def_, solver_, at, m.positions, m.trial_positions, m.weights, m.previous_weights, ot);
    report.profile.predict_ms += milliseconds_since(start);

    start = Clock::now();
    OtResult next = solver_.solve(m.trial_positions, def_.target_areas, ot, initial);
    report.profile.solve_ms += milliseconds_since(start);
    report.profile.solve += next.profile;
    report.profile.evaluations += next.evaluations;
    return next;
}

void Stepper::accept(Motion& m, const OtResult& next, double tau, StepProfile& profile) {
    const auto start = Clock::now();
    std::swap(m.positions, m.trial_positions);
    std::swap(m.velocities, m.trial_velocities);
    m.accelerations = accelerations(next, m.positions, m.time);
    // Verlet's closing half kick uses the solve at the new positions, which the next opening kick reuses.
    if (def_.integrator == Integrator::verlet) kick(0.5 * tau, m.accelerations, m.velocities);
    m.previous_weights = std::move(m.weights);
    m.weights = next.weights;
    profile.integrate_ms += milliseconds_since(start);
}

}  // namespace otfluid
