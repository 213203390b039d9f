// Internal to the power-diagram backends: a convex cell polygon whose edges remember what made them
// (a neighbour's power bisector or the box), Sutherland–Hodgman clipping by one power bisector or by the
// box, and the shared finishing step (disk clipping, moments, shared edges) that makes both backends agree.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "otfluid/power_diagram.hpp"

namespace otfluid::detail {

// Below this many cells of work a parallel region costs more than it saves: 15% faster at N = 1000 on
// an idle machine, but with OpenMP's default spinning, 4x slower (23 s against 6 s for the default scene)
// when another process competes for the two cores — as under `ctest --parallel 2`.
inline constexpr int parallel_min_cells = 4096;

// The label of the edges an obstacle's side adds when a cell is clipped to the obstacle (never in a Cell).
inline constexpr int obstacle_edge = -3;

// Vertex k and the label of the edge from vertex k to vertex k+1 (neighbour index or box_edge).
struct LabelledPolygon {
    std::vector<Vec2> vertices;
    std::vector<int> labels;

    bool empty() const { return vertices.size() < 3; }
    void clear() {
        vertices.clear();
        labels.clear();
    }
};

// Makes `polygon` the box again, reusing its memory (this runs once per cell per diagram).
void reset_to_box(LabelledPolygon& polygon, const Box& box);

// Keeps the part of `polygon` where site i's power is no larger than site j's (docs/math.md, eq. (P3)):
//   2 (x − y_i)·(y_j − y_i) − |y_j − y_i|² − (w_i − w_j) ≤ 0.
// `scratch` is reused between calls to avoid allocations.
void clip_by_bisector(LabelledPolygon& polygon, LabelledPolygon& scratch, Vec2 site_i, double weight_i, Vec2 site_j,
                      double weight_j, int j);

// Keeps the part of `polygon` inside the box; the new edges are labelled box_edge.
void clip_to_box(LabelledPolygon& polygon, LabelledPolygon& scratch, const Box& box);

// Whether the box of segment a–b meets the box of some obstacle.
bool near_obstacles(std::span<const Obstacle> obstacles, Vec2 a, Vec2 b);

// The parts of segment a→b outside every obstacle: their total length and length-weighted midpoint; false
// when less than 1e-12 of it is left.
bool outside_obstacles(std::span<const Obstacle> obstacles, Vec2 a, Vec2 b, double& length, Vec2& midpoint);

// (O1)-(O3): removes from `cell` (the polygon, cut by the site's disk with air) its parts inside the obstacles;
// a cell left with less than 1e-12 of its area is emptied. terms[k]: obstacle k's force term.
void subtract_obstacles(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                        std::span<const Obstacle> obstacles, Cell& cell, Vec2* terms);

// finish_cell without obstacles. The sink gets each piece as (label, length, midpoint) or, when it takes
// (label, length, midpoint, p, q), with the polygon edge p→q the piece lies on (finish_cell with obstacles
// trims it).
// An empty cell's measures: no area, no moments, no arc, its centroid at its site (the boundary is kept).
inline void empty_measures(Cell& cell, Vec2 site) {
    cell.area = 0.0;
    cell.first_moment = {};
    cell.second_moment = 0.0;
    cell.arc_length = 0.0;
    cell.arc_normal = {};
    cell.centroid = site;
}

template <class SharedEdgeSink>
void finish_cell_pieces(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                        bool keep_boundary, Cell& cell, SharedEdgeSink&& shared) {
    constexpr bool wants_ends = std::is_invocable_v<SharedEdgeSink&, int, double, Vec2, Vec2, Vec2>;
    empty_measures(cell, site);
    if (keep_boundary) cell.boundary.clear();
    if (polygon.empty()) return;
    const std::size_t n = polygon.vertices.size();
    if (!air_weight) {
        const Moments m = polygon_moments(polygon.vertices, site);
        if (!(m.area > 0.0)) return;
        cell.area = m.area;
        cell.first_moment = m.first_moment;
        cell.second_moment = m.second_moment;
        for (std::size_t k = 0; k < n; ++k) {
            const Vec2 a = polygon.vertices[k];
            const Vec2 b = polygon.vertices[(k + 1) % n];
            if (polygon.labels[k] >= 0) {
                if constexpr (wants_ends) shared(polygon.labels[k], norm(b - a), 0.5 * (a + b), a, b);
                else shared(polygon.labels[k], norm(b - a), 0.5 * (a + b));
            }
            if (keep_boundary) cell.boundary.push_back({polygon.vertices[k], polygon.labels[k]});
        }
    } else {
        const double radius = std::sqrt(std::max(weight - *air_weight, 0.0));
        thread_local DiskIntersection clipped;
        intersect_polygon_disk(polygon.vertices, site, radius, clipped);
        if (!(clipped.moments.area > 0.0)) return;
        cell.area = clipped.moments.area;
        cell.first_moment = clipped.moments.first_moment;
        cell.second_moment = clipped.moments.second_moment;
        cell.arc_length = clipped.arc_length;
        cell.arc_normal = clipped.arc_normal;
        for (std::size_t k = 0; k < n; ++k)
            if (clipped.edge_length[k] > 0.0 && polygon.labels[k] >= 0) {
                if constexpr (wants_ends)
                    shared(polygon.labels[k], clipped.edge_length[k], clipped.edge_midpoint[k], polygon.vertices[k],
                           polygon.vertices[(k + 1) % n]);
                else
                    shared(polygon.labels[k], clipped.edge_length[k], clipped.edge_midpoint[k]);
            }
        if (keep_boundary)
            for (const BoundaryPiece& piece : clipped.boundary)
                cell.boundary.push_back(
                    {piece.start, piece.edge == arc_piece ? arc_edge : polygon.labels[static_cast<std::size_t>(piece.edge)]});
    }
    cell.centroid = cell.first_moment / cell.area;
}

// Turns a clipped polygon into `cell`: clipped by the disk of radius sqrt(max(w_i − air_weight, 0)) when
// there is air, then moments about the site, arc length and, with keep_boundary, the boundary (its memory
// reused). Without keep_boundary the boundary is not touched: `cell` must have none. The cell is only
// written, never read: the cells of a diagram are written far apart in memory, and a read would wait for
// each of them (a profile showed it).
// Each straight piece of the boundary along a neighbour's bisector is reported as shared(neighbour,
// length, midpoint), pieces of one neighbour possibly more than once (clipping can split an edge at a vertex
// of zero length); with air only pieces of positive length inside the disk. With air the cell's arc normal
// (G8) is set too.
// With obstacles (docs/math.md, (O1)-(O3)) the moments and arcs of each cell ∩ obstacle are subtracted, each
// shared piece is trimmed to its part outside the obstacles (outside_obstacles), and obstacle_terms
// (one per obstacle) receives each obstacle's force term. Without, none of that code runs.
template <class SharedEdgeSink>
void finish_cell(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                 bool keep_boundary, Cell& cell, SharedEdgeSink&& shared, std::span<const Obstacle> obstacles = {},
                 Vec2* obstacle_terms = nullptr) {
    if (!obstacles.empty()) {
        for (std::size_t k = 0; k < obstacles.size(); ++k) obstacle_terms[k] = {};
        const auto trimmed = [&](int label, double length, Vec2 midpoint, Vec2 p, Vec2 q) {
            // The piece lies on p→q: an edge whose box meets no obstacle's is passed on as it is.
            if (!near_obstacles(obstacles, p, q)) return shared(label, length, midpoint);
            const Vec2 half = (0.5 * length / norm(q - p)) * (q - p);
            double kept = 0.0;
            Vec2 middle;
            if (outside_obstacles(obstacles, midpoint - half, midpoint + half, kept, middle)) shared(label, kept, middle);
        };
        finish_cell_pieces(polygon, site, weight, air_weight, keep_boundary, cell, trimmed);
        if (cell.area > 0.0) subtract_obstacles(polygon, site, weight, air_weight, obstacles, cell, obstacle_terms);
        return;
    }
    finish_cell_pieces(polygon, site, weight, air_weight, keep_boundary, cell, shared);
}

// One edge a cell shares with a neighbour, seen from the cell.
struct SharedPiece {
    int neighbour = 0;
    double length = 0.0;
    Vec2 midpoint;
};

// Adds a piece of the same bisector (clipping can split an edge at a vertex of zero length) to a merged
// edge: the lengths add, the midpoint is their length-weighted mean. Both backends merge by this rule.
inline void merge_shared_piece(double& length, Vec2& midpoint, double piece_length, Vec2 piece_midpoint) {
    const double total = length + piece_length;
    if (total > 0.0) midpoint = (length / total) * midpoint + (piece_length / total) * piece_midpoint;
    length = total;
}

// Everything one site contributes to the diagram (the clipper backend).
struct CellResult {
    Cell cell;
    std::vector<SharedPiece> shared;  // neighbour ascending
    std::vector<Vec2> obstacle_terms; // one per obstacle, with obstacles only
};

// finish_cell into a CellResult, the pieces of each neighbour merged into one shared edge.
CellResult finish_cell(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                       bool keep_boundary, std::span<const Obstacle> obstacles = {});

// Assembles per-site results (indexed by site) into the diagram, shared edges sorted by (i, j).
PowerDiagram assemble_diagram(std::vector<CellResult>& results, const DiagramDef& def);

PowerDiagram compute_power_diagram_clipper(std::span<const Vec2> sites, std::span<const double> weights,
                                           const DiagramDef& def);
PowerDiagram compute_power_diagram_cgal(std::span<const Vec2> sites, std::span<const double> weights,
                                        const DiagramDef& def);

}  // namespace otfluid::detail
