// Internal: the power diagrams of one set of sites under changing weights, as an OT solve builds them
// (dozens of times, the sites fixed). What depends only on the sites and the box is done once, in reset():
// their validation and, for CGAL, the spatial order of insertion; build() reuses the memory of the last
// diagram and, for CGAL, updates its triangulation when only the weights changed (a reset to the same
// sites keeps it too). Each diagram is bitwise the one compute_power_diagram gives for the same input.
// docs/design.md, "Power diagrams".
#pragma once

#include <memory>
#include <span>

#include "otfluid/power_diagram.hpp"

namespace otfluid::detail {

class PowerDiagramBuilder {
public:
    PowerDiagramBuilder();
    ~PowerDiagramBuilder();
    PowerDiagramBuilder(PowerDiagramBuilder&&) noexcept;
    PowerDiagramBuilder& operator=(PowerDiagramBuilder&&) noexcept;

    // The sites (kept by reference until the next reset) and the diagram definition; throws
    // otfluid::Error on non-finite sites, an empty box or a non-finite air weight.
    void reset(std::span<const Vec2> sites, const DiagramDef& def);
    // The diagram at `weights` (one per site) into `out`, whose memory is reused; throws otfluid::Error on
    // a weight that is not finite.
    void build(std::span<const double> weights, PowerDiagram& out);
    DiagramBuildCounts counts() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The CGAL backend's half of the builder (power_diagram_cgal.cpp, the one file that includes CGAL).
class CgalDiagramBuilder {
public:
    CgalDiagramBuilder();
    ~CgalDiagramBuilder();
    CgalDiagramBuilder(CgalDiagramBuilder&&) noexcept;
    CgalDiagramBuilder& operator=(CgalDiagramBuilder&&) noexcept;

    // Sites and definition already validated.
    void reset(std::span<const Vec2> sites, const DiagramDef& def);
    void build(std::span<const double> weights, PowerDiagram& out);
    DiagramBuildCounts counts() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace otfluid::detail
