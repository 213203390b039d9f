// Damped Newton for the OT dual (Kitagawa, Mérigot & Thibert 2019; docs/math.md, "Damped Newton").
// Each iteration solves J δ = λ − |C| with the area Jacobian J of eq. (N1)-(N2), then halves the step
// until every cell (and the air) keeps at least ε0 = ½ min(min λ_i, smallest area at the start) and the
// relative ℓ2 area error falls by the factor (1 − α/2) (N6). It stops on the max relative area error.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "ot_problem.hpp"

namespace otfluid::detail {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Vector = Eigen::VectorXd;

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

}  // namespace

OtResult solve_newton(const OtProblem& problem, std::vector<double> weights) {
    const OtDef& def = *problem.def;
    const std::size_t n = problem.size();
    OtResult result;
    auto give_up = [&](OtStatus status, std::string reason, PowerDiagram diagram, double error) {
        result.status = status;
        result.reason = std::move(reason);
        result.weights = std::move(weights);
        result.diagram = std::move(diagram);
        result.max_relative_area_error = error;
        return std::move(result);
    };

    PowerDiagram diagram = problem.diagram(weights);
    ++result.evaluations;
    auto has_empty_cell = [](const PowerDiagram& d) {
        return std::any_of(d.cells.begin(), d.cells.end(), [](const Cell& c) { return c.empty(); });
    };
    // Newton needs every cell non-empty at the start (its Jacobian row would vanish). First raise the
    // weights of the empty cells only, keeping the warm start elsewhere (N7); then fall back to the
    // cold start, then to equal weights (each distinct site lies in its own cell).
    if (has_empty_cell(diagram)) {
        result.start_had_empty_cells = true;
        for (int attempt = 0; attempt < 3 && has_empty_cell(diagram) && result.evaluations < def.max_evaluations;
             ++attempt) {
            raise_empty_cells(problem, diagram, weights);
            diagram = problem.diagram(weights);
            ++result.evaluations;
        }
        std::vector<std::vector<double>> fallbacks{cold_start_weights(problem.targets, def.free_surface)};
        fallbacks.emplace_back(n, def.free_surface ? problem.mean_target / 3.141592653589793 : 0.0);
        for (auto& candidate : fallbacks) {
            if (!has_empty_cell(diagram) || result.evaluations >= def.max_evaluations) break;
            weights = std::move(candidate);
            diagram = problem.diagram(weights);
            ++result.evaluations;
        }
        if (has_empty_cell(diagram)) {
            std::size_t empty = 0;
            while (empty < n && !diagram.cells[empty].empty()) ++empty;
            const double err = problem.error(diagram);
            return give_up(OtStatus::failed,
                           "cell " + std::to_string(empty) +
                               " stays empty even with equal weights (is its site a duplicate of another?)",
                           std::move(diagram), err);
        }
    }

    double error = problem.error(diagram);
    result.error_history.push_back(error);
    const double area_floor = 0.5 * std::min(problem.min_target, problem.smallest_area(diagram));

    // The damping test measures progress in the relative ℓ2 norm of the area errors (air included), as
    // KMT do; only the stopping test uses the max norm. With the max norm, one cell that gets slightly
    // worse rejects a step that improves all others: on 1000 sites clustered in a corner with air it
    // stalled at 0.91 after 300 evaluations, where the ℓ2 test converges in 50 (docs/validation.md).
    // Without air the cells always tile the box, so the mean area error is rounding that no step can
    // remove; it is taken out first, or it becomes a floor the damping test cannot pass (N = 10⁵:
    // stalled at 2.5e-10 after 31 rejected diagrams).
    auto relative_l2_error = [&](const PowerDiagram& d) {
        double mean = 0.0;
        if (!def.free_surface) {
            for (std::size_t i = 0; i < n; ++i) mean += d.cells[i].area - problem.targets[i];
            mean /= static_cast<double>(n);
        }
        double sum = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            const double e = (d.cells[i].area - problem.targets[i] - mean) / problem.targets[i];
            sum += e * e;
        }
        if (def.free_surface) {
            const double e = (d.air_area() - problem.air_target) / problem.air_target;
            sum += e * e;
        }
        return std::sqrt(sum);
    };
    std::vector<Eigen::Triplet<double>> triplets;
    Vector rhs(static_cast<Eigen::Index>(n));
    Vector step(static_cast<Eigen::Index>(n));
    std::vector<double> trial(n);
    double last_alpha = 1.0;
    while (error > def.tolerance) {
        if (result.evaluations >= def.max_evaluations)
            return give_up(OtStatus::limit_reached,
                           "Newton used its " + std::to_string(def.max_evaluations) +
                               " diagram evaluations; max relative area error " + format_error(error),
                           std::move(diagram), error);

        // J δ = λ − |C|  (N3), with one weight per air-free group pinned.
        const std::vector<JacobianEntry> entries = area_jacobian(diagram, problem.sites, weights, def.free_surface);
        const std::vector<int> group = cell_groups(n, entries);
        const std::vector<int> pins = pinned_sites(diagram, group, def.free_surface);
        std::vector<char> pinned(n, 0);
        for (int p : pins) pinned[p] = 1;
        triplets.clear();
        triplets.reserve(entries.size());
        for (const JacobianEntry& e : entries)
            if (!pinned[e.row] && !pinned[e.col]) triplets.emplace_back(e.row, e.col, e.value);
        for (int p : pins) triplets.emplace_back(p, p, 1.0);
        SparseMatrix jacobian(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
        jacobian.setFromTriplets(triplets.begin(), triplets.end());
        for (std::size_t i = 0; i < n; ++i) rhs[static_cast<Eigen::Index>(i)] = problem.targets[i] - diagram.cells[i].area;
        project_group_means(rhs, group, pins);
        for (int p : pins) rhs[p] = 0.0;

        bool solved = false;
        if (def.linear_solver == NewtonLinearSolver::cholesky) {
            Eigen::SimplicialLDLT<SparseMatrix> cholesky(jacobian);
            if (cholesky.info() == Eigen::Success) {
                step = cholesky.solve(rhs);
                solved = cholesky.info() == Eigen::Success;
            }
        } else {
            // The forcing term must be tight: the Jacobian is an ill-conditioned graph Laplacian, and at a
            // residual of 0.1 the step was 60% off the exact one (N = 10⁴), which the damping rejects.
            Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::IncompleteCholesky<double>> cg;
            const double forcing = std::min(1e-4, error);
            cg.setTolerance(forcing);
            cg.setMaxIterations(static_cast<Eigen::Index>(std::max<std::size_t>(1000, n)));
            cg.compute(jacobian);
            if (cg.info() == Eigen::Success) {
                step = cg.solve(rhs);
                solved = cg.info() == Eigen::Success || cg.error() <= forcing;
            }
        }
        if (!solved || !step.allFinite())
            return give_up(OtStatus::singular, "the area Jacobian could not be factorised or solved", std::move(diagram),
                           error);

        // Damping (KMT): halve α until the smallest area stays above the floor and the relative ℓ2 error
        // decreases by (1 − α/2). The search starts at twice the last accepted α rather than at 1: far from the solution it saves
        // the halvings that every step would repeat, near it α is back to 1 after a few steps.
        const double current_l2 = relative_l2_error(diagram);
        double alpha = std::min(1.0, 2.0 * last_alpha);
        bool accepted = false;
        for (int halvings = 0; halvings <= 30; ++halvings, alpha *= 0.5) {
            if (result.evaluations >= def.max_evaluations) break;
            for (std::size_t i = 0; i < n; ++i) trial[i] = weights[i] + alpha * step[static_cast<Eigen::Index>(i)];
            PowerDiagram candidate = problem.diagram(trial);
            ++result.evaluations;
            const double candidate_error = problem.error(candidate);
            if (problem.smallest_area(candidate) >= area_floor && relative_l2_error(candidate) <= (1.0 - 0.5 * alpha) * current_l2) {
                weights.swap(trial);
                diagram = std::move(candidate);
                error = candidate_error;
                accepted = true;
                break;
            }
        }
        if (!accepted) {
            if (result.evaluations >= def.max_evaluations) continue;  // reported as limit_reached above
            return give_up(OtStatus::stopped_early,
                           "Newton damping found no acceptable step in 30 halvings; max relative area error " +
                               format_error(error),
                           std::move(diagram), error);
        }
        ++result.iterations;
        last_alpha = alpha;
        result.error_history.push_back(error);
        result.step_sizes.push_back(alpha);
    }
    result.status = OtStatus::converged;
    result.weights = std::move(weights);
    result.diagram = std::move(diagram);
    result.max_relative_area_error = error;
    return result;
}

}  // namespace otfluid::detail
