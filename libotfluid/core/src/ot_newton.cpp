// Damped Newton for the OT dual (Kitagawa, Mérigot & Thibert 2019; docs/math.md, "Damped Newton").
// A solve reads as its phases:
//   start_without_empty_cells   the starting diagram, empty cells repaired (N7)
//   assemble_system             J δ = λ − |C| with the area Jacobian (N1)-(N2), pinned per group (N4)-(N5)
//   solve_system                the linear solve (NewtonLinearSolver)
//   damped_step                 halve α until the areas stay above a floor and the ℓ2 error falls (N6)
// and stops on the max relative area error.
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "linear_solver.hpp"
#include "ot_problem.hpp"
#include "otfluid/format.hpp"

namespace otfluid::detail {

// The linear system of one Newton step and its solver, kept from one step (and one solve) to the next.
struct NewtonWorkspace {
    std::vector<Eigen::Triplet<double>> triplets;
    SparseMatrix jacobian;
    Vector rhs;
    Vector step;
    std::vector<double> trial;
    NewtonLinearSolver linear_solver_kind = NewtonLinearSolver::cholesky;
    std::unique_ptr<LinearSolver> linear_solver;

    LinearSolver& solver_for(NewtonLinearSolver kind) {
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
std::vector<int> cell_groups(std::size_t n, const std::vector<JacobianEntry>& entries) {
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    for (const JacobianEntry& e : entries)
        if (e.row < e.col && e.value != 0.0) {
            const int a = find_root(parent, e.row);
            const int b = find_root(parent, e.col);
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
constexpr long max_hidden_to_raise = 10;

// The diagram Newton starts from, with no empty cell (its Jacobian row would vanish): the given weights,
// else those weights with the empty cells raised (N7, up to three times: raising one cell can empty
// another), else the cold start, else equal weights (each distinct site lies in its own cell). Empty
// when even that leaves a cell empty (a duplicated site); result.reason then says which.
struct Start {
    PowerDiagram diagram;
    bool ok = false;
};

Start start_without_empty_cells(const OtProblem& problem, std::vector<double>& weights, OtResult& result) {
    const Stopwatch watch;
    const SolverDef& solver = problem.solver();
    const bool free_surface = problem.def->free_surface;
    Start start;
    start.diagram = problem.diagram(weights, result.profile);
    ++result.evaluations;
    if (has_empty_cell(start.diagram)) {
        result.start_had_empty_cells = true;
        double warm_mean = 0.0;
        for (const double w : weights) warm_mean += w / static_cast<double>(weights.size());
        // Raising cells one at a time mends a few hidden cells; a cluster of them (an impact) it does not, and
        // the three rounds would cost three diagrams for nothing.
        const auto hidden = std::count_if(start.diagram.cells.begin(), start.diagram.cells.end(),
                                          [](const Cell& c) { return c.empty(); });
        const int rounds = hidden <= max_hidden_to_raise ? 3 : 0;
        for (int attempt = 0; attempt < rounds && has_empty_cell(start.diagram) && result.evaluations < solver.max_evaluations;
             ++attempt) {
            raise_empty_cells(problem, start.diagram, weights);
            start.diagram = problem.diagram(weights, result.profile);
            ++result.evaluations;
        }
        // With air, equal weights at the warm start's mean keep every cell (N7) and the weights' scale, which
        // after an impact is many times the cold start's λ/π: the solve from there is a third as long.
        std::vector<std::vector<double>> fallbacks;
        if (free_surface && warm_mean > 0.0) fallbacks.emplace_back(problem.size(), warm_mean);
        fallbacks.push_back(cold_start_weights(problem.targets, free_surface));
        fallbacks.emplace_back(problem.size(), free_surface ? problem.mean_target / 3.141592653589793 : 0.0);
        for (auto& candidate : fallbacks) {
            if (!has_empty_cell(start.diagram) || result.evaluations >= solver.max_evaluations) break;
            weights = std::move(candidate);
            start.diagram = problem.diagram(weights, result.profile);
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

// J δ = λ − |C|  (N3) at `weights`, with one weight per air-free group pinned (N4) and each pinned
// group's mean residual projected out (N5), into workspace.jacobian and workspace.rhs. The predictor
// (S4) subtracts the first-order area change of the site moves, `area_shift`, from the right-hand side.
void assemble_system(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights,
                     NewtonWorkspace& workspace, std::span<const double> area_shift = {}) {
    const std::size_t n = problem.size();
    const std::vector<JacobianEntry> entries = area_jacobian(diagram, problem.sites, weights, problem.def->free_surface);
    const std::vector<int> group = cell_groups(n, entries);
    const std::vector<int> pins = pinned_sites(diagram, group, problem.def->free_surface);
    std::vector<char> pinned(n, 0);
    for (int p : pins) pinned[p] = 1;
    std::vector<Eigen::Triplet<double>>& triplets = workspace.triplets;
    triplets.clear();
    triplets.reserve(entries.size());
    for (const JacobianEntry& e : entries)
        if (!pinned[e.row] && !pinned[e.col]) triplets.emplace_back(e.row, e.col, e.value);
    for (int p : pins) triplets.emplace_back(p, p, 1.0);
    workspace.jacobian.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    workspace.jacobian.setFromTriplets(triplets.begin(), triplets.end());
    workspace.rhs.resize(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i)
        workspace.rhs[static_cast<Eigen::Index>(i)] =
            problem.targets[i] - diagram.cells[i].area - (area_shift.empty() ? 0.0 : area_shift[i]);
    project_group_means(workspace.rhs, group, pins);
    for (int p : pins) workspace.rhs[p] = 0.0;
}

// Solves the assembled system into workspace.step; false if the matrix could not be factorised or the
// solve failed (the Jacobian is SPD after pinning, so this means non-finite or degenerate input). An
// iterative solver may stop at a relative residual of min(1e-4, error) (linear_solver.cpp).
bool solve_system(NewtonLinearSolver kind, double error, NewtonWorkspace& workspace, OtProfile& profile) {
    LinearSolver& solver = workspace.solver_for(kind);
    return solver.factorise(workspace.jacobian, profile) &&
           solver.solve(workspace.rhs, std::min(1e-4, error), workspace.step, profile);
}

enum class Damping { accepted, out_of_evaluations, no_acceptable_step };

// Damping (KMT, (N6)): halve α until the smallest area stays above `area_floor` and the relative ℓ2 error
// decreases by (1 − α/2). The search starts at twice the last accepted α rather than at 1: far from the
// solution it saves the halvings that every step would repeat, near it α is back to 1 after a few steps.
// On acceptance `weights`, `diagram`, `error` and `alpha` describe the new iterate.
Damping damped_step(const OtProblem& problem, double area_floor, NewtonWorkspace& workspace, std::vector<double>& weights,
                    PowerDiagram& diagram, double& error, double& alpha, OtResult& result) {
    const Stopwatch watch;
    const std::size_t n = problem.size();
    const double current_l2 = relative_l2_error(problem, diagram);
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
        PowerDiagram candidate = problem.diagram(trial, result.profile);
        ++result.evaluations;
        if (problem.smallest_area(candidate) >= area_floor &&
            relative_l2_error(problem, candidate) <= (1.0 - 0.5 * trial_alpha) * current_l2) {
            weights.swap(trial);
            diagram = std::move(candidate);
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
    if (!solve_system(problem.solver().linear_solver, problem.solver().tolerance, workspace, profile)) return false;
    step.assign(workspace.step.data(), workspace.step.data() + workspace.step.size());
    return true;
}

OtResult solve_newton(const OtProblem& problem, std::vector<double> weights, NewtonWorkspace& workspace) {
    const SolverDef& solver = problem.solver();
    OtResult result;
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

    result.error_history.push_back(error);
    // ε0 of (N6): no accepted step may shrink a cell (or the air) below this.
    const double area_floor = 0.5 * std::min(problem.min_target, problem.smallest_area(diagram));
    double alpha = 1.0;
    while (error > solver.tolerance) {
        if (result.evaluations >= solver.max_evaluations) break;
        Stopwatch watch;
        assemble_system(problem, diagram, weights, workspace);
        result.profile.jacobian_ms += watch.milliseconds();
        if (!solve_system(solver.linear_solver, error, workspace, result.profile))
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
