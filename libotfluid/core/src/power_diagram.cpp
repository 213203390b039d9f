// The backend-independent part of power diagrams: input checks and dispatch to a backend.
#include "otfluid/power_diagram.hpp"

#include <cmath>
#include <string>

#include "cell_clipping.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid {

double PowerDiagram::fluid_area() const {
    double total = 0.0;
    for (const Cell& c : cells) total += c.area;
    return total;
}

namespace {

std::string point_text(Vec2 p) { return "(" + number_text(p.x) + ", " + number_text(p.y) + ")"; }

}  // namespace

void validate_diagram_input(std::span<const Vec2> sites, std::span<const double> weights, const Box& box) {
    const auto finite = [](Vec2 p) { return std::isfinite(p.x) && std::isfinite(p.y); };
    // A box whose width or area overflows is no box either: every area and weight would be infinite.
    if (!finite(box.min) || !finite(box.max) || !(box.max.x > box.min.x) || !(box.max.y > box.min.y) ||
        !std::isfinite(box.area()))
        throw Error("power diagram: the box " + point_text(box.min) + "–" + point_text(box.max) +
                    " is empty, inverted or not finite");
    if (sites.size() != weights.size())
        throw Error("power diagram: " + count_text(static_cast<long>(sites.size()), "site") + " but " +
                    count_text(static_cast<long>(weights.size()), "weight"));
    for (std::size_t i = 0; i < sites.size(); ++i) {
        if (!finite(sites[i]))
            throw Error("power diagram: site " + std::to_string(i) + " = " + point_text(sites[i]) + " is not finite");
        if (!std::isfinite(weights[i]))
            throw Error("power diagram: weight " + std::to_string(i) + " = " + number_text(weights[i]) +
                        " is not finite");
    }
}

PowerDiagram compute_power_diagram(std::span<const Vec2> sites, std::span<const double> weights,
                                   const DiagramDef& def) {
    validate_diagram_input(sites, weights, def.box);
    if (def.air_weight && !std::isfinite(*def.air_weight))
        throw Error("power diagram: the air weight " + number_text(*def.air_weight) + " is not finite");
    if (!def.obstacles.empty()) validate_obstacles(def.obstacles, def.box, def.air_weight.has_value());
    if (sites.empty()) {
        PowerDiagram empty;
        empty.box_area = domain_area(def.box, def.obstacles);
        return empty;
    }
    return def.backend == DiagramBackend::cgal ? detail::compute_power_diagram_cgal(sites, weights, def)
                                               : detail::compute_power_diagram_clipper(sites, weights, def);
}

}  // namespace otfluid
