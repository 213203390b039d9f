// The backend-independent part of power diagrams: input checks, backend names, dispatch.
#include "otfluid/power_diagram.hpp"

#include <cmath>
#include <sstream>

#include "cell_clipping.hpp"
#include "otfluid/error.hpp"

namespace otfluid {

DiagramBackend parse_diagram_backend(std::string_view name) {
    if (name == "cgal") return DiagramBackend::cgal;
    if (name == "clipper") return DiagramBackend::clipper;
    throw Error("unknown diagram backend \"" + std::string(name) + "\" (expected cgal or clipper)");
}

std::string_view to_string(DiagramBackend backend) {
    return backend == DiagramBackend::cgal ? "cgal" : "clipper";
}

double PowerDiagram::fluid_area() const {
    double total = 0.0;
    for (const Cell& c : cells) total += c.area;
    return total;
}

void validate_diagram_input(std::span<const Vec2> sites, std::span<const double> weights, const Box& box) {
    auto finite = [](double v) { return std::isfinite(v); };
    if (!finite(box.min.x) || !finite(box.min.y) || !finite(box.max.x) || !finite(box.max.y) ||
        !(box.max.x > box.min.x) || !(box.max.y > box.min.y)) {
        std::ostringstream m;
        m.precision(17);
        m << "power diagram: the box [" << box.min.x << ", " << box.max.x << "] x [" << box.min.y << ", "
          << box.max.y << "] is empty, inverted or not finite";
        throw Error(m.str());
    }
    if (sites.size() != weights.size())
        throw Error("power diagram: " + std::to_string(sites.size()) + " sites but " + std::to_string(weights.size()) +
                    " weights");
    for (std::size_t i = 0; i < sites.size(); ++i) {
        if (!finite(sites[i].x) || !finite(sites[i].y)) {
            std::ostringstream m;
            m.precision(17);
            m << "power diagram: site " << i << " = (" << sites[i].x << ", " << sites[i].y << ") is not finite";
            throw Error(m.str());
        }
        if (!finite(weights[i])) {
            std::ostringstream m;
            m.precision(17);
            m << "power diagram: weight " << i << " = " << weights[i] << " is not finite";
            throw Error(m.str());
        }
    }
}

PowerDiagram compute_power_diagram(std::span<const Vec2> sites, std::span<const double> weights,
                                   const DiagramDef& def) {
    validate_diagram_input(sites, weights, def.box);
    if (def.air_weight && !std::isfinite(*def.air_weight)) {
        std::ostringstream m;
        m << "power diagram: the air weight " << *def.air_weight << " is not finite";
        throw Error(m.str());
    }
    if (sites.empty()) {
        PowerDiagram empty;
        empty.box_area = def.box.area();
        return empty;
    }
    return def.backend == DiagramBackend::cgal ? detail::compute_power_diagram_cgal(sites, weights, def)
                                               : detail::compute_power_diagram_clipper(sites, weights, def);
}

}  // namespace otfluid
