// The OT solver front end: input checks, cold start, the dual and its derivatives, dispatch to the
// two methods. docs/math.md, eq. (T1)-(T4) and (N1)-(N2).
#include "otfluid/ot_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ot_problem.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid {

namespace detail {

DiagramDef OtProblem::diagram_def() const {
    DiagramDef d;
    d.box = def->box;
    d.backend = def->solver.backend;
    d.keep_boundaries = def->keep_boundaries;
    d.edge_midpoints = def->edge_midpoints;
    d.obstacles = def->obstacles;
    d.update_in_place = def->update_diagrams;
    if (def->free_surface) d.air_weight = 0.0;
    return d;
}

PowerDiagram OtProblem::diagram(std::span<const double> weights, OtProfile& profile) const {
    PowerDiagram out;
    diagram(weights, out, profile);
    return out;
}

void OtProblem::diagram(std::span<const double> weights, PowerDiagram& out, OtProfile& profile) const {
    const Stopwatch watch;
    if (builder) builder->build(weights, out);
    else out = compute_power_diagram(sites, weights, diagram_def());
    profile.diagram_ms += watch.milliseconds();
}

PowerDiagram OtProblem::gauged_diagram(std::vector<double>& weights, OtProfile& profile) const {
    apply_gauge(weights, def->free_surface);
    return diagram(weights, profile);
}

void OtProblem::gauged_diagram(std::vector<double>& weights, PowerDiagram& out, OtProfile& profile) const {
    apply_gauge(weights, def->free_surface);
    diagram(weights, out, profile);
}

double OtProblem::error(const PowerDiagram& diagram) const {
    return max_relative_area_error(diagram, targets, def->free_surface);
}

double OtProblem::dual(const PowerDiagram& diagram, std::span<const double> weights) const {
    double g = 0.0;
    for (std::size_t i = 0; i < weights.size(); ++i) {
        const Cell& c = diagram.cells[i];
        g += c.second_moment - weights[i] * c.area + targets[i] * weights[i];
    }
    return g;
}

double OtProblem::smallest_area(const PowerDiagram& diagram) const {
    double smallest = def->free_surface ? diagram.air_area() : diagram.box_area;
    for (const Cell& c : diagram.cells) smallest = std::min(smallest, c.area);
    return smallest;
}

OtProblem make_problem(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                       std::span<const double> initial_weights) {
    const auto sizes = [&](std::size_t other, std::string_view what) {
        return "OT solve: " + count_text(static_cast<long>(sites.size()), "site") + " but " +
               count_text(static_cast<long>(other), what);
    };
    if (sites.empty()) throw Error("OT solve: no sites");
    if (target_areas.size() != sites.size()) throw Error(sizes(target_areas.size(), "target area"));
    if (!initial_weights.empty() && initial_weights.size() != sites.size())
        throw Error(sizes(initial_weights.size(), "initial weight"));
    const std::vector<double> zero(initial_weights.empty() ? sites.size() : 0, 0.0);
    validate_diagram_input(sites, initial_weights.empty() ? std::span<const double>(zero) : initial_weights, def.box);
    if (!(def.solver.tolerance > 0.0) || !std::isfinite(def.solver.tolerance))
        throw Error("OT solve: the tolerance " + number_text(def.solver.tolerance) + " must be positive and finite");
    if (def.solver.max_evaluations < 1)
        throw Error("OT solve: max_evaluations " + std::to_string(def.solver.max_evaluations) + " must be at least 1");
    if (def.solver.lbfgs_memory < 1)
        throw Error("OT solve: lbfgs_memory " + std::to_string(def.solver.lbfgs_memory) + " must be at least 1");
    if (const std::string missing = not_built_in_reason(def.solver.linear_solver); !missing.empty())
        throw Error("OT solve: linear_solver \"" + std::string(to_string(def.solver.linear_solver)) + "\": " + missing);

    OtProblem p;
    p.sites = sites;
    p.def = &def;
    p.targets.assign(target_areas.begin(), target_areas.end());
    // Neumaier's compensated sum: a plain sum of 10⁵ equal targets is off by ~2e-12, and the rescaled
    // targets would then miss the box area by that much, an error no weights can remove.
    double total = 0.0;
    double compensation = 0.0;
    for (std::size_t i = 0; i < p.targets.size(); ++i) {
        const double t = p.targets[i];
        if (!std::isfinite(t) || !(t > 0.0))
            throw Error("OT solve: target area " + std::to_string(i) + " = " + number_text(t) +
                        " must be positive and finite");
        const double sum = total + t;
        compensation += std::abs(total) >= std::abs(t) ? (total - sum) + t : (t - sum) + total;
        total = sum;
    }
    total += compensation;
    // With obstacles the cells tile the box minus them: that area plays the box's part below.
    if (!def.obstacles.empty()) validate_obstacles(def.obstacles, def.box, def.free_surface);
    const double box_area = domain_area(def.box, def.obstacles);
    if (def.free_surface) {
        // An air phase thinner than 1e-12 of the box is rounding, not air (the scene layer agrees).
        if (!(total < box_area * (1.0 - 1e-12)))
            throw Error("OT solve: the fluid volume " + number_text(total) + " must be below the box area " +
                        number_text(box_area) + " (by more than 1e-12 relative) with a free surface");
        p.air_target = box_area - total;
    } else {
        if (!(std::abs(total - box_area) <= 1e-9 * box_area))
            throw Error("OT solve: the target areas sum to " + number_text(total) + " but the box area is " +
                        number_text(box_area) + " (without a free surface they must match to 1e-9 relative)");
        const double scale = box_area / total;
        for (double& t : p.targets) t *= scale;
        total = box_area;
    }
    p.mean_target = total / static_cast<double>(p.targets.size());
    p.min_target = *std::min_element(p.targets.begin(), p.targets.end());
    return p;
}

void apply_gauge(std::vector<double>& weights, bool free_surface) {
    if (free_surface || weights.empty()) return;
    // The mean by Neumaier's compensated sum, so that it is exact to rounding whatever the number of weights;
    // after one shift the mean left is rounding, a second shift (rarely needed, when the mean was far above
    // the spread) removes what the first one rounded off, and then the test below holds and nothing moves.
    for (int shift = 0; shift < 4; ++shift) {
        double sum = 0.0;
        double compensation = 0.0;
        double largest = 0.0;
        for (const double w : weights) {
            const double next = sum + w;
            compensation += std::abs(sum) >= std::abs(w) ? (sum - next) + w : (w - next) + sum;
            sum = next;
            largest = std::max(largest, std::abs(w));
        }
        const double mean = (sum + compensation) / static_cast<double>(weights.size());
        if (!(std::abs(mean) > 16.0 * std::numeric_limits<double>::epsilon() * largest)) return;
        for (double& w : weights) w -= mean;
    }
}

}  // namespace detail

