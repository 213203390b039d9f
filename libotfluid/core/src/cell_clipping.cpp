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

CellResult finish_cell(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                       bool keep_boundary) {
    CellResult result;
    Cell& cell = result.cell;
    cell.centroid = site;
    if (polygon.empty()) return result;
    const std::size_t n = polygon.vertices.size();

    auto add_shared = [&](int label, double length, Vec2 midpoint) {
        if (label >= 0) result.shared.push_back({label, length, midpoint});
    };

    if (!air_weight) {
        const Moments m = polygon_moments(polygon.vertices, site);
        if (!(m.area > 0.0)) return result;
        cell.area = m.area;
        cell.first_moment = m.first_moment;
        cell.second_moment = m.second_moment;
        for (std::size_t k = 0; k < n; ++k) {
            const Vec2 a = polygon.vertices[k];
            const Vec2 b = polygon.vertices[(k + 1) % n];
            add_shared(polygon.labels[k], norm(b - a), 0.5 * (a + b));
            if (keep_boundary) cell.boundary.push_back({polygon.vertices[k], polygon.labels[k]});
        }
    } else {
        const double radius = std::sqrt(std::max(weight - *air_weight, 0.0));
        thread_local DiskIntersection clipped;
        detail::intersect_polygon_disk(polygon.vertices, site, radius, clipped);
        if (!(clipped.moments.area > 0.0)) return result;
        cell.area = clipped.moments.area;
        cell.first_moment = clipped.moments.first_moment;
        cell.second_moment = clipped.moments.second_moment;
        cell.arc_length = clipped.arc_length;
        cell.arc_normal = clipped.arc_normal;
        for (std::size_t k = 0; k < n; ++k)
            if (clipped.edge_length[k] > 0.0)
                add_shared(polygon.labels[k], clipped.edge_length[k], clipped.edge_midpoint[k]);
        if (keep_boundary)
            for (const BoundaryPiece& piece : clipped.boundary)
                cell.boundary.push_back(
                    {piece.start, piece.edge == arc_piece ? arc_edge : polygon.labels[static_cast<std::size_t>(piece.edge)]});
    }
    cell.centroid = cell.first_moment / cell.area;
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
            const double length = merged.length + piece.length;
            if (length > 0.0) merged.midpoint = (merged.length / length) * merged.midpoint + (piece.length / length) * piece.midpoint;
            merged.length = length;
        } else {
            result.shared[out++] = piece;
        }
    }
    result.shared.resize(out);
    return result;
}

PowerDiagram assemble_diagram(std::vector<CellResult>& results, const Box& box) {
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
                diagram.edges.push_back({static_cast<int>(i), piece.neighbour, piece.length, piece.midpoint});
    }
    return diagram;
}

}  // namespace otfluid::detail
