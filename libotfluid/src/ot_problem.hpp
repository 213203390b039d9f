// Internal to the OT solvers: a validated problem (targets rescaled, air target), one diagram evaluation
// and the pieces both methods share. docs/math.md, "Semi-discrete optimal transport".
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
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
    PowerDiagram diagram(std::span<const double> weights) const;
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

OtResult solve_lbfgs(const OtProblem& problem, std::vector<double> weights);
OtResult solve_newton(const OtProblem& problem, std::vector<double> weights);

// "1.23e-07": errors in messages, at the precision a reader needs.
inline std::string format_error(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

inline double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace otfluid::detail