struct OtSolver::Workspace {
    detail::NewtonWorkspacePtr newton = detail::make_newton_workspace();
    detail::PowerDiagramBuilder diagrams;
};

OtSolver::OtSolver() : workspace_(std::make_unique<Workspace>()) {}
OtSolver::~OtSolver() = default;
OtSolver::OtSolver(OtSolver&&) noexcept = default;
OtSolver& OtSolver::operator=(OtSolver&&) noexcept = default;

DiagramBuildCounts OtSolver::diagram_counts() const { return workspace_->diagrams.counts(); }

OtResult OtSolver::solve(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                         std::span<const double> initial_weights) {
    const detail::Stopwatch watch;
    detail::OtProblem problem = detail::make_problem(sites, target_areas, def, initial_weights);
    workspace_->diagrams.reset(sites, problem.diagram_def());
    problem.builder = &workspace_->diagrams;
    problem.cold_start = initial_weights.empty();
    std::vector<double> weights = initial_weights.empty() ? cold_start_weights(problem.targets, def.free_surface)
                                                          : std::vector<double>(initial_weights.begin(), initial_weights.end());
    OtResult result = def.solver.method == OtMethod::newton
                          ? detail::solve_newton(problem, std::move(weights), *workspace_->newton)
                          : detail::solve_lbfgs(problem, std::move(weights));
    result.profile.total_ms = watch.milliseconds();
    return result;
}

WeightPrediction OtSolver::predict_weights(const OtResult& previous, std::span<const Vec2> sites,
                                           std::span<const Vec2> moves, std::span<const double> target_areas,
                                           const OtDef& def) {
    if (previous.weights.size() != sites.size() || previous.diagram.cells.size() != sites.size())
        throw Error("weight prediction: the previous solve has " + count_text(static_cast<long>(previous.weights.size()), "weight") +
                    " and " + count_text(static_cast<long>(previous.diagram.cells.size()), "cell") + " for " +
                    count_text(static_cast<long>(sites.size()), "site"));
    const detail::OtProblem problem = detail::make_problem(sites, target_areas, def, previous.weights);
    return detail::predict_weights(problem, previous, moves, *workspace_->newton);
}

