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

void clip_by_bisector(LabelledPolygon& polygon, LabelledPolygon& scratch, Vec2 site_i, double weight_i, Vec2 site_j,
                      double weight_j, int j) {
    const std::size_t n = polygon.vertices.size();
    if (n < 3) return;
    const Vec2 d = site_j - site_i;
    const double offset = squared_norm(d) + (weight_i - weight_j);
    // Coordinates relative to site i keep the power difference accurate for sites far from the origin.
    auto power_excess = [&](Vec2 x) { return 2.0 * dot(x - site_i, d) - offset; };

    bool any_outside = false;
    bool any_inside = false;
    thread_local std::vector<double> excess;
    excess.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        excess[k] = power_excess(polygon.vertices[k]);
        if (excess[k] > 0.0) any_outside = true;
        else any_inside = true;
    }
    if (!any_outside) return;
    if (!any_inside) {
        polygon.vertices.clear();
        polygon.labels.clear();
        return;
    }

    scratch.vertices.clear();
    scratch.labels.clear();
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
                scratch.labels.push_back(j);
            }
        } else if (fb <= 0.0) {
            scratch.vertices.push_back(a + (fa / (fa - fb)) * (b - a));
            scratch.labels.push_back(polygon.labels[k]);
        }
    }
    std::swap(polygon, scratch);
    if (polygon.vertices.size() < 3) {
        polygon.vertices.clear();
        polygon.labels.clear();
    }
}

void clip_to_box(LabelledPolygon& polygon, LabelledPolygon& scratch, const Box& box) {
    // One side at a time: excess(x) > 0 outside that side; Sutherland–Hodgman as in clip_by_bisector.
    const auto clip_side = [&](auto excess) {
        const std::size_t n = polygon.vertices.size();
        if (n < 3) return;
        bool any_outside = false;
        for (const Vec2& v : polygon.vertices) any_outside = any_outside || excess(v) > 0.0;
        if (!any_outside) return;
        scratch.clear();
        for (std::size_t k = 0; k < n; ++k) {
            const std::size_t next = (k + 1) % n;
            const Vec2 a = polygon.vertices[k];
            const Vec2 b = polygon.vertices[next];
            const double fa = excess(a);
            const double fb = excess(b);
            if (fa <= 0.0) {
                scratch.vertices.push_back(a);
                scratch.labels.push_back(polygon.labels[k]);
                if (fb > 0.0) {
                    scratch.vertices.push_back(a + (fa / (fa - fb)) * (b - a));
                    scratch.labels.push_back(box_edge);
                }
            } else if (fb <= 0.0) {
                scratch.vertices.push_back(a + (fa / (fa - fb)) * (b - a));
                scratch.labels.push_back(polygon.labels[k]);
            }
        }
        std::swap(polygon, scratch);
        if (polygon.vertices.size() < 3) polygon.clear();
    };
    clip_side([&](Vec2 x) { return box.min.x - x.x; });
    clip_side([&](Vec2 x) { return x.x - box.max.x; });
    clip_side([&](Vec2 x) { return box.min.y - x.y; });
    clip_side([&](Vec2 x) { return x.y - box.max.y; });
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
