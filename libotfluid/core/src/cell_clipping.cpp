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

namespace {

bool boxes_meet(const Box& reach, Vec2 a, Vec2 b) {
    return !(std::max(a.x, b.x) < reach.min.x || std::min(a.x, b.x) > reach.max.x || std::max(a.y, b.y) < reach.min.y ||
             std::min(a.y, b.y) > reach.max.y);
}

}  // namespace

bool near_obstacles(std::span<const Obstacle> obstacles, Vec2 a, Vec2 b) {
    return std::any_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) { return boxes_meet(o.bounds(), a, b); });
}

bool outside_obstacles(std::span<const Obstacle> obstacles, Vec2 a, Vec2 b, double& length, Vec2& midpoint) {
    const double whole = norm(b - a);
    length = whole;
    Vec2 moment = whole * (0.5 * (a + b));
    // The obstacles do not overlap, so their parts of the segment are disjoint and subtract one by one.
    for (const Obstacle& o : obstacles) {
        if (!boxes_meet(o.bounds(), a, b)) continue;
        const SegmentPart part = segment_inside(o, a, b);
        const double inside = part.fraction() * whole;
        if (!(inside > 0.0)) continue;
        length -= inside;
        moment -= inside * (a + (0.5 * (part.t0 + part.t1)) * (b - a));
    }
    if (!(length > 1e-12 * whole)) return false;
    midpoint = moment / length;
    return true;
}

namespace {

// The part of the uncut cell (polygon, cut by disk(site, radius) with air) inside one obstacle.
struct ObstacleCut {
    Moments moments;           // second moment about the site
    double arc_length = 0.0;
    Vec2 arc_normal;
    Vec2 term;                 // (O3): ∫ (x − y) dx over the part, plus the pressure of the box pieces in it
};

bool overlaps(const Box& a, const Box& b) {
    return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y;
}

// The box pieces of a polygon's edges inside something: edge k's part of length `length` about `midpoint`.
void add_box_piece(ObstacleCut& cut, const LabelledPolygon& polygon, std::size_t k, double length, Vec2 midpoint,
                   Vec2 site, double pressure_weight) {
    const std::size_t n = polygon.vertices.size();
    const Vec2 e = polygon.vertices[(k + 1) % n] - polygon.vertices[k];
    const Vec2 half = (0.5 * length / norm(e)) * e;
    cut.term += pressure_on_piece(midpoint - half, midpoint + half, site, pressure_weight);
}

bool cut_by_obstacle(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                     const Obstacle& o, ObstacleCut& cut) {
    const double pressure_weight = weight - air_weight.value_or(0.0);
    const std::optional<double> radius =
        air_weight ? std::optional<double>(std::sqrt(std::max(weight - *air_weight, 0.0))) : std::nullopt;
    thread_local DiskIntersection clipped;
    if (o.kind == Obstacle::Kind::disk) {
        // Without air only (validate_obstacles): polygon ∩ obstacle disk, moments about its centre moved to
        // the site, ∫|x − y|² = ∫|x − c|² + 2 (c − y)·∫(x − c) + |c − y|² |C|.
        intersect_polygon_disk(polygon.vertices, o.centre, o.radius, clipped);
        const Moments& m = clipped.moments;
        if (!(m.area > 0.0)) return false;
        const Vec2 shift = o.centre - site;
        cut.moments = m;
        cut.moments.second_moment = m.second_moment + 2.0 * dot(shift, m.first_moment - m.area * o.centre) +
                                    squared_norm(shift) * m.area;
        for (std::size_t k = 0; k < polygon.vertices.size(); ++k)
            if (polygon.labels[k] == box_edge && clipped.edge_length[k] > 0.0)
                add_box_piece(cut, polygon, k, clipped.edge_length[k], clipped.edge_midpoint[k], site, pressure_weight);
    } else {
        // polygon ∩ obstacle is convex: the polygon clipped by each side of the obstacle (inside: left of it).
        thread_local LabelledPolygon inside, scratch;
        inside = polygon;
        const std::size_t sides = o.vertices.size();
        for (std::size_t s = 0; s < sides && !inside.empty(); ++s) {
            const Vec2 a = o.vertices[s];
            const Vec2 e = o.vertices[(s + 1) % sides] - a;
            clip_half_plane(inside, scratch, [&](Vec2 x) { return -cross(e, x - a); }, obstacle_edge);
        }
        if (inside.empty()) return false;
        const std::size_t n = inside.vertices.size();
        if (!radius) {
            cut.moments = polygon_moments(inside.vertices, site);
            if (!(cut.moments.area > 0.0)) return false;
            for (std::size_t k = 0; k < n; ++k)
                if (inside.labels[k] == box_edge)
                    cut.term += pressure_on_piece(inside.vertices[k], inside.vertices[(k + 1) % n], site, pressure_weight);
        } else {
            intersect_polygon_disk(inside.vertices, site, *radius, clipped);
            if (!(clipped.moments.area > 0.0)) return false;
            cut.moments = clipped.moments;
            cut.arc_length = clipped.arc_length;
            cut.arc_normal = clipped.arc_normal;
            for (std::size_t k = 0; k < n; ++k)
                if (inside.labels[k] == box_edge && clipped.edge_length[k] > 0.0)
                    add_box_piece(cut, inside, k, clipped.edge_length[k], clipped.edge_midpoint[k], site, pressure_weight);
        }
    }
    cut.term += cut.moments.first_moment - cut.moments.area * site;
    return true;
}

}  // namespace