std::vector<double> OtSolver::solve_area_jacobian(const OtResult& at, std::span<const Vec2> sites,
                                                  std::span<const double> rhs, std::span<const double> target_areas,
                                                  const OtDef& def, OtProfile* profile) {
    if (at.weights.size() != sites.size() || at.diagram.cells.size() != sites.size() || rhs.size() != sites.size())
        throw Error("area Jacobian solve: the solve has " + count_text(static_cast<long>(at.weights.size()), "weight") +
                    " and " + count_text(static_cast<long>(at.diagram.cells.size()), "cell") + ", the right-hand side " +
                    count_text(static_cast<long>(rhs.size()), "entry") + ", for " +
                    count_text(static_cast<long>(sites.size()), "site"));
    const detail::OtProblem problem = detail::make_problem(sites, target_areas, def, at.weights);
    OtProfile ignored;
    std::vector<double> x;
    if (!detail::solve_with_held_jacobian(problem, at.diagram, at.weights, rhs, *workspace_->newton, x,
                                          profile ? *profile : ignored))
        return {};
    return x;
}

OtResult solve_ot(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                  std::span<const double> initial_weights) {
    return OtSolver().solve(sites, target_areas, def, initial_weights);
}

std::vector<double> cold_start_weights(std::span<const double> target_areas, bool free_surface) {
    std::vector<double> w(target_areas.size(), 0.0);
    if (free_surface)
        for (std::size_t i = 0; i < w.size(); ++i) w[i] = target_areas[i] / std::numbers::pi;
    return w;
}

double max_relative_area_error(const PowerDiagram& diagram, std::span<const double> target_areas,
                               bool free_surface) {
    double worst = 0.0;
    double fluid = 0.0;
    for (std::size_t i = 0; i < target_areas.size(); ++i) {
        worst = std::max(worst, std::abs(diagram.cells[i].area - target_areas[i]) / target_areas[i]);
        fluid += target_areas[i];
    }
    if (free_surface) {
        const double air_target = diagram.box_area - fluid;
        worst = std::max(worst, std::abs(diagram.air_area() - air_target) / air_target);
    }
    return worst;
}

DualEvaluation evaluate_dual(std::span<const Vec2> sites, std::span<const double> target_areas,
                             std::span<const double> weights, const OtDef& def) {
    const detail::OtProblem problem = detail::make_problem(sites, target_areas, def, weights);
    DualEvaluation out;
    OtProfile unused;
    out.diagram = problem.diagram(weights, unused);
    out.value = problem.dual(out.diagram, weights);
    out.gradient.resize(weights.size());
    for (std::size_t i = 0; i < weights.size(); ++i) out.gradient[i] = problem.targets[i] - out.diagram.cells[i].area;
    return out;
}

namespace detail {

void area_jacobian_parts(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                         bool free_surface, std::vector<double>& coupling, std::vector<double>& diagonal) {
    coupling.assign(diagram.edges.size(), 0.0);
    diagonal.assign(diagram.cells.size(), 0.0);
    for (std::size_t k = 0; k < diagram.edges.size(); ++k) {
        const SharedEdge& e = diagram.edges[k];
        const double distance = norm(sites[static_cast<std::size_t>(e.j)] - sites[static_cast<std::size_t>(e.i)]);
        if (!(e.length > 0.0) || !(distance > 0.0)) continue;
        // ∂|C_i|/∂w_j = −ℓ_ij / (2 |y_i − y_j|)   (N1)
        coupling[k] = -e.length / (2.0 * distance);
        diagonal[static_cast<std::size_t>(e.i)] -= coupling[k];
        diagonal[static_cast<std::size_t>(e.j)] -= coupling[k];
    }
    if (free_surface)
        for (std::size_t i = 0; i < diagram.cells.size(); ++i)
            diagonal[i] += arc_stiffness(diagram.cells[i].arc_length, weights[i]);
}

}  // namespace detail

std::vector<JacobianEntry> area_jacobian(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                         std::span<const double> weights, bool free_surface) {
    std::vector<double> coupling, diagonal;
    detail::area_jacobian_parts(diagram, sites, weights, free_surface, coupling, diagonal);
    std::vector<JacobianEntry> entries;
    entries.reserve(2 * diagram.edges.size() + diagram.cells.size());
    for (std::size_t k = 0; k < coupling.size(); ++k)
        if (coupling[k] != 0.0) {
            const SharedEdge& e = diagram.edges[k];
            entries.push_back({e.i, e.j, coupling[k]});
            entries.push_back({e.j, e.i, coupling[k]});
        }
    for (std::size_t i = 0; i < diagonal.size(); ++i)
        entries.push_back({static_cast<int>(i), static_cast<int>(i), diagonal[i]});
    return entries;
}

}  // namespace otfluid
