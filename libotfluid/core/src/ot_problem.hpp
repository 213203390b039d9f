// Internal to the OT solvers: a validated problem (targets rescaled, air target), one diagram evaluation
// and the pieces both methods share. docs/math.md, "Semi-discrete optimal transport".
#pragma once

#include <chrono>
#include <cmath>
#include <memory>
#include <span>
#include <vector>

#include "otfluid/ot_solver.hpp"
#include "power_diagram_builder.hpp"

namespace otfluid::detail {

struct OtProblem {
    std::span<const Vec2> sites;
    std::vector<double> targets;    // λ_i, rescaled to sum exactly to the box area without air
    double air_target = 0.0;        // |box| − Σλ with a free surface
    double mean_target = 0.0;       // the natural unit of weights (length²) and areas
    double min_target = 0.0;
    const OtDef* def = nullptr;
    bool cold_start = false;        // the weights start at cold_start_weights(), not at the caller's
    // Set by OtSolver: builds every diagram of the solve, the sites sorted once (power_diagram_builder.hpp).
    // Null: each diagram is built from scratch, as compute_power_diagram does; the results are the same.
    PowerDiagramBuilder* builder = nullptr;

    std::size_t size() const { return targets.size(); }
    double box_area() const { return domain_area(def->box, def->obstacles); }   // the box minus the obstacles
    const SolverDef& solver() const { return def->solver; }
    // How the solve's diagrams are built: the box, air weight 0 with a free surface, the backend.
    DiagramDef diagram_def() const;
    // The diagram at `weights`; its time is added to profile.diagram_ms. The second form reuses the memory
    // of `out`, which must be empty or a diagram of this solve.
    PowerDiagram diagram(std::span<const double> weights, OtProfile& profile) const;
    void diagram(std::span<const double> weights, PowerDiagram& out, OtProfile& profile) const;
    // The weights put in the gauge (apply_gauge), then the diagram at them. Both methods build every diagram
    // this way, so the diagram a solve returns is bit for bit the one at the weights it reports, and a solve
    // started from its own result returns it unchanged (what resuming a run from a state dump relies on).
    PowerDiagram gauged_diagram(std::vector<double>& weights, OtProfile& profile) const;
    void gauged_diagram(std::vector<double>& weights, PowerDiagram& out, OtProfile& profile) const;
    double error(const PowerDiagram& diagram) const;     // max relative area error, air included
    // g(w) = Σ_i [ ∫_{C_i} |x − y_i|² dx − w_i |C_i| + λ_i w_i ], air weight 0 (docs/math.md, (T1)/(T2))
    double dual(const PowerDiagram& diagram, std::span<const double> weights) const;
    double smallest_area(const PowerDiagram& diagram) const;  // min over cells (and the air)
};

// Validates sites, targets, box and initial weights; throws otfluid::Error naming the offending value.
OtProblem make_problem(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                       std::span<const double> initial_weights);

// Without air the weights are defined up to a constant (docs/math.md, (T3)): shift them to mean 0. Weights
// already in the gauge (mean below rounding, 16 ε max|w_i|) are left as they are, bit for bit: the
// gauge is idempotent. With air the air weight is 0 and nothing moves.
void apply_gauge(std::vector<double>& weights, bool free_surface);

// The cells of a diagram that are empty (hidden by their neighbours, or outside every disk).
inline std::size_t hidden_cells(const PowerDiagram& diagram) {
    std::size_t count = 0;
    for (const Cell& c : diagram.cells) count += c.empty();
    return count;
}

// How fast a cell's arcs gain area as its weight grows, L_i^arc / (2 r_i) with r_i = sqrt(w_i) (N2); 0
// without an arc.
inline double arc_stiffness(double arc_length, double weight) {
    return arc_length > 0.0 && weight > 0.0 ? arc_length / (2.0 * std::sqrt(weight)) : 0.0;
}

// The area Jacobian of (N1)-(N2) in two parts: coupling[k] = ∂|C_i|/∂w_j for edge k = (i, j) of the
// diagram (0 where the edge has no length or its sites coincide), and the diagonal, the negated row sums
// plus the arcs' term with air. area_jacobian, Newton's assembly and L-BFGS's scaling all read these.
void area_jacobian_parts(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                         bool free_surface, std::vector<double>& coupling, std::vector<double>& diagonal);

// What Newton keeps from one solve to the next (ot_newton.cpp): the linear system's storage.
struct NewtonWorkspace;
struct NewtonWorkspaceDeleter {
    void operator()(NewtonWorkspace* workspace) const;
};
using NewtonWorkspacePtr = std::unique_ptr<NewtonWorkspace, NewtonWorkspaceDeleter>;
NewtonWorkspacePtr make_newton_workspace();

OtResult solve_lbfgs(const OtProblem& problem, std::vector<double> weights);
// OtSolver::predict_weights for a validated problem at the sites before the move (ot_predictor.cpp).
WeightPrediction predict_weights(const OtProblem& problem, const OtResult& previous, std::span<const Vec2> moves,
                                 NewtonWorkspace& workspace);
// The predictor's linear solve (docs/math.md, (S4)): J(w) δ = λ − |C| − area_shift at `diagram`, pinned and
// projected as Newton's system (N3)-(N5), with the workspace's linear solver. False if J could not be
// factorised or the solve failed; the time goes to profile's jacobian, factorisation and linear-solve phases.
bool solve_predictor_system(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights,
                            std::span<const double> area_shift, NewtonWorkspace& workspace, std::vector<double>& step,
                            OtProfile& profile);
OtResult solve_newton(const OtProblem& problem, std::vector<double> weights, NewtonWorkspace& workspace);
// J(w) x = rhs at `diagram` (the Jacobian of (N1)-(N2), pinned and projected as Newton's system (N3)-(N5)),
// with a factorisation the workspace keeps for more right-hand sides at the same sites and weights:
// surface tension's solve and then the predictor's share one (docs/math.md, (C6)). False if J could not
// be factorised or the solve failed. holds_jacobian_at tells whether a factorisation at those sites and
// weights is held; release_held_jacobian frees it.
bool solve_with_held_jacobian(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights,
                              std::span<const double> rhs, NewtonWorkspace& workspace, std::vector<double>& x,
                              OtProfile& profile);
bool holds_jacobian_at(const NewtonWorkspace& workspace, std::span<const Vec2> sites, std::span<const double> weights);
void release_held_jacobian(NewtonWorkspace& workspace);

// Milliseconds on a steady clock, for the phases of OtProfile.
class Stopwatch {
public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double milliseconds() const {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
    }

private:
    std::chrono::steady_clock::time_point start_;
};

}  // namespace otfluid::detail
