// Internal to the OT solvers: a validated problem (targets rescaled, air target), one diagram evaluation
// and the pieces both methods share. docs/math.md, "Semi-discrete optimal transport".
#pragma once

#include <chrono>
#include <memory>
#include <span>
#include <vector>

#include "otfluid/ot_solver.hpp"

namespace otfluid::detail {

struct OtProblem {
    std::span<const Vec2> sites;
    std::vector<double> targets;    // λ_i, rescaled to sum exactly to the box area without air
    double air_target = 0.0;        // |box| − Σλ with a free surface
    double mean_target = 0.0;       // the natural unit of weights (length²) and areas
    double min_target = 0.0;
    const OtDef* def = nullptr;

    std::size_t size() const { return targets.size(); }
    const SolverDef& solver() const { return def->solver; }
    // The diagram at `weights` (air weight 0 with a free surface); its time is added to profile.diagram_ms.
    PowerDiagram diagram(std::span<const double> weights, OtProfile& profile) const;
    double error(const PowerDiagram& diagram) const;     // max relative area error, air included
    // g(w) = Σ_i [ ∫_{C_i} |x − y_i|² dx − w_i |C_i| + λ_i w_i ], air weight 0 (docs/math.md, (T1)/(T2))
    double dual(const PowerDiagram& diagram, std::span<const double> weights) const;
    double smallest_area(const PowerDiagram& diagram) const;  // min over cells (and the air)
};

// Validates sites, targets, box and initial weights; throws otfluid::Error naming the offending value.
OtProblem make_problem(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                       std::span<const double> initial_weights);

// Without air the weights are defined up to a constant: report them with mean 0.
void apply_gauge(std::vector<double>& weights, bool free_surface);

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
