// Semi-discrete optimal transport: find the weights for which every power cell holds its target area.
// The weights maximise the concave dual (docs/math.md, eq. (T1) without air, (T2) with a free surface);
// two methods, by name: damped Newton (default, KMT 2019) and NLopt's L-BFGS.
// Gauge: with a free surface the air weight is fixed at 0; without, the weights are reported with mean 0.
// Two tiers: solve_ot for one solve, and OtSolver, which keeps its scratch memory between solves.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/build_config.hpp"
#include "otfluid/names.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

enum class OtMethod { newton, lbfgs };
inline constexpr std::array<EnumName<OtMethod>, 2> ot_method_names{{{OtMethod::newton, "newton"}, {OtMethod::lbfgs, "lbfgs"}}};
constexpr std::span<const EnumName<OtMethod>> names_of(OtMethod) { return ot_method_names; }
constexpr std::string_view kind_of(OtMethod) { return "OT method"; }

enum class OtStatus {
    converged,       // max relative area error ≤ tolerance
    limit_reached,   // max_evaluations diagrams built first
    stopped_early,   // the method stopped by itself above the tolerance (L-BFGS stall, Newton damping failed)
    singular,        // Newton: the area Jacobian could not be factorised
    failed,          // non-finite values or an internal error; `reason` says which
};
inline constexpr std::array<EnumName<OtStatus>, 5> ot_status_names{{{OtStatus::converged, "converged"},
                                                                     {OtStatus::limit_reached, "limit_reached"},
                                                                     {OtStatus::stopped_early, "stopped_early"},
                                                                     {OtStatus::singular, "singular"},
                                                                     {OtStatus::failed, "failed"}}};
constexpr std::span<const EnumName<OtStatus>> names_of(OtStatus) { return ot_status_names; }
constexpr std::string_view kind_of(OtStatus) { return "OT status"; }

// How a Newton step's linear system J δ = λ − |C| is solved (docs/design.md, "Newton linear solver";
// measurements in docs/benchmarks.md).
enum class NewtonLinearSolver {
    automatic,            // cholesky below automatic_cholmod_from unknowns, cholmod from there (where built in)
    cholesky,             // Eigen's SimplicialLDLT (AMD ordering): exact
    conjugate_gradient,   // Eigen's ConjugateGradient + IncompleteCholesky, residual ≤ min(1e-4, error)
    cholmod,              // CHOLMOD's supernodal Cholesky (nested dissection, OpenBLAS on one thread): exact;
                          // optional (OTFLUID_WITH_CHOLMOD)
    boomeramg,            // Hypre's conjugate gradients with one BoomerAMG V-cycle as preconditioner; optional
                          // (OTFLUID_WITH_HYPRE)
};
inline constexpr std::array<EnumName<NewtonLinearSolver>, 5> newton_linear_solver_names{
    {{NewtonLinearSolver::automatic, "auto"},
     {NewtonLinearSolver::cholesky, "cholesky"},
     {NewtonLinearSolver::conjugate_gradient, "conjugate_gradient"},
     {NewtonLinearSolver::cholmod, "cholmod"},
     {NewtonLinearSolver::boomeramg, "boomeramg"}}};
constexpr std::span<const EnumName<NewtonLinearSolver>> names_of(NewtonLinearSolver) { return newton_linear_solver_names; }
constexpr std::string_view kind_of(NewtonLinearSolver) { return "Newton linear solver"; }
// Where `automatic` changes from Eigen's simplicial LDLT to CHOLMOD, the measured crossover
// (docs/benchmarks.md, "Newton linear solvers").
inline constexpr std::size_t automatic_cholmod_from = 50000;
// Whether this build has the solver: cholmod and boomeramg are optional components (build_config.hpp), the
// others are always there.
constexpr bool built_in(NewtonLinearSolver kind) {
    if (kind == NewtonLinearSolver::cholmod) return build_has_cholmod;
    if (kind == NewtonLinearSolver::boomeramg) return build_has_boomeramg;
    return true;
}
// Why the solver cannot run in this build (the CMake option it needs), or empty when it can.
[[nodiscard]] std::string not_built_in_reason(NewtonLinearSolver kind);
// The solver `automatic` stands for at n unknowns (cholesky in a build without CHOLMOD); any other kind is
// itself.
constexpr NewtonLinearSolver resolved(NewtonLinearSolver kind, std::size_t n) {
    if (kind != NewtonLinearSolver::automatic) return kind;
    return n >= automatic_cholmod_from && built_in(NewtonLinearSolver::cholmod) ? NewtonLinearSolver::cholmod
                                                                                  : NewtonLinearSolver::cholesky;
}

// How a Newton step is damped (docs/math.md, (N6) and (N9)-(N10); docs/benchmarks.md): halving α until every
// cell keeps an area above ε0 and, for `armijo`, the dual rises by a fraction of what its slope promises,
// or, for `kmt` (Kitagawa, Mérigot & Thibert's test), the relative ℓ2 area error falls by (1 − α/2).
enum class NewtonLineSearch { armijo, kmt };
inline constexpr std::array<EnumName<NewtonLineSearch>, 2> newton_line_search_names{
    {{NewtonLineSearch::armijo, "armijo"}, {NewtonLineSearch::kmt, "kmt"}}};
