// Maximises the OT dual with NLopt's LD_LBFGS (docs/math.md, "L-BFGS"). NLopt minimises, so the
// objective is −g. What NLopt 2.7.1 does that this file works around:
//  - it stops by itself once every gradient entry is ≤ 1e-8 in absolute terms: the problem is made
//    dimensionless (weights in units of the mean target area ā, objective divided by ā²), so that bound
//    becomes a relative area error of 1e-8 (ā rounded to a power of two, so that w / ā · ā is w bit for
//    bit: a solve started from its own result evaluates exactly there first, and returns it);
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

// The unit of the dimensionless weights: the mean target area rounded to a power of two.
double weight_unit(const OtProblem& p) { return std::exp2(std::round(std::log2(p.mean_target))); }

struct LbfgsContext {
    const OtProblem* problem = nullptr;
    std::vector<double> weights;       // scratch: x · ā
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
    const double unit = weight_unit(p);
    // NLopt's L-BFGS may call again after a forced stop before it checks the flag: evaluate nothing more.
    if (ctx.converged || ctx.out_of_evaluations || !ctx.failure.empty()) throw nlopt::forced_stop();
    try {
        for (std::size_t i = 0; i < x.size(); ++i) {
            if (!std::isfinite(x[i])) throw Error("L-BFGS proposed a non-finite weight at site " + std::to_string(i));
            ctx.weights[i] = x[i] * unit;
        }
        PowerDiagram diagram = p.gauged_diagram(ctx.weights, ctx.profile);
        if (++ctx.evaluations == 1)
            ctx.start_had_empty_cells =
                std::any_of(diagram.cells.begin(), diagram.cells.end(), [](const Cell& c) { return c.empty(); });
        const double g = p.dual(diagram, ctx.weights);
        if (!gradient.empty())
            for (std::size_t i = 0; i < x.size(); ++i)
                gradient[i] = -(p.targets[i] - diagram.cells[i].area) / unit;  // ∂(−g/ā²)/∂x_i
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

}  // namespace

OtResult solve_lbfgs(const OtProblem& problem, std::vector<double> weights) {
    const Stopwatch watch;
    const std::size_t n = problem.size();
    LbfgsContext ctx;
    ctx.problem = &problem;
    ctx.weights.resize(n);

    nlopt::opt optimizer(nlopt::LD_LBFGS, static_cast<unsigned>(n));
    optimizer.set_min_objective(objective, &ctx);
    optimizer.set_vector_storage(static_cast<unsigned>(problem.solver().lbfgs_memory));
    optimizer.set_ftol_rel(1e-30);
    optimizer.set_xtol_rel(1e-30);
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = weights[i] / weight_unit(problem);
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
        for (std::size_t i = 0; i < n; ++i) x[i] = ctx.best_weights[i] / weight_unit(problem);
    }
    if (restarts > 0) nlopt_outcome += " (after " + count_text(restarts, "restart") + ")";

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
                        "; best max relative area error " + rounded_text(ctx.best_error);
    } else {
        result.status = OtStatus::stopped_early;
        result.reason = nlopt_outcome + "; best max relative area error " + rounded_text(ctx.best_error);
    }
    return result;
}

}  // namespace otfluid::detail
