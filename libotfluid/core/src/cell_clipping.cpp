// Sutherland–Hodgman clipping of labelled convex polygons and the finishing step shared by both
// power-diagram backends (docs/design.md, "Power diagrams").
#include "cell_clipping.hpp"

#include <algorithm>
#include <cmath>

namespace otfluid::detail {

void reset_to_box(LabelledPolygon& polygon, const Box& box) {
    polygon.vertices.assign({box.min, {box.max.x, box.min.y}, box.max, {box.min.x, box.max.y}});
    polygon.labels.assign(4, box_edge);
}

namespace {

// Keeps the part of `polygon` where excess(x) ≤ 0 (Sutherland–Hodgman); the edge the cut adds is labelled
// `new_label`. Polygons of fewer than 3 vertices are left as they are; a cut leaving fewer is emptied.
template <class Excess>
void clip_half_plane(LabelledPolygon& polygon, LabelledPolygon& scratch, Excess excess_of, int new_label) {
    const std::size_t n = polygon.vertices.size();
    if (n < 3) return;
    bool any_outside = false;
    bool any_inside = false;
    thread_local std::vector<double> excess;
    excess.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        excess[k] = excess_of(polygon.vertices[k]);
        if (excess[k] > 0.0) any_outside = true;
        else any_inside = true;
    }
    if (!any_outside) return;
    if (!any_inside) {
        polygon.clear();
        return;
    }
    scratch.clear();
    for (std::size_t k = 0; k < n; ++k) {
        const std::size_t next = (k + 1) % n;
        const Vec2 a = polygon.vertices[k];
        const Vec2 b = polygon.vertices[next];
        const double fa = excess[k];
        const double fb = excess[next];
        if (fa <= 0.0) {
            scratch.vertices.push_back(a);
            scratch.labels.push_back(polygon.labels[k]);
            if (fb > 0.0) {
                scratch.vertices.push_back(a + (fa / (fa - fb)) * (b - a));
                scratch.labels.push_back(new_label);
            }
        } else if (fb <= 0.0) {
            scratch.vertices.push_back(a + (fa / (fa - fb)) * (b - a));
            scratch.labels.push_back(polygon.labels[k]);
        }
    }
    std::swap(polygon, scratch);
    if (polygon.vertices.size() < 3) polygon.clear();
}

}  // namespace

void clip_by_bisector(LabelledPolygon& polygon, LabelledPolygon& scratch, Vec2 site_i, double weight_i, Vec2 site_j,
                      double weight_j, int j) {
    const Vec2 d = site_j - site_i;
    const double offset = squared_norm(d) + (weight_i - weight_j);
    // Coordinates relative to site i keep the power difference accurate for sites far from the origin.
    clip_half_plane(polygon, scratch, [&](Vec2 x) { return 2.0 * dot(x - site_i, d) - offset; }, j);
}

void clip_to_box(LabelledPolygon& polygon, LabelledPolygon& scratch, const Box& box) {
    // One side at a time: excess(x) > 0 outside that side.
    clip_half_plane(polygon, scratch, [&](Vec2 x) { return box.min.x - x.x; }, box_edge);
    clip_half_plane(polygon, scratch, [&](Vec2 x) { return x.x - box.max.x; }, box_edge);
    clip_half_plane(polygon, scratch, [&](Vec2 x) { return box.min.y - x.y; }, box_edge);
    clip_half_plane(polygon, scratch, [&](Vec2 x) { return x.y - box.max.y; }, box_edge);
}

CellResult finish_cell(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                       bool keep_boundary) {
    CellResult result;
    finish_cell(polygon, site, weight, air_weight, keep_boundary, result.cell,
                [&](int label, double length, Vec2 midpoint) { result.shared.push_back({label, length, midpoint}); });
    // A convex cell meets each neighbour along one edge, but clipping can split a bisector edge at a
    // vertex of zero length; merge by neighbour so each pair appears once (the midpoint of the merged
    // pieces is their length-weighted mean: both lie on the same bisector).
    std::stable_sort(result.shared.begin(), result.shared.end(),
                     [](const SharedPiece& a, const SharedPiece& b) { return a.neighbour < b.neighbour; });
    std::size_t out = 0;
    for (std::size_t k = 0; k < result.shared.size(); ++k) {
        const SharedPiece& piece = result.shared[k];
        if (out > 0 && result.shared[out - 1].neighbour == piece.neighbour) {
            SharedPiece& merged = result.shared[out - 1];
            merge_shared_piece(merged.length, merged.midpoint, piece.length, piece.midpoint);
        } else {
            result.shared[out++] = piece;
        }
    }
    result.shared.resize(out);
    return result;
}

PowerDiagram assemble_diagram(std::vector<CellResult>& results, const Box& box, bool edge_midpoints) {
    PowerDiagram diagram;
    diagram.box_area = box.area();
    diagram.cells.resize(results.size());
    std::size_t edge_count = 0;
    for (const CellResult& r : results) edge_count += r.shared.size();
    diagram.edges.reserve(edge_count / 2 + 1);
    for (std::size_t i = 0; i < results.size(); ++i) {
        diagram.cells[i] = std::move(results[i].cell);
        for (const SharedPiece& piece : results[i].shared)
            if (piece.neighbour > static_cast<int>(i))
            {
                diagram.edges.push_back({static_cast<int>(i), piece.neighbour, piece.length});
                if (edge_midpoints) diagram.edge_midpoints.push_back(piece.midpoint);
            }
    }
    return diagram;
}

}  // namespace otfluid::detail
