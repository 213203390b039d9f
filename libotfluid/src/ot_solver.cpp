// The OT solver front end: input checks, cold start, the dual and its derivatives, dispatch to the
// two methods. docs/math.md, eq. (T1)-(T4) and (N1)-(N2).
#include "otfluid/ot_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "ot_problem.hpp"
#include "otfluid/error.hpp"

namespace otfluid {

OtMethod parse_ot_method(std::string_view name) {
    if (name == "newton") return OtMethod::newton;
    if (name == "lbfgs") return OtMethod::lbfgs;
    throw Error("unknown OT solver \"" + std::string(name) + "\" (expected newton or lbfgs)");
}

std::string_view to_string(OtMethod method) { return method == OtMethod::newton ? "newton" : "lbfgs"; }

std::string_view to_string(OtStatus status) {
    switch (status) {
        case OtStatus::converged: return "converged";
        case OtStatus::limit_reached: return "limit_reached";
        case OtStatus::stopped_early: return "stopped_early";
        case OtStatus::singular: return "singular";
        case OtStatus::failed: return "failed";
    }
    return "unknown";
}

namespace detail {

PowerDiagram OtProblem::diagram(std::span<const double> weights) const {
    DiagramDef d;
    d.box = def->box;
    d.backend = def->backend;
    d.keep_boundaries = def->keep_boundaries;
    if (def->free_surface) d.air_weight = 0.0;
    return compute_power_diagram(sites, weights, d);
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
    if (sites.empty()) throw Error("OT solve: no sites");
    if (target_areas.size() != sites.size())
        throw Error("OT solve: " + std::to_string(sites.size()) + " sites but " + std::to_string(target_areas.size()) +
                    " target areas");
    if (!initial_weights.empty() && initial_weights.size() != sites.size())
        throw Error("OT solve: " + std::to_string(sites.size()) + " sites but " +
                    std::to_string(initial_weights.size()) + " initial weights");
    std::vector<double> zero(sites.size(), 0.0);
    validate_diagram_input(sites, initial_weights.empty() ? std::span<const double>(zero) : initial_weights, def.box);
    if (!(def.tolerance > 0.0) || !std::isfinite(def.tolerance))
        throw Error("OT solve: the tolerance " + std::to_string(def.tolerance) + " must be positive");
    if (def.max_evaluations < 1) throw Error("OT solve: max_evaluations must be at least 1");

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
        if (!std::isfinite(t) || !(t > 0.0)) {
            std::ostringstream m;
            m.precision(17);
            m << "OT solve: target area " << i << " = " << t << " must be positive and finite";
            throw Error(m.str());
        }
        const double sum = total + t;
        compensation += std::abs(total) >= std::abs(t) ? (total - sum) + t : (t - sum) + total;
        total = sum;
    }
    total += compensation;
    const double box_area = def.box.area();
    std::ostringstream m;
    m.precision(17);
    if (def.free_surface) {
        // An air phase thinner than 1e-12 of the box is rounding, not air (the scene layer agrees).
        if (!(total < box_area * (1.0 - 1e-12))) {
            m << "OT solve: the fluid volume " << total << " must be below the box area " << box_area
              << " (by more than 1e-12 relative) with a free surface";
            throw Error(m.str());
        }
        p.air_target = box_area - total;
    } else {
        if (std::abs(total - box_area) > 1e-9 * box_area) {
            m << "OT solve: the target areas sum to " << total << " but the box area is " << box_area
              << " (without a free surface they must match to 1e-9 relative)";
            throw Error(m.str());
        }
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
    double mean = 0.0;
    for (double w : weights) mean += w;
    mean /= static_cast<double>(weights.size());
    for (double& w : weights) w -= mean;
}

}  // namespace detail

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

OtResult solve_ot(std::span<const Vec2> sites, std::span<const double> target_areas, const OtDef& def,
                  std::span<const double> initial_weights) {
    detail::OtProblem problem = detail::make_problem(sites, target_areas, def, initial_weights);
    std::vector<double> weights = initial_weights.empty() ? cold_start_weights(problem.targets, def.free_surface)
                                                          : std::vector<double>(initial_weights.begin(), initial_weights.end());
    const auto start = std::chrono::steady_clock::now();
    OtResult result = def.method == OtMethod::newton ? detail::solve_newton(problem, std::move(weights))
                                                     : detail::solve_lbfgs(problem, std::move(weights));
    detail::apply_gauge(result.weights, def.free_surface);
    result.air_weight = 0.0;
    result.seconds = detail::seconds_since(start);
    return result;
}

DualEvaluation evaluate_dual(std::span<const Vec2> sites, std::span<const double> target_areas,
                             std::span<const double> weights, const OtDef& def) {
    const detail::OtProblem problem = detail::make_problem(sites, target_areas, def, weights);
    DualEvaluation out;
    out.diagram = problem.diagram(weights);
    out.value = problem.dual(out.diagram, weights);
    out.gradient.resize(weights.size());
    for (std::size_t i = 0; i < weights.size(); ++i) out.gradient[i] = problem.targets[i] - out.diagram.cells[i].area;
    return out;
}

std::vector<JacobianEntry> area_jacobian(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                         std::span<const double> weights, bool free_surface) {
    std::vector<double> diagonal(diagram.cells.size(), 0.0);
    std::vector<JacobianEntry> entries;
    entries.reserve(2 * diagram.edges.size() + diagram.cells.size());
    for (const SharedEdge& e : diagram.edges) {
        const double distance = norm(sites[e.j] - sites[e.i]);
        if (!(e.length > 0.0) || !(distance > 0.0)) continue;
        // ∂|C_i|/∂w_j = −ℓ_ij / (2 |y_i − y_j|)   (N1)
        const double value = -e.length / (2.0 * distance);
        entries.push_back({e.i, e.j, value});
        entries.push_back({e.j, e.i, value});
        diagonal[e.i] -= value;
        diagonal[e.j] -= value;
    }
    if (free_surface)
        for (std::size_t i = 0; i < diagram.cells.size(); ++i) {
            // The arc of cell i moves outward as its radius r_i = sqrt(w_i) grows: L_i^arc / (2 r_i)   (N2)
            const double arc = diagram.cells[i].arc_length;
            if (arc > 0.0 && weights[i] > 0.0) diagonal[i] += arc / (2.0 * std::sqrt(weights[i]));
        }
    for (std::size_t i = 0; i < diagonal.size(); ++i)
        entries.push_back({static_cast<int>(i), static_cast<int>(i), diagonal[i]});
    return entries;
}

}  // namespace otfluid
