// Damped Newton for the OT dual (Kitagawa, Mérigot & Thibert 2019; docs/math.md, "Damped Newton").
// A solve reads as its phases:
//   start_without_empty_cells   the starting diagram, empty cells repaired (N7)
//   fit_fluid_volume            a cold start with air: all weights shifted to hold the fluid volume (N8)
//   assemble_system             J δ = λ − |C| with the area Jacobian (N1)-(N2), pinned per group (N4)-(N5)
//   solve_system                the linear solve (NewtonLinearSolver)
//   damped_step                 halve α until the areas stay above a floor and the dual rises enough (N9)-(N10)
//                               (NewtonLineSearch::armijo) or the ℓ2 error falls (N6) (NewtonLineSearch::kmt)
// and stops on the max relative area error.
#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>

#include "linear_solver.hpp"
#include "ot_problem.hpp"
#include "otfluid/format.hpp"

namespace otfluid::detail {

// A factorisation of J at one diagram kept for a second right-hand side there (hold_jacobian_at below):
// surface tension's solve and then the predictor's share it (docs/math.md, (C6)). It has its own solver,
// so that Newton's factorisations in between cannot overwrite it.
struct HeldJacobian {
    std::vector<Vec2> sites;           // the diagram it was factorised at: its sites and weights
    std::vector<double> weights;
    std::vector<int> group;            // the pinned system's groups and pins (N4)-(N5)
    std::vector<int> pins;
    NewtonLinearSolver kind = NewtonLinearSolver::cholesky;
    std::unique_ptr<LinearSolver> solver;
    bool valid = false;
};

// The linear system of one Newton step and its solver, kept from one step (and one solve) to the next.
struct NewtonWorkspace {
    std::vector<double> coupling;      // per diagram edge: its off-diagonal Jacobian entry (0: no coupling)
    std::vector<double> diagonal;
    std::vector<int> column_fill;
    SparseMatrix jacobian;
    Vector rhs;
    Vector step;
    std::vector<double> trial;
    PowerDiagram candidate;        // the line search's trial diagram; its memory is reused from trial to trial
    NewtonLinearSolver linear_solver_kind = NewtonLinearSolver::cholesky;
    std::unique_ptr<LinearSolver> linear_solver;
    bool factor_from_this_solve = false;   // the solver holds a factor of this solve's own (solve_system)
    HeldJacobian held;

