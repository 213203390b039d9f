// Backend 2, the baseline: every cell starts as the box and is clipped (Sutherland–Hodgman) by the power
// bisector of every other site, O(N²). Independent of CGAL, so the two backends check each other.
// Known limitation: two sites at the same point with equal weights both keep the whole region their
// bisector cannot split (docs/design.md); CGAL keeps one of them and hides the other.
#include "cell_clipping.hpp"

namespace otfluid::detail {

PowerDiagram compute_power_diagram_clipper(std::span<const Vec2> sites, std::span<const double> weights,
                                           const DiagramDef& def) {
    const int n = static_cast<int>(sites.size());
    std::vector<CellResult> results(sites.size());
#pragma omp parallel if (n >= 64)  // O(N) work per cell: worth threads early
    {
        LabelledPolygon polygon, scratch;
#pragma omp for schedule(dynamic, 16)
        for (int i = 0; i < n; ++i) {
            reset_to_box(polygon, def.box);
            for (int j = 0; j < n && !polygon.empty(); ++j)
                if (j != i) clip_by_bisector(polygon, scratch, sites[i], weights[i], sites[j], weights[j], j);
            results[i] = finish_cell(polygon, sites[i], weights[i], def.air_weight, def.keep_boundaries, def.obstacles);
        }
    }
    return assemble_diagram(results, def);
}

}  // namespace otfluid::detail
