// Maximises the OT dual with NLopt's LD_LBFGS (docs/math.md, "L-BFGS"). NLopt minimises, so the
// objective is −g, in the variables z_i = sqrt(d_i) w_i / ā: the weights in units of the mean target area
// (T4), scaled by the square root of the area Jacobian's diagonal at the start (T5), so that the Hessian
// NLopt sees has a unit diagonal. What NLopt 2.7.1 does that this file works around:
//  - it stops by itself once every gradient entry is ≤ 1e-8 in absolute terms: the problem is made
//    dimensionless (objective divided by ā²), so that bound becomes a relative area error of about 1e-8;
//    every diagram is built at gauged weights (ot_problem.hpp) and a start within the tolerance is returned
//    as it is, so a solve from its own result returns it bit for bit;
//  - ftol / xtol of 0 become 1e-14 / 1e-16: tiny positive values are set instead;
//  - nlopt.hpp turns exceptions thrown in the objective into "nlopt failure", and optimize() throws
//    forced_stop / roundoff_limited: the objective catches, keeps the exception and forces a stop;
//    the tolerance test itself stops through forced_stop.
// The best point seen (lowest max relative area error) is the result, whatever NLopt returns.
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <nlopt.hpp>

#include "ot_problem.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid::detail {
namespace {

struct LbfgsContext {
    const OtProblem* problem = nullptr;
    std::vector<double> scale;         // w_i = scale_i z_i, scale_i = ā / sqrt(d_i)   (T5)
    std::vector<double> weights;       // scratch: the weights at z
    PowerDiagram start_diagram;        // the diagram at the starting z, built to find d: NLopt's first call
    std::vector<double> start_z;       // reuses it
    std::vector<double> start_weights; // the (gauged) weights start_diagram was built at
    int evaluations = 0;
    double best_error = 0.0;
    std::vector<double> best_weights;
    PowerDiagram best_diagram;
    bool converged = false;
    bool start_had_empty_cells = false;
    bool out_of_evaluations = false;
    std::string failure;
    std::vector<double> error_history;
    OtProfile profile;
};

double objective(const std::vector<double>& x, std::vector<double>& gradient, void* data) {
    auto& ctx = *static_cast<LbfgsContext*>(data);
    const OtProblem& p = *ctx.problem;
    const double unit = p.mean_target;
    // NLopt's L-BFGS may call again after a forced stop before it checks the flag: evaluate nothing more.
    if (ctx.converged || ctx.out_of_evaluations || !ctx.failure.empty()) throw nlopt::forced_stop();
    try {
        for (std::size_t i = 0; i < x.size(); ++i) {
            if (!std::isfinite(x[i])) throw Error("L-BFGS proposed a non-finite weight at site " + std::to_string(i));
            ctx.weights[i] = x[i] * ctx.scale[i];
        }
        // The first call is at the start, whose diagram was built to find the scaling.
        const bool at_start = !ctx.start_z.empty() && x == ctx.start_z;
        // At the start x · scale need not be the starting weights bit for bit: the diagram's own are taken.
        if (at_start) ctx.weights = ctx.start_weights;
        PowerDiagram diagram = at_start ? std::move(ctx.start_diagram) : p.gauged_diagram(ctx.weights, ctx.profile);
        ctx.start_z.clear();
        if (!at_start) ++ctx.evaluations;
        const double g = p.dual(diagram, ctx.weights);
        if (!gradient.empty())
            for (std::size_t i = 0; i < x.size(); ++i)
                gradient[i] = -(p.targets[i] - diagram.cells[i].area) * ctx.scale[i] / (unit * unit);  // ∂(−g/ā²)/∂z_i
        const double error = p.error(diagram);
        ctx.error_history.push_back(error);
        if (ctx.best_weights.empty() || error < ctx.best_error) {
            ctx.best_error = error;
            ctx.best_weights = ctx.weights;
            ctx.best_diagram = std::move(diagram);
        }
        if (ctx.best_error <= p.solver().tolerance) {
            ctx.converged = true;
            throw nlopt::forced_stop();
        }
        if (ctx.evaluations >= p.solver().max_evaluations) {
            ctx.out_of_evaluations = true;
            throw nlopt::forced_stop();
        }
        return -g / (unit * unit);
    } catch (const nlopt::forced_stop&) {
        throw;
    } catch (const std::exception& e) {
        ctx.failure = e.what();
        throw nlopt::forced_stop();
    }
}

// d_i = ∂|C_i|/∂w_i at the diagram (N2), dimensionless; where it vanishes (an empty cell, a cell cut by
// nothing but the box) the mean of the others stands in, and no d_i is below 10⁻³ of that mean, so that
// the scaling never amplifies a step by more than ~30.
std::vector<double> jacobian_diagonal(const OtProblem& problem, const PowerDiagram& diagram, std::span<const double> weights) {
    std::vector<double> coupling, d;
    area_jacobian_parts(diagram, problem.sites, weights, problem.def->free_surface, coupling, d);
    double sum = 0.0;
    std::size_t count = 0;
    for (const double v : d)
        if (v > 0.0 && std::isfinite(v)) sum += v, ++count;
    const double mean = count > 0 ? sum / static_cast<double>(count) : 1.0;
    for (double& v : d) v = v > 0.0 && std::isfinite(v) ? std::max(v, 1e-3 * mean) : mean;
    return d;
}

// scale_i = ā / sqrt(d_i) (T5). (Rounding it to a power of two, so that w / scale · scale is w, cost 40 %
// more evaluations after a small move; a start that already converged is returned as it is instead.)
double scale_of(const OtProblem& problem, double diagonal) {
    return problem.mean_target / std::sqrt(diagonal);
}

// The result of a solve from its context: the best point seen and why the search ended. `weights` is what
// a solve that never evaluated reports.
OtResult finish(const OtProblem& problem, LbfgsContext& ctx, const Stopwatch& watch, std::vector<double> weights,
                const std::string& nlopt_outcome) {
    // What the user can do about a solve that did not converge.
    const std::string what_to_do = " (raise solver.max_evaluations above " + std::to_string(problem.solver().max_evaluations) +
                                   ", loosen solver.tolerance, or use solver.method = \"newton\": otfluid-run --solver newton)";
    OtResult result;
    result.evaluations = ctx.evaluations;
    result.profile = ctx.profile;
    result.profile.line_search_ms = watch.milliseconds();
    result.start_had_empty_cells = ctx.start_had_empty_cells;
    result.error_history = std::move(ctx.error_history);
    if (ctx.best_weights.empty()) {
        result.status = OtStatus::failed;
        result.reason = ctx.failure.empty() ? nlopt_outcome : ctx.failure;
        result.weights = std::move(weights);
        result.max_relative_area_error = std::numeric_limits<double>::infinity();
        return result;
    }
    result.weights = std::move(ctx.best_weights);
    result.diagram = std::move(ctx.best_diagram);
    result.max_relative_area_error = ctx.best_error;
    if (ctx.converged) {
        result.status = OtStatus::converged;
    } else if (!ctx.failure.empty()) {
        result.status = OtStatus::failed;
        result.reason = ctx.failure;
    } else if (ctx.out_of_evaluations || ctx.evaluations >= problem.solver().max_evaluations) {
        result.status = OtStatus::limit_reached;
        result.reason = "L-BFGS used its " + count_text(problem.solver().max_evaluations, "diagram evaluation") +
                        "; best max relative area error " + rounded_text(ctx.best_error) + what_to_do;
    } else {
        result.status = OtStatus::stopped_early;
        result.reason = nlopt_outcome + "; best max relative area error " + rounded_text(ctx.best_error) + what_to_do;
    }
    return result;
}

}  // namespace

