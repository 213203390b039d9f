// Semi-discrete optimal transport: find the weights for which every power cell holds its target area.
// The weights maximise the concave dual (docs/math.md, eq. (T1) without air, (T2) with a free surface);
// two methods, by name: damped Newton (default, KMT 2019) and NLopt's L-BFGS.
// Gauge: with a free surface the air weight is fixed at 0; without, the weights are reported with mean 0.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/power_diagram.hpp"

namespace otfluid {

enum class OtMethod { newton, lbfgs };
OtMethod parse_ot_method(std::string_view name);  // "newton" / "lbfgs"
std::string_view to_string(OtMethod method);

enum class OtStatus {
    converged,       // max relative area error ≤ tolerance
    limit_reached,   // max_evaluations diagrams built first
    stopped_early,   // the method stopped by itself above the tolerance (L-BFGS stall, Newton damping failed)
    singular,        // Newton: the area Jacobian could not be factorised
    failed,          // non-finite values or an internal error; `reason` says which
};
std::string_view to_string(OtStatus status);

// How a Newton step's linear system J δ = λ − |C| is solved (docs/benchmarks.md).
// Measured on the 2-core machine (docs/benchmarks.md): a whole cold solve to 1e-8 takes 3.9x (N = 10⁴)
// and 10x (N = 10⁵) longer with conjugate gradients than with SimplicialLDLT. Cholesky is the default.
enum class NewtonLinearSolver {
    cholesky,             // Eigen's SimplicialLDLT (AMD ordering): exact
    conjugate_gradient,   // Eigen's ConjugateGradient + IncompleteCholesky, residual ≤ min(1e-4, error)
};

struct OtDef {
    Box box;
    bool free_surface = false;            // true: the fluid does not fill the box; air weight fixed at 0
    OtMethod method = OtMethod::newton;
    DiagramBackend backend = DiagramBackend::cgal;
    double tolerance = 1e-6;              // on max_i |area_i − λ_i| / λ_i, fluid cells and the air
    int max_evaluations = 500;            // diagrams built, rejected line-search trials included
    bool keep_boundaries = false;         // store cell boundaries in the returned diagram
    int lbfgs_memory = 10;                // L-BFGS: number of stored correction pairs
    NewtonLinearSolver linear_solver = NewtonLinearSolver::cholesky;
};

struct OtResult {
    OtStatus status = OtStatus::failed;
    std::string reason;                   // readable; empty when converged
    std::vector<double> weights;          // one per site, in the gauge above
    double air_weight = 0.0;              // always 0 with a free surface (the gauge)
    PowerDiagram diagram;                 // at `weights`: areas and centroids without recomputing
    int evaluations = 0;                  // diagrams built
    int iterations = 0;                   // Newton steps taken (L-BFGS: equals evaluations)
    double max_relative_area_error = 0.0;
    double seconds = 0.0;
    bool start_had_empty_cells = false;   // the starting weights left a cell empty; they were repaired
    std::vector<double> error_history;    // max relative area error at the start and after each iterate
    std::vector<double> step_sizes;       // Newton: the damping α of each accepted step

    bool converged() const { return status == OtStatus::converged; }
};

// Solves for the weights. `target_areas`: one positive absolute area per site; without a free surface
// they must sum to the box area within 1e-9 relative (they are then rescaled to sum exactly), with one
// their sum is the fluid volume and must be below the box area. `initial_weights`: a warm start (same
// gauge as the result), or empty for the cold start of cold_start_weights().
// Throws otfluid::Error on bad input; every numerical outcome is a status.
OtResult solve_ot(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                  std::span<const double> initial_weights = {});

// Cold start with no empty cell: equal weights without air (each distinct site lies in its own cell),
// w_i = λ_i / π with air (each disk alone has its target area).
std::vector<double> cold_start_weights(std::span<const double> target_areas, bool free_surface);

// max_i |area_i − λ_i| / λ_i over the cells, and the air when free_surface (target |box| − Σλ).
double max_relative_area_error(const PowerDiagram& diagram, std::span<const double> target_areas,
                               bool free_surface);

// The dual g and its gradient ∂g/∂w_i = λ_i − |C_i| (eq. (T1)/(T2), air weight 0). For tests and studies.
struct DualEvaluation {
    double value = 0.0;
    std::vector<double> gradient;
    PowerDiagram diagram;
};
DualEvaluation evaluate_dual(std::span<const Vec2> sites, std::span<const double> target_areas,
                             std::span<const double> weights, const OtDef& def);

// The Jacobian of the cell areas with respect to the weights (eq. (N1)-(N2)), as (row, col, value)
// entries: off-diagonal −ℓ_ij / (2|y_i − y_j|), diagonal their negated row sum plus L_i^arc / (2 r_i),
// with r_i = sqrt(w_i): the diagram must have been built with air weight 0, the solver's gauge.
struct JacobianEntry {
    int row = 0;
    int col = 0;
    double value = 0.0;
};
std::vector<JacobianEntry> area_jacobian(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                         std::span<const double> weights, bool free_surface);

}  // namespace otfluid