    LinearSolver& solver_for(NewtonLinearSolver requested, std::size_t n) {
        const NewtonLinearSolver kind = resolved(requested, n);
        if (!linear_solver || kind != linear_solver_kind) {
            linear_solver = make_linear_solver(kind);
            linear_solver_kind = kind;
        }
        return *linear_solver;
    }
};

void NewtonWorkspaceDeleter::operator()(NewtonWorkspace* workspace) const { delete workspace; }
NewtonWorkspacePtr make_newton_workspace() { return NewtonWorkspacePtr(new NewtonWorkspace); }

namespace {

int find_root(std::vector<int>& parent, int i) {
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

// The connected groups of cells (linked by edges of positive length): the root site of each site.
std::vector<int> cell_groups(std::size_t n, const PowerDiagram& diagram, const std::vector<double>& coupling) {
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    for (std::size_t k = 0; k < diagram.edges.size(); ++k)
        if (coupling[k] != 0.0) {
            const int a = find_root(parent, diagram.edges[k].i);
            const int b = find_root(parent, diagram.edges[k].j);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
    for (std::size_t i = 0; i < n; ++i) parent[i] = find_root(parent, static_cast<int>(i));
    return parent;
}

// The gauge (docs/math.md, (N4)): a connected group of cells that touches no air can shift its weights
// together without changing any area, so one weight per such group is pinned (δ = 0). Returns the pins.
std::vector<int> pinned_sites(const PowerDiagram& diagram, const std::vector<int>& group, bool free_surface) {
    const std::size_t n = group.size();
    std::vector<char> touches_air(n, 0);
    if (free_surface)
        for (std::size_t i = 0; i < n; ++i)
            if (diagram.cells[i].arc_length > 0.0) touches_air[group[i]] = 1;
    std::vector<int> pins;
    for (std::size_t i = 0; i < n; ++i)
        if (group[i] == static_cast<int>(i) && !touches_air[i]) pins.push_back(static_cast<int>(i));
    return pins;
}

// In a group that touches no air the areas can only trade among themselves, so J δ = λ − |C| is
// solvable only if the group's residuals sum to 0. Rounding leaves ~N·1e-17 of total area over;
// pinning alone would pour all of it into the pinned cell (a relative error floor of ~1e-9 at
// N = 10⁴). Projecting out each pinned group's mean residual spreads it evenly instead (N5).
void project_group_means(Vector& rhs, const std::vector<int>& group, const std::vector<int>& pins) {
    const std::size_t n = group.size();
    std::vector<double> sum(n, 0.0);
    std::vector<int> count(n, 0);
    std::vector<char> pinned_group(n, 0);
    for (int p : pins) pinned_group[group[p]] = 1;
    for (std::size_t i = 0; i < n; ++i)
        if (pinned_group[group[i]]) {
            sum[group[i]] += rhs[static_cast<Eigen::Index>(i)];
            ++count[group[i]];
        }
    for (std::size_t i = 0; i < n; ++i)
        if (pinned_group[group[i]]) rhs[static_cast<Eigen::Index>(i)] -= sum[group[i]] / count[group[i]];
}

// Raises the weight of every empty cell just enough that its site wins a small neighbourhood of itself
// (docs/math.md, (N7)): w_i = max_j (w_j − |y_i − y_j|²) + m with m = ¼ min_j |y_i − y_j|², so that
// no neighbour's own site is lost (that needs m < 2 |y_i − y_j|²); with air also w_i ≥ m so its disk has
// a radius. Cells are raised in index order with the weights already raised: deterministic. O(N) per
// empty cell, and only a few are empty after a time step.
void raise_empty_cells(const OtProblem& problem, const PowerDiagram& diagram, std::vector<double>& weights) {
    const std::size_t n = weights.size();
    for (std::size_t i = 0; i < n; ++i) {
        if (!diagram.cells[i].empty()) continue;
        double best = -std::numeric_limits<double>::infinity();
        double nearest = std::numeric_limits<double>::infinity();
        for (std::size_t j = 0; j < n; ++j) {
            if (j == i) continue;
            const double d2 = squared_norm(problem.sites[j] - problem.sites[i]);
            if (d2 <= 0.0) continue;  // a duplicate site cannot be separated by weights
            best = std::max(best, weights[j] - d2);
            nearest = std::min(nearest, d2);
        }
        if (!std::isfinite(nearest)) continue;
        const double margin = 0.25 * nearest;
        weights[i] = std::max(weights[i], best + margin);
        if (problem.def->free_surface) weights[i] = std::max(weights[i], margin);
    }
}

// (S9) The weights' smooth part: the least-squares fit of `weights` by a quadratic (degree 2) or affine
// (degree 1) function of the site, q(y) = a + b·y + yᵀQy. A power diagram with w_i = q(y_i) is the Voronoi
// diagram of the sites in the metric I − Q, mapped by an affine bijection, so while I − Q is positive
// definite no cell is hidden, except where the box clips the mapped cell away. Q's eigenvalues are
// capped at ½ to keep it so; with air w_i ≥ λ_i/π, the predictor's floor (S4), so every disk has a radius.
// After an impact the fit keeps the pressure's large-scale gradient, which equal weights lose.
std::vector<double> smooth_fit_weights(const OtProblem& problem, std::span<const double> weights, int degree) {
    const std::size_t n = weights.size();
    Vec2 centre;
    for (const Vec2& y : problem.sites) centre += y / static_cast<double>(n);
    const double scale = std::sqrt(problem.box_area());   // coordinates of order 1 for the normal equations
    const Eigen::Index terms = degree == 2 ? 6 : 3;
    const auto basis = [&](Vec2 y) {
        const Vec2 d = (y - centre) / scale;
        Eigen::VectorXd b(terms);
        if (degree == 2) b << 1.0, d.x, d.y, d.x * d.x, d.x * d.y, d.y * d.y;
        else b << 1.0, d.x, d.y;
        return b;
    };
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(terms, terms);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(terms);
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::VectorXd b = basis(problem.sites[i]);
        normal += b * b.transpose();
        rhs += weights[i] * b;
    }
    const Eigen::VectorXd c = normal.ldlt().solve(rhs);
    // In site coordinates Q = [[c3, c4/2], [c4/2, c5]] / scale².
    Eigen::Matrix2d q = Eigen::Matrix2d::Zero();
    if (degree == 2) {
        q << c[3], 0.5 * c[4], 0.5 * c[4], c[5];
        q /= scale * scale;
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(q);
        q = eigen.eigenvectors() * eigen.eigenvalues().cwiseMin(0.5).asDiagonal() * eigen.eigenvectors().transpose();
    }
    std::vector<double> fitted(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vec2 d = problem.sites[i] - centre;
        double w = c[0] + (c[1] * d.x + c[2] * d.y) / scale + q(0, 0) * d.x * d.x + 2.0 * q(0, 1) * d.x * d.y + q(1, 1) * d.y * d.y;
        if (problem.def->free_surface) w = std::max(w, problem.targets[i] / std::numbers::pi);
        fitted[i] = std::isfinite(w) ? w : 0.0;
    }
    return fitted;
}

bool has_empty_cell(const PowerDiagram& diagram) {
    return std::any_of(diagram.cells.begin(), diagram.cells.end(), [](const Cell& c) { return c.empty(); });
}

// The relative ℓ2 area error E of (N6), air included. The damping test measures progress in this norm,
// as KMT do; only the stopping test uses the max norm. With the max norm, one cell that gets slightly
// worse rejects a step that improves all others: on 1000 sites clustered in a corner with air it stalled
// at 0.91 after 300 evaluations, where the ℓ2 test converges in 50 (docs/validation.md). Without air the
// cells always tile the box, so the mean area error is rounding that no step can remove; it is taken out
// first, or it becomes a floor the damping test cannot pass (N = 10⁵: stalled at 2.5e-10 after 31
// rejected diagrams).
double relative_l2_error(const OtProblem& problem, const PowerDiagram& d) {
    const std::size_t n = problem.size();
    const bool free_surface = problem.def->free_surface;
    double mean = 0.0;
    if (!free_surface) {
        for (std::size_t i = 0; i < n; ++i) mean += d.cells[i].area - problem.targets[i];
        mean /= static_cast<double>(n);
    }
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double e = (d.cells[i].area - problem.targets[i] - mean) / problem.targets[i];
        sum += e * e;
    }
    if (free_surface) {
        const double e = (d.air_area() - problem.air_target) / problem.air_target;
        sum += e * e;
    }
    return std::sqrt(sum);
}

// Above this many hidden cells at the start, Newton goes straight to the fallbacks (docs/math.md, (N7)): the
// raising rounds mend a few hidden cells, not the clusters an impact hides.
constexpr std::size_t max_hidden_to_raise = 10;

// The diagram Newton starts from, with no empty cell (its Jacobian row would vanish): the given weights,
// else those weights with the empty cells raised (N7, up to three times: raising one cell can empty
// another), else their quadratic, then affine, fit in the sites (S9), else (with air) equal weights at
// their mean, else the cold start, else equal weights (each distinct site lies in its own cell). Empty
// when even that leaves a cell empty (a duplicated site); result.reason then says which.
struct Start {
    PowerDiagram diagram;
    bool ok = false;
    // The damping's last α before the first step, which tries 2α (damped_step). A start that hid cells,
    // repaired or replaced, is far from the solution: after an impact the full step was halved three times
    // in most solves, so it tries ¼ first (S9).
    double alpha = 1.0;
};
constexpr double restart_alpha = 0.125;

Start start_without_empty_cells(const OtProblem& problem, std::vector<double>& weights, OtResult& result) {
    const Stopwatch watch;
    const SolverDef& solver = problem.solver();
    const bool free_surface = problem.def->free_surface;
    Start start;
    if (problem.def->smooth_start && !problem.def->stop_at_hidden_start) {
        weights = smooth_fit_weights(problem, weights, 2);
        start.alpha = restart_alpha;
    }
    start.diagram = problem.gauged_diagram(weights, result.profile);
    ++result.evaluations;
    if (has_empty_cell(start.diagram)) {
        result.start_had_empty_cells = true;
        if (problem.def->stop_at_hidden_start) {
            result.stopped_at_hidden_start = true;
            result.reason = "the start hides " + std::to_string(hidden_cells(start.diagram)) + " cells";
            result.profile.start_ms += watch.milliseconds();
            return start;
        }
        start.alpha = restart_alpha;
        double warm_mean = 0.0;
        for (const double w : weights) warm_mean += w / static_cast<double>(weights.size());
        // Raising cells one at a time mends a few hidden cells; a cluster of them (an impact) it does not, and
        // the three rounds would cost three diagrams for nothing.
        const std::size_t hidden = hidden_cells(start.diagram);
        const int rounds = hidden <= max_hidden_to_raise ? 3 : 0;
        for (int attempt = 0; attempt < rounds && has_empty_cell(start.diagram) && result.evaluations < solver.max_evaluations;
             ++attempt) {
            raise_empty_cells(problem, start.diagram, weights);
            problem.gauged_diagram(weights, start.diagram, result.profile);
            ++result.evaluations;
        }
        // The smooth part of the warm start (S9): quadratic, then affine, in the sites; they hide no cell and
        // keep the pressure's gradient. Then, with air, equal weights at the warm start's mean keep every cell
        // (N7) and the weights' scale, which after an impact is many times the cold start's λ/π.
        std::vector<std::vector<double>> fallbacks;
        if (has_empty_cell(start.diagram)) {
            fallbacks.push_back(smooth_fit_weights(problem, weights, 2));
            fallbacks.push_back(smooth_fit_weights(problem, weights, 1));
        }
        if (free_surface && warm_mean > 0.0) fallbacks.emplace_back(problem.size(), warm_mean);
        fallbacks.push_back(cold_start_weights(problem.targets, free_surface));
        fallbacks.emplace_back(problem.size(), free_surface ? problem.mean_target / 3.141592653589793 : 0.0);
        for (auto& candidate : fallbacks) {
            if (!has_empty_cell(start.diagram) || result.evaluations >= solver.max_evaluations) break;
            weights = std::move(candidate);
            problem.gauged_diagram(weights, start.diagram, result.profile);
            ++result.evaluations;
        }
    }
    start.ok = !has_empty_cell(start.diagram);
    if (!start.ok) {
        std::size_t empty = 0;
        while (!start.diagram.cells[empty].empty()) ++empty;
        result.reason = "cell " + std::to_string(empty) +
                        " stays empty even with equal weights (is its site a duplicate of another?)";
    }
    result.profile.start_ms += watch.milliseconds();
    return start;
}

// (N8) The cold start with air, w_i = λ_i / π, leaves the disks mostly apart: they hold the fluid volume
// only once the weights are a few times larger. Shifting
// every weight by s leaves the power diagram unchanged (only the disks grow), so no cell shrinks and none
// can empty; the fluid area F(s) grows with slope F'(s) = Σ_i L_i^arc / (2 r_i) and is concave, so Newton's
// iteration from s = 0 rises monotonically towards F(s) = Σλ. Each step costs a diagram; it stops within
// 1% of the volume (the finer fits measured cost more diagrams than they saved: docs/benchmarks.md).
constexpr double volume_fit_tolerance = 1e-2;

void fit_fluid_volume(const OtProblem& problem, std::vector<double>& weights, PowerDiagram& diagram, OtResult& result) {
    const Stopwatch watch;
    const double volume = problem.box_area() - problem.air_target;
    const std::vector<double> base = weights;
    double shift = 0.0;
    for (int step = 0; step < 8 && result.evaluations < problem.solver().max_evaluations; ++step) {
        const double fluid = diagram.fluid_area();
        if (!(volume - fluid > volume_fit_tolerance * volume)) break;
        double slope = 0.0;
        for (std::size_t i = 0; i < weights.size(); ++i) slope += arc_stiffness(diagram.cells[i].arc_length, weights[i]);
        if (!(slope > 0.0)) break;
        shift += (volume - fluid) / slope;
        for (std::size_t i = 0; i < weights.size(); ++i) weights[i] = base[i] + shift;
        problem.gauged_diagram(weights, diagram, result.profile);
        ++result.evaluations;
    }
    result.profile.start_ms += watch.milliseconds();
}

// J δ = λ − |C|  (N3) at `weights`, with one weight per air-free group pinned (N4) and each pinned
// group's mean residual projected out (N5), into workspace.jacobian and workspace.rhs. The entries are
// area_jacobian_parts(), the ones area_jacobian() lists; the matrix is written column by column straight from
// the diagram's edges, sorted by (i, j): column c gets its rows i < c from the edges (i, c) before its
// diagonal and its rows j > c from the edges (c, j) after it, already in order (Eigen's setFromTriplets
// sorting them was half the assembly at N = 10⁶). The predictor (S4) subtracts the first-order area change
// of the site moves, `area_shift`, from the right-hand side.
void assemble_system(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights,
                     NewtonWorkspace& workspace, std::span<const double> area_shift = {}) {
    const std::size_t n = problem.size();
    const std::vector<SharedEdge>& edges = diagram.edges;
    std::vector<double>& coupling = workspace.coupling;
    std::vector<double>& diagonal = workspace.diagonal;
    area_jacobian_parts(diagram, problem.sites, weights, problem.def->free_surface, coupling, diagonal);
    const std::vector<int> group = cell_groups(n, diagram, coupling);
    const std::vector<int> pins = pinned_sites(diagram, group, problem.def->free_surface);
    std::vector<char> pinned(n, 0);
    for (int p : pins) pinned[static_cast<std::size_t>(p)] = 1;
    const auto kept = [&](std::size_t k) {
        return coupling[k] != 0.0 && !pinned[static_cast<std::size_t>(edges[k].i)] && !pinned[static_cast<std::size_t>(edges[k].j)];
    };

    SparseMatrix& jacobian = workspace.jacobian;
    std::vector<int>& fill = workspace.column_fill;
    fill.assign(n + 1, 1);  // every column has its diagonal
    fill[0] = 0;
    for (std::size_t k = 0; k < edges.size(); ++k)
        if (kept(k)) {
            ++fill[static_cast<std::size_t>(edges[k].i) + 1];
            ++fill[static_cast<std::size_t>(edges[k].j) + 1];
        }
    for (std::size_t c = 0; c < n; ++c) fill[c + 1] += fill[c];
    jacobian = SparseMatrix(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    jacobian.resizeNonZeros(fill[n]);
    int* outer = jacobian.outerIndexPtr();
    int* inner = jacobian.innerIndexPtr();
    double* value = jacobian.valuePtr();
    std::copy(fill.begin(), fill.end(), outer);
    const auto put = [&](std::size_t column, int row, double v) {
        const int at = fill[column]++;
        inner[at] = row;
        value[at] = v;
    };
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
        put(i, static_cast<int>(i), pinned[i] ? 1.0 : diagonal[i]);
        for (; k < edges.size() && static_cast<std::size_t>(edges[k].i) == i; ++k)
            if (kept(k)) {
                put(i, edges[k].j, coupling[k]);
                put(static_cast<std::size_t>(edges[k].j), edges[k].i, coupling[k]);
            }
    }

    workspace.rhs.resize(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i)
        workspace.rhs[static_cast<Eigen::Index>(i)] =
            problem.targets[i] - diagram.cells[i].area - (area_shift.empty() ? 0.0 : area_shift[i]);
    project_group_means(workspace.rhs, group, pins);
    for (int p : pins) workspace.rhs[p] = 0.0;
}

// Conjugate-gradient iterations, each one solve with the kept factor and one product with J, that a later
// step may spend before it factorises its own J: a factorisation costs about ten such solves at N = 10⁵.
constexpr int near_iterations = 8;

// Solves the assembled system into workspace.step; false if the matrix could not be factorised or the
// solve failed (the Jacobian is SPD after pinning, so this means non-finite or degenerate input). An
// iterative solver may stop at a relative residual of min(1e-4, error) (linear_solver.cpp). With
// `reuse_factor` (a later step of the same solve, whose factor was kept) it first tries conjugate gradients
// preconditioned with the last step's factor to that same residual, and factorises only when they do not
// get there in near_iterations. Only within one solve: a solve's steps then depend on its own systems alone,
// as a run resumed from a dump needs.
bool solve_system(const OtProblem& problem, double error, bool reuse_factor, NewtonWorkspace& workspace,
                  OtProfile& profile) {
    LinearSolver& solver = workspace.solver_for(problem.solver().linear_solver, problem.size());
    solver.set_geometry(problem.sites);
    const double forcing = std::min(1e-4, error);
    // Up to max_unknowns_to_spend_memory the last numeric factor stays between the steps, to precondition
    // the next step's system; above, it is freed after each solve (the line search's diagrams follow).
    const bool keep_factor = problem.size() <= max_unknowns_to_spend_memory;
    if (reuse_factor && keep_factor && workspace.factor_from_this_solve &&
        solver.solve_near(workspace.jacobian, workspace.rhs, forcing, near_iterations, workspace.step, profile)) {
        return true;
    }
    const bool solved = solver.factorise(workspace.jacobian, profile) &&
                        solver.solve(workspace.rhs, forcing, workspace.step, profile);
    workspace.factor_from_this_solve = solved && keep_factor;
    // Above the limit the line search's diagrams need the memory more than the factor does.
    if (!keep_factor) solver.release();
    return solved;
}

enum class Damping { accepted, out_of_evaluations, no_acceptable_step };

// The dual's directional derivative along the step, Σ_i (λ_i − |C_i|) δ_i: the gradient of (T1)-(T2) along δ (N9).
double directional_derivative(const OtProblem& problem, const PowerDiagram& diagram, const Vector& step) {
    double slope = 0.0;
    for (std::size_t i = 0; i < problem.size(); ++i)
        slope += (problem.targets[i] - diagram.cells[i].area) * step[static_cast<Eigen::Index>(i)];
    return slope;
}

// Armijo's condition on the concave dual (N9): g(w + αδ) ≥ g(w) + c α gᵀδ, c = 1e-4. Once the promised rise
// is below 1e-8 of g itself, rounding in g's sum would decide it; the same condition is then tested on the
// slope at the trial point, which has no cancellation (N10, Hager & Zhang's approximate Armijo condition):
// ∇g(w + αδ)ᵀδ ≥ −(1 − 2c) ∇g(w)ᵀδ.
bool sufficient_increase(const OtProblem& problem, const PowerDiagram& candidate, std::span<const double> trial,
                         double current_dual, double slope, double alpha, const Vector& step) {
    constexpr double c = 1e-4;
    if (alpha * slope > 1e-8 * std::abs(current_dual))
        return problem.dual(candidate, trial) - current_dual >= c * alpha * slope;
    return directional_derivative(problem, candidate, step) >= -(1.0 - 2.0 * c) * slope;
}



// Damping: halve α until the smallest area stays above `area_floor` (ε0 of (N6)) and the step makes
// progress: Armijo's condition on the dual (N9)-(N10), or KMT's decrease of the relative ℓ2 error by
// (1 − α/2) (N6). Either way every accepted step keeps every cell above ε0 > 0: none is ever empty. The
// search starts at twice the last accepted α rather than at 1: far from the solution it saves the halvings
// that every step would repeat, near it α is back to 1 after a few steps.
// On acceptance `weights`, `diagram`, `error` and `alpha` describe the new iterate.
Damping damped_step(const OtProblem& problem, double area_floor, NewtonWorkspace& workspace, std::vector<double>& weights,
                    PowerDiagram& diagram, double& error, double& alpha, OtResult& result) {
    const Stopwatch watch;
    const std::size_t n = problem.size();
    const bool armijo = problem.solver().line_search == NewtonLineSearch::armijo;
    // Each test reads only its own measures of the current point: KMT's the ℓ2 error, Armijo's the dual and
    // its slope, where δ solves J δ = λ − |C| with J positive definite, so the slope is positive up to
    // rounding (N9).
    const double current_l2 = armijo ? 0.0 : relative_l2_error(problem, diagram);
    const double current_dual = armijo ? problem.dual(diagram, weights) : 0.0;
    const double slope = armijo ? std::max(0.0, directional_derivative(problem, diagram, workspace.step)) : 0.0;
    std::vector<double>& trial = workspace.trial;
    trial.resize(n);
    Damping outcome = Damping::no_acceptable_step;
    double trial_alpha = std::min(1.0, 2.0 * alpha);
    for (int halvings = 0; halvings <= 30; ++halvings, trial_alpha *= 0.5) {
        if (result.evaluations >= problem.solver().max_evaluations) {
            outcome = Damping::out_of_evaluations;
            break;
        }
        for (std::size_t i = 0; i < n; ++i) trial[i] = weights[i] + trial_alpha * workspace.step[static_cast<Eigen::Index>(i)];
        PowerDiagram& candidate = workspace.candidate;
        problem.gauged_diagram(trial, candidate, result.profile);
        ++result.evaluations;
        const bool progress =
            armijo ? sufficient_increase(problem, candidate, trial, current_dual, slope, trial_alpha, workspace.step)
                   : relative_l2_error(problem, candidate) <= (1.0 - 0.5 * trial_alpha) * current_l2;
        if (problem.smallest_area(candidate) >= area_floor && progress) {
            weights.swap(trial);
            std::swap(diagram, candidate);
            error = problem.error(diagram);
            alpha = trial_alpha;
            outcome = Damping::accepted;
            break;
        }
        ++result.profile.rejected_steps;
    }
    result.profile.line_search_ms += watch.milliseconds();
    return outcome;
}

}  // namespace

bool solve_predictor_system(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights,
                            std::span<const double> area_shift, NewtonWorkspace& workspace, std::vector<double>& step,
                            OtProfile& profile) {
    const Stopwatch watch;
    assemble_system(problem, diagram, weights, workspace, area_shift);
    profile.jacobian_ms += watch.milliseconds();
    workspace.factor_from_this_solve = false;
    if (!solve_system(problem, problem.solver().tolerance, false, workspace, profile)) return false;
    step.assign(workspace.step.data(), workspace.step.data() + workspace.step.size());
    return true;
}

bool holds_jacobian_at(const NewtonWorkspace& workspace, std::span<const Vec2> sites, std::span<const double> weights) {
    const HeldJacobian& held = workspace.held;
    return held.valid && std::equal(sites.begin(), sites.end(), held.sites.begin(), held.sites.end()) &&
           std::equal(weights.begin(), weights.end(), held.weights.begin(), held.weights.end());
}

void release_held_jacobian(NewtonWorkspace& workspace) {
    HeldJacobian& held = workspace.held;
    held.valid = false;
    if (held.solver) held.solver->release();
}

bool solve_with_held_jacobian(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights,
                              std::span<const double> rhs, NewtonWorkspace& workspace, std::vector<double>& x,
                              OtProfile& profile) {
    HeldJacobian& held = workspace.held;
    const std::size_t n = problem.size();
    if (!holds_jacobian_at(workspace, problem.sites, weights)) {
        held.valid = false;
        const Stopwatch watch;
        assemble_system(problem, diagram, weights, workspace);
        held.group = cell_groups(n, diagram, workspace.coupling);
        held.pins = pinned_sites(diagram, held.group, problem.def->free_surface);
        profile.jacobian_ms += watch.milliseconds();
        const NewtonLinearSolver kind = resolved(problem.solver().linear_solver, n);
        if (!held.solver || kind != held.kind) {
            held.solver = make_linear_solver(kind);
            held.kind = kind;
        }
        held.sites.assign(problem.sites.begin(), problem.sites.end());
        held.weights.assign(weights.begin(), weights.end());
        held.solver->set_geometry(held.sites);
        if (!held.solver->factorise(workspace.jacobian, profile)) return false;
        held.valid = true;
    }
    // The right-hand side pinned and projected as Newton's (N4)-(N5).
    Vector b(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) b[static_cast<Eigen::Index>(i)] = rhs[i];
    project_group_means(b, held.group, held.pins);
    for (int p : held.pins) b[p] = 0.0;
    Vector solution;
    if (!held.solver->solve(b, std::min(1e-4, problem.solver().tolerance), solution, profile)) return false;
    x.assign(solution.data(), solution.data() + solution.size());
    return true;
}

OtResult solve_newton(const OtProblem& problem, std::vector<double> weights, NewtonWorkspace& workspace) {
    const SolverDef& solver = problem.solver();
    OtResult result;
    // Cells of another solve's diagram may carry boundaries this one does not keep (OtProblem::diagram).
    workspace.candidate.cells.clear();
    workspace.factor_from_this_solve = false;
    Start start = start_without_empty_cells(problem, weights, result);
    PowerDiagram diagram = std::move(start.diagram);
    double error = problem.error(diagram);
    const auto finish = [&](OtStatus status, std::string reason) {
        result.status = status;
        result.reason = std::move(reason);
        result.weights = std::move(weights);
        result.diagram = std::move(diagram);
        result.max_relative_area_error = error;
        return std::move(result);
    };
    if (!start.ok) return finish(OtStatus::failed, result.reason);
    if (problem.cold_start && problem.def->free_surface) {
        fit_fluid_volume(problem, weights, diagram, result);
        error = problem.error(diagram);
    }

    result.error_history.push_back(error);
    // ε0 of (N6): no accepted step may shrink a cell (or the air) below this.
    const double area_floor = 0.5 * std::min(problem.min_target, problem.smallest_area(diagram));
    double alpha = start.alpha;
    while (error > solver.tolerance) {
        if (result.evaluations >= solver.max_evaluations) break;
        Stopwatch watch;
        assemble_system(problem, diagram, weights, workspace);
        result.profile.jacobian_ms += watch.milliseconds();
        if (!solve_system(problem, error, true, workspace, result.profile))
            return finish(OtStatus::singular, "the area Jacobian could not be factorised or solved");
        const Damping damping = damped_step(problem, area_floor, workspace, weights, diagram, error, alpha, result);
        if (damping == Damping::out_of_evaluations) break;
        if (damping == Damping::no_acceptable_step)
            return finish(OtStatus::stopped_early,
                          "Newton damping found no acceptable step in 30 halvings; max relative area error " +
                              rounded_text(error));
        ++result.newton_steps;
        result.error_history.push_back(error);
        result.step_sizes.push_back(alpha);
    }
    if (error > solver.tolerance)
        return finish(OtStatus::limit_reached, "Newton used its " + count_text(solver.max_evaluations, "diagram evaluation") +
                                                   "; max relative area error " + rounded_text(error));
    return finish(OtStatus::converged, "");
}

}  // namespace otfluid::detail