void subtract_obstacles(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                        std::span<const Obstacle> obstacles, Cell& cell, Vec2* terms) {
    Box reach{polygon.vertices.front(), polygon.vertices.front()};
    for (const Vec2 v : polygon.vertices) {
        reach.min = {std::min(reach.min.x, v.x), std::min(reach.min.y, v.y)};
        reach.max = {std::max(reach.max.x, v.x), std::max(reach.max.y, v.y)};
    }
    if (air_weight) {
        // With air the cell lies in its disk too: most surface cells' polygons are far larger than it.
        const double r = std::sqrt(std::max(weight - *air_weight, 0.0));
        reach.min = {std::max(reach.min.x, site.x - r), std::max(reach.min.y, site.y - r)};
        reach.max = {std::min(reach.max.x, site.x + r), std::min(reach.max.y, site.y + r)};
    }
    const double whole = cell.area;
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
        if (!overlaps(reach, obstacles[k].bounds())) continue;
        ObstacleCut cut;
        if (!cut_by_obstacle(polygon, site, weight, air_weight, obstacles[k], cut)) continue;
        cell.area -= cut.moments.area;
        cell.first_moment -= cut.moments.first_moment;
        cell.second_moment -= cut.moments.second_moment;
        cell.arc_length -= cut.arc_length;
        cell.arc_normal -= cut.arc_normal;
        terms[k] = cut.term;
    }
    // A cell inside an obstacle up to rounding has nothing left; what is left is not negative.
    if (!(cell.area > 1e-12 * whole)) {
        empty_measures(cell, site);
        return;
    }
    cell.second_moment = std::max(cell.second_moment, 0.0);
    cell.arc_length = std::max(cell.arc_length, 0.0);
    cell.centroid = cell.first_moment / cell.area;
}

CellResult finish_cell(const LabelledPolygon& polygon, Vec2 site, double weight, std::optional<double> air_weight,
                       bool keep_boundary, std::span<const Obstacle> obstacles) {
    CellResult result;
    result.obstacle_terms.resize(obstacles.size());
    finish_cell(
        polygon, site, weight, air_weight, keep_boundary, result.cell,
        [&](int label, double length, Vec2 midpoint) { result.shared.push_back({label, length, midpoint}); }, obstacles,
        result.obstacle_terms.data());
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

PowerDiagram assemble_diagram(std::vector<CellResult>& results, const DiagramDef& def) {
    const bool edge_midpoints = def.edge_midpoints;
    PowerDiagram diagram;
    diagram.box_area = domain_area(def.box, def.obstacles);
    for (const CellResult& r : results)
        diagram.obstacle_terms.insert(diagram.obstacle_terms.end(), r.obstacle_terms.begin(), r.obstacle_terms.end());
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