constexpr std::span<const EnumName<NewtonLineSearch>> names_of(NewtonLineSearch) { return newton_line_search_names; }
constexpr std::string_view kind_of(NewtonLineSearch) { return "Newton line search"; }

// How to solve: the `[solver]` table of a scene (docs/scenes.md), the same fields under the same names.
struct SolverDef {
    OtMethod method = OtMethod::newton;
    DiagramBackend backend = DiagramBackend::cgal;
    double tolerance = 1e-4;              // on max_i |area_i − λ_i| / λ_i, fluid cells and the air; what a simulation
                                          // step needs (docs/benchmarks.md, "The tolerance a scene needs")
    int max_evaluations = 500;            // diagrams built, rejected line-search trials included
    NewtonLinearSolver linear_solver = NewtonLinearSolver::automatic;
    NewtonLineSearch line_search = NewtonLineSearch::armijo;
    int lbfgs_memory = 100;               // L-BFGS: number of stored correction pairs (2 N doubles each)

    friend bool operator==(const SolverDef&, const SolverDef&) = default;
};

// One problem: the box, whether there is air, and what to keep of the final diagram.
struct OtDef {
    Box box;
    bool free_surface = false;            // true: the fluid does not fill the box; air weight fixed at 0
    bool keep_boundaries = false;         // store cell boundaries in the returned diagram (for pictures)
    bool edge_midpoints = false;          // fill the diagrams' edge midpoints (what predict_weights needs)
    bool stop_at_hidden_start = false;    // Newton: a start that hides cells fails at once, unrepaired (the
                                          // adaptive step halves instead: docs/math.md, (S8))
    bool smooth_start = false;            // Newton: start from the initial weights' quadratic fit in the sites,
                                          // which hides no cell (docs/math.md, (S9)); the stepper asks for it
                                          // after moves that would hide cells
    std::vector<Obstacle> obstacles;      // the fluid domain is the box minus these (otfluid/obstacles.hpp)
    SolverDef solver;
    bool update_diagrams = true;          // DiagramDef::update_in_place for the solve's diagrams (same results;
                                          // false for cross-checks and benchmarks)
};

// Where a solve's time went, in milliseconds. The phases do not overlap and sum to total_ms up to the
// bookkeeping between them; diagram_ms counts every diagram, whichever phase built it.
struct OtProfile {
    double start_ms = 0.0;          // the starting diagram, the repair of empty cells, the volume fit (N8)
    double jacobian_ms = 0.0;       // Newton: assembling the pinned area Jacobian (N1)-(N4)
    double factorisation_ms = 0.0;  // Newton: ordering, analysis and numeric factorisation (CG: preconditioner)
    double linear_solve_ms = 0.0;   // Newton: solving J δ = λ − |C| with the factors (CG: the iterations)
    double line_search_ms = 0.0;    // Newton: trial diagrams and their tests (N6), (N9)-(N10); L-BFGS: all of its evaluations
    double diagram_ms = 0.0;        // of the above, the time spent building power diagrams
    double total_ms = 0.0;
    int rejected_steps = 0;         // Newton: line-search trials that were not accepted

    // Field by field: the profile of several solves (a time step's sub-steps).
    OtProfile& operator+=(const OtProfile& other);
};

// The one list of OtProfile's fields: v(name, member pointer) for the six phases in the order of the
// metrics columns and the JSON keys, then, with visit_ot_profile_fields, total_ms and rejected_steps.
// The summary, metrics.csv, `solve --json`, the benchmark and += all go through it.
template <class Visitor>
void visit_ot_profile_phases(Visitor&& v) {
    v("start_ms", &OtProfile::start_ms);
    v("jacobian_ms", &OtProfile::jacobian_ms);
    v("factorisation_ms", &OtProfile::factorisation_ms);
    v("linear_solve_ms", &OtProfile::linear_solve_ms);
    v("line_search_ms", &OtProfile::line_search_ms);
    v("diagram_ms", &OtProfile::diagram_ms);
}
template <class Visitor>
void visit_ot_profile_fields(Visitor&& v) {
    visit_ot_profile_phases(v);
    v("total_ms", &OtProfile::total_ms);
    v("rejected_steps", &OtProfile::rejected_steps);
}

inline OtProfile& OtProfile::operator+=(const OtProfile& other) {
    visit_ot_profile_fields([&](const char*, auto member) { this->*member += other.*member; });
    return *this;
}

struct [[nodiscard]] OtResult {
    OtStatus status = OtStatus::failed;
    std::string reason;                   // readable; empty when converged
    std::vector<double> weights;          // one per site, in the gauge above
    PowerDiagram diagram;                 // at `weights`: areas and centroids without recomputing
    int evaluations = 0;                  // diagrams built
    int newton_steps = 0;                 // Newton steps accepted (0 for L-BFGS)
    double max_relative_area_error = 0.0;
    bool start_had_empty_cells = false;   // the starting weights left a cell empty; they were repaired
    bool stopped_at_hidden_start = false; // ...or, with OtDef::stop_at_hidden_start, the solve stopped there
    std::vector<double> error_history;    // max relative area error at the start and after each iterate
    std::vector<double> step_sizes;       // Newton: the damping α of each accepted step
    OtProfile profile;

