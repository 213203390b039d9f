// The power-diagram builder (power_diagram_builder.hpp): checks once per set of sites, then one backend.
#include "power_diagram_builder.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "cell_clipping.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid::detail {

struct PowerDiagramBuilder::Impl {
    std::span<const Vec2> sites;
    DiagramDef def;
    CgalDiagramBuilder cgal;
};

PowerDiagramBuilder::PowerDiagramBuilder() : impl_(std::make_unique<Impl>()) {}
PowerDiagramBuilder::~PowerDiagramBuilder() = default;
PowerDiagramBuilder::PowerDiagramBuilder(PowerDiagramBuilder&&) noexcept = default;
PowerDiagramBuilder& PowerDiagramBuilder::operator=(PowerDiagramBuilder&&) noexcept = default;

void PowerDiagramBuilder::reset(std::span<const Vec2> sites, const DiagramDef& def) {
    validate_diagram_input(sites, std::vector<double>(sites.size(), 0.0), def.box);
    if (def.air_weight && !std::isfinite(*def.air_weight))
        throw Error("power diagram: the air weight " + number_text(*def.air_weight) + " is not finite");
    if (!def.obstacles.empty()) validate_obstacles(def.obstacles, def.box, def.air_weight.has_value());
    impl_->sites = sites;
    impl_->def = def;
    if (def.backend == DiagramBackend::cgal && !sites.empty()) impl_->cgal.reset(sites, def);
}

DiagramBuildCounts PowerDiagramBuilder::counts() const { return impl_->cgal.counts(); }

void PowerDiagramBuilder::build(std::span<const double> weights, PowerDiagram& out) {
    const std::span<const Vec2> sites = impl_->sites;
    if (weights.size() != sites.size())
        throw Error("power diagram: " + count_text(static_cast<long>(sites.size()), "site") + " but " +
                    count_text(static_cast<long>(weights.size()), "weight"));
    for (std::size_t i = 0; i < weights.size(); ++i)
        if (!std::isfinite(weights[i]))
            throw Error("power diagram: weight " + std::to_string(i) + " = " + number_text(weights[i]) + " is not finite");
    if (sites.empty()) {
        out = PowerDiagram{};
        out.box_area = domain_area(impl_->def.box, impl_->def.obstacles);
    } else if (impl_->def.backend == DiagramBackend::cgal) {
        impl_->cgal.build(weights, out);
    } else {
        out = compute_power_diagram_clipper(sites, weights, impl_->def);
    }
}

}  // namespace otfluid::detail