OtResult solve_lbfgs(const OtProblem& problem, std::vector<double> weights) {
    const Stopwatch watch;
    const std::size_t n = problem.size();
    LbfgsContext ctx;
    ctx.problem = &problem;
    ctx.weights.resize(n);
    // The starting diagram gives the scaling (T5) and is NLopt's first evaluation.
    ctx.start_diagram = problem.gauged_diagram(weights, ctx.profile);
    ctx.evaluations = 1;
    const std::size_t hidden = hidden_cells(ctx.start_diagram);
    ctx.start_had_empty_cells = hidden > 0;
    // A start that meets the tolerance is the result, bit for bit: a solve started from its own result
    // returns it (what resuming a run from a state dump relies on), without NLopt's rescaled variables.
    if (const double start_error = problem.error(ctx.start_diagram); start_error <= problem.solver().tolerance) {
        ctx.error_history = {start_error};
        ctx.best_error = start_error;
        ctx.best_weights = std::move(weights);
        ctx.best_diagram = std::move(ctx.start_diagram);
        ctx.converged = true;
        return finish(problem, ctx, watch, {}, "");
    }
    // A hidden cell's weight has a gradient but no curvature until the cell reappears, and L-BFGS crawls
    // there: after an impact in drop, 576 evaluations from the predicted start against 173 from equal
    // weights at its mean. Equal weights hide no cell (N7); with air at the start's mean, without at 0.
    // A start that hides a few cells (a warm start after a small move) is still worth more than them.
    if (static_cast<double>(hidden) > 0.01 * static_cast<double>(n) && problem.solver().max_evaluations > 1) {
        double mean = 0.0;
        for (const double w : weights) mean += w / static_cast<double>(n);
        const bool free_surface = problem.def->free_surface;
        if (!free_surface || mean > 0.0) {
            weights.assign(n, free_surface ? mean : 0.0);
            ctx.start_diagram = problem.gauged_diagram(weights, ctx.profile);
            ++ctx.evaluations;
        }
    }
    const std::vector<double> diagonal = jacobian_diagonal(problem, ctx.start_diagram, weights);
    ctx.scale.resize(n);
    for (std::size_t i = 0; i < n; ++i) ctx.scale[i] = scale_of(problem, diagonal[i]);

    nlopt::opt optimizer(nlopt::LD_LBFGS, static_cast<unsigned>(n));
    optimizer.set_min_objective(objective, &ctx);
    optimizer.set_vector_storage(static_cast<unsigned>(problem.solver().lbfgs_memory));
    optimizer.set_ftol_rel(1e-30);
    optimizer.set_xtol_rel(1e-30);
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = weights[i] / ctx.scale[i];
    ctx.start_z = x;
    ctx.start_weights = weights;
    std::string nlopt_outcome;
    // When NLopt stops by itself (its line search fails: "nlopt failure", roundoff, ftol on a step of
    // exactly zero change), restart from the best point with an empty memory, as long as the last run
    // improved on its start.
    int restarts = 0;
    double error_at_start = std::numeric_limits<double>::infinity();
    for (;;) {
        // One extra so that our own counter, not NLopt's, decides "limit reached".
        optimizer.set_maxeval(problem.solver().max_evaluations - ctx.evaluations + 1);
        double value = 0.0;
        try {
            const nlopt::result r = optimizer.optimize(x, value);
            switch (r) {
                case nlopt::FTOL_REACHED: nlopt_outcome = "NLopt: relative objective change below ftol"; break;
                case nlopt::XTOL_REACHED: nlopt_outcome = "NLopt: relative step below xtol"; break;
                case nlopt::MAXEVAL_REACHED: nlopt_outcome = "NLopt: evaluation limit"; break;
                default: nlopt_outcome = "NLopt stopped by itself (code " + std::to_string(static_cast<int>(r)) +
                                         "; its gradient test is |g_i| <= 1e-8)";
            }
        } catch (const nlopt::forced_stop&) {
            nlopt_outcome = "forced stop";
        } catch (const nlopt::roundoff_limited&) {
            nlopt_outcome = "NLopt: roundoff limited (the line search made no progress)";
        } catch (const std::exception& e) {
            nlopt_outcome = std::string("NLopt: ") + e.what();
        }
        if (ctx.converged || ctx.out_of_evaluations || !ctx.failure.empty() || ctx.best_weights.empty()) break;
        if (!(ctx.best_error < error_at_start) || restarts >= 50) break;
        ++restarts;
        error_at_start = ctx.best_error;
        // The scaling of the best point, not of the start: the diagonal moved with the weights.
        const std::vector<double> restart_diagonal = jacobian_diagonal(problem, ctx.best_diagram, ctx.best_weights);
        for (std::size_t i = 0; i < n; ++i) ctx.scale[i] = scale_of(problem, restart_diagonal[i]);
        for (std::size_t i = 0; i < n; ++i) x[i] = ctx.best_weights[i] / ctx.scale[i];
    }
    if (restarts > 0) nlopt_outcome += " (after " + count_text(restarts, "restart") + ")";

    return finish(problem, ctx, watch, std::move(weights), nlopt_outcome);
}

}  // namespace otfluid::detail