    bool converged() const { return status == OtStatus::converged; }
};

// Starting weights for a solve at moved sites, predicted from the solve before the move
// (OtSolver::predict_weights).
struct WeightPrediction {
    std::vector<double> weights;          // in the solver's gauge
    bool solved = false;                  // false: the linear system failed, and weights are the previous ones
    OtProfile profile;                    // jacobian_ms, factorisation_ms, linear_solve_ms and total_ms
};

// A reusable solver: the same results as solve_ot, with scratch memory kept from one solve to the next
// (the stepper solves thousands of times). Not thread-safe; one per thread.
class OtSolver {
public:
    OtSolver();
    ~OtSolver();
    OtSolver(OtSolver&&) noexcept;
    OtSolver& operator=(OtSolver&&) noexcept;

    // As solve_ot below.
    OtResult solve(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                   std::span<const double> initial_weights = {});

    // The first-order weight predictor (docs/math.md, (S4)). `previous` is a solve of this problem at
    // `sites`, which then move by `moves`. Returns w + δ with J(w) δ = λ − |C| − (∂|C|/∂y)·moves at
    // previous.diagram (the Jacobian of (N1)-(N5), solved by def.solver.linear_solver), so that the cells
    // at the moved sites miss their targets by O(|moves|²) (by O(|moves|) with the previous weights).
    // Builds no diagram. Throws otfluid::Error when the sizes differ.
    WeightPrediction predict_weights(const OtResult& previous, std::span<const Vec2> sites, std::span<const Vec2> moves,
                                     std::span<const double> target_areas, const OtDef& def);

    // Solves J_w μ = rhs with the area Jacobian of (N1)-(N2) at `at`, a solve of this problem at `sites`,
    // pinned and projected as Newton's system (N3)-(N5), and keeps the factorisation: predict_weights from
    // the same solve reuses it instead of factorising again (docs/math.md, (C6)), and frees it (the solves
    // in between keep their own factorisations and leave it alone). Empty when J could not be factorised or the solve failed; the time goes to
    // *profile's jacobian, factorisation and linear-solve phases when given. Throws otfluid::Error when
    // the sizes differ.
    std::vector<double> solve_area_jacobian(const OtResult& at, std::span<const Vec2> sites,
                                            std::span<const double> rhs, std::span<const double> target_areas,
                                            const OtDef& def, OtProfile* profile = nullptr);

    // How the diagrams of this solver's solves were made so far (fresh or updated, with CGAL).
    DiagramBuildCounts diagram_counts() const;

private:
    struct Workspace;
    std::unique_ptr<Workspace> workspace_;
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
[[nodiscard]] std::vector<double> cold_start_weights(std::span<const double> target_areas, bool free_surface);

// max_i |area_i − λ_i| / λ_i over the cells, and the air when free_surface (target |box| − Σλ).
[[nodiscard]] double max_relative_area_error(const PowerDiagram& diagram, std::span<const double> target_areas,
                                             bool free_surface);

// The dual g and its gradient ∂g/∂w_i = λ_i − |C_i| (eq. (T1)/(T2), air weight 0). For tests and studies.
struct DualEvaluation {
    double value = 0.0;
    std::vector<double> gradient;
    PowerDiagram diagram;
};
[[nodiscard]] DualEvaluation evaluate_dual(std::span<const Vec2> sites, std::span<const double> target_areas,
                                           std::span<const double> weights, const OtDef& def);

// The first-order change of every cell's area when the sites move by `moves` at fixed weights
// (docs/math.md, (S4)): Σ_j (∂|C_i|/∂y_j)·moves_j, from the shared edges (their lengths and midpoints) and,
// with a free surface, the arcs (Cell::arc_normal). `diagram` must be the one at `sites`.
[[nodiscard]] std::vector<double> area_change_of_moves(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                                       std::span<const Vec2> moves);

// The transposed product of area_change_of_moves: J_yᵀ μ, the site gradient of Σ_i μ_i |C_i| at fixed
// weights (docs/math.md, (C7)); surface tension's force through the transport needs it. Same diagram
// requirements as area_change_of_moves.
[[nodiscard]] std::vector<Vec2> area_change_of_moves_transposed(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                                                std::span<const double> multipliers);

// The Jacobian of the cell areas with respect to the weights (eq. (N1)-(N2)), as (row, col, value)
// entries: off-diagonal −ℓ_ij / (2|y_i − y_j|), diagonal their negated row sum plus L_i^arc / (2 r_i),
// with r_i = sqrt(w_i): the diagram must have been built with air weight 0, the solver's gauge.
struct JacobianEntry {
    int row = 0;
    int col = 0;
    double value = 0.0;
};
[[nodiscard]] std::vector<JacobianEntry> area_jacobian(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                                       std::span<const double> weights, bool free_surface);

}  // namespace otfluid
