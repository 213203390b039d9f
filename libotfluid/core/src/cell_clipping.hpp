// Internal to the power-diagram backends: a convex cell polygon whose edges remember what made them
// (a neighbour's power bisector or the box), Sutherland–Hodgman clipping by one power bisector, and
// the shared finishing step (disk clipping, moments, shared edges) that makes both backends agree.
#pragma once

#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "otfluid/power_diagram.hpp"

namespace otfluid::detail {

// Below this many cells of work a parallel region costs more than it saves: 15% faster at N = 1000 on
// an idle machine, but with OpenMP's default spinning, 4x slower (23 s against 6 s for the default scene)
// when another process competes for the two cores — as under `ctest --parallel 2`.
inline constexpr int parallel_min_cells = 4096;

// Vertex k and the label of the edge from vertex k to vertex k+1 (neighbour index or box_edge).
struct LabelledPolygon {
    std::vector<Vec2> vertices;
    std::vector<int> labels;

    bool empty() const { return vertices.size() < 3; }
};

// Makes `polygon` the box again, reusing its memory (this runs once per cell per diagram).
void reset_to_box(LabelledPolygon& polygon, const Box& box);

// Keeps the part of `polygon` where site i's power is no larger than site j's (docs/math.md, eq. (P3)):
//   2 (x − y_i)·(y_j − y_i) − |y_j − y_i|² − (w_i − w_j) ≤ 0.
// `scratch` is reused between calls to avoid allocations.
void clip_by_bisector(LabelledPolygon& polygon, LabelledPolygon& scratch, Vec2 site_i, double weight_i, Vec2 site_j,
                      double weight_j, int j);

// One edge a cell shares with a neighbour, seen from the cell.
struct SharedPiece {
    int neighbour = 0;
    double length = 0.0;
    Vec2 midpoint;
};

// Everything one site contributes to the diagram.
struct CellResult {
    Cell cell;
    std::vector<SharedPiece> shared;  // neighbour ascending
};

// Turns a clipped polygon into the cell: clipped by the disk of radius sqrt(max(w_i − air_weight, 0))
// when there is air, then moments about the site, arc length, boundary and shared-edge lengths.
CellResult finish_cell(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                       bool keep_boundary);

// Assembles per-site results (indexed by site) into the diagram, shared edges sorted by (i, j).
PowerDiagram assemble_diagram(std::vector<CellResult>& results, const Box& box);

PowerDiagram compute_power_diagram_clipper(std::span<const Vec2> sites, std::span<const double> weights,
                                           const DiagramDef& def);
PowerDiagram compute_power_diagram_cgal(std::span<const Vec2> sites, std::span<const double> weights,
                                        const DiagramDef& def);

}  // namespace otfluid::detail
