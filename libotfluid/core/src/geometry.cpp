// Closed-form integrals of convex polygons and of (convex polygon) ∩ (disk). docs/math.md, "Geometry".
// Everything is integrated as a fan of signed pieces about a reference point o: a straight edge p→q
// contributes the triangle (o, p, q) (G1)-(G3), an arc the circular sector it subtends (G5).
#include "otfluid/geometry.hpp"

#include <algorithm>
#include <limits>
#include <numbers>

namespace otfluid {
namespace {

constexpr double two_pi = 2.0 * std::numbers::pi;

// Adds the signed triangle (0, p, q) to the moments (coordinates relative to the reference point).
void add_triangle(Moments& m, Vec2 p, Vec2 q) {
    const double c = cross(p, q);
    m.area += 0.5 * c;
    m.first_moment += (c / 6.0) * (p + q);
    m.second_moment += c * (dot(p, p) + dot(p, q) + dot(q, q)) / 12.0;
}

// (sin b − sin a, cos a − cos b) for b = a + span: the arc's chord turned by −90°, over r. It gives the
// sector's first moment (G5) and the arc's integrated normal (G8).
Vec2 arc_turn(double a, double span) {
    const double b = a + span;
    return Vec2{std::sin(b) - std::sin(a), std::cos(a) - std::cos(b)};
}

// Adds the sector of the circle of radius r about 0 from angle a to angle a + span (G5); `turn` is
// arc_turn(a, span).
void add_sector(Moments& m, double r, double span, Vec2 turn) {
    m.area += 0.5 * r * r * span;
    m.first_moment += (r * r * r / 3.0) * turn;
    m.second_moment += 0.25 * r * r * r * r * span;
}

// Whether the origin lies in the convex polygon: every fan triangle (0, p, q) has non-negative area.
// Only asked when the circle meets no edge, so the origin is either inside or at least r outside; the
// tolerance keeps near-zero-length edges (clipping leaves them at cell corners), whose direction is
// rounding noise, from voting "outside".
bool contains_origin(std::span<const Vec2> relative) {
    const std::size_t n = relative.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 p = relative[k];
        const Vec2 q = relative[(k + 1) % n];
        if (cross(p, q) < -1e-12 * norm(p) * norm(q)) return false;
    }
    return true;
}

// Where the infinite line p + t d (d = q − p) meets the circle |x| = r, with p, q relative to the centre.
// The crossings are computed from the foot of the perpendicular f = (d × p / |d|²) d⊥ and the half
// chord h = sqrt(r²|d|² − (p × d)²) / |d|² (Lagrange's identity for b² − ac), not from the quadratic
// formula in t: that loses all precision for a small disk beside a long edge (|p| ≫ r).
struct LineCircle {
    bool meets = false;
    double t0 = 0.0, t1 = 0.0;   // t at the two crossings, t0 ≤ t1
    Vec2 first, second;          // the crossing points, relative to the centre
};

LineCircle line_circle(Vec2 p, Vec2 q, double r) {
    LineCircle out;
    const Vec2 d = q - p;
    const double a = dot(d, d);
    if (a <= 0.0) return out;
    const double off_line = cross(d, p);
    const double disc = a * r * r - off_line * off_line;
    if (disc < 0.0) return out;
    const double half = std::sqrt(disc) / a;
    const double t_foot = -dot(p, d) / a;
    const Vec2 foot = (off_line / a) * Vec2{-d.y, d.x};
    out.meets = true;
    out.t0 = t_foot - half;
    out.t1 = t_foot + half;
    out.first = foot - half * d;
    out.second = foot + half * d;
    return out;
}

}  // namespace

Moments polygon_moments(std::span<const Vec2> polygon, Vec2 about) {
    Moments m;
    const std::size_t n = polygon.size();
    if (n < 3) return m;
    for (std::size_t k = 0; k < n; ++k) add_triangle(m, polygon[k] - about, polygon[(k + 1) % n] - about);
    m.first_moment += m.area * about;
    return m;
}

double polygon_area(std::span<const Vec2> polygon) { return polygon_moments(polygon, {}).area; }

Vec2 polygon_centroid(std::span<const Vec2> polygon) {
    if (polygon.empty()) return {};
    return polygon_moments(polygon, polygon[0]).centroid();
}

DiskIntersection intersect_polygon_disk(std::span<const Vec2> polygon, Vec2 centre, double radius) {
    DiskIntersection out;
    detail::intersect_polygon_disk(polygon, centre, radius, out);
    return out;
}

void detail::intersect_polygon_disk(std::span<const Vec2> polygon, Vec2 centre, double radius, DiskIntersection& out) {
    const std::size_t n = polygon.size();
    out.moments = Moments{};
    out.arc_length = 0.0;
    out.arc_normal = Vec2{};
    out.boundary.clear();
    out.edge_length.assign(n, 0.0);
    out.edge_midpoint.assign(n, Vec2{});
    if (n < 3 || !(radius > 0.0)) return;

    // Scratch kept per thread: this runs once per cell per diagram, and allocation showed in profiles.
    thread_local std::vector<Vec2> u;
    thread_local std::vector<char> inside;
    u.resize(n);
    inside.resize(n);
    const double r2 = radius * radius;
    bool all_inside = true;
    for (std::size_t k = 0; k < n; ++k) {
        u[k] = polygon[k] - centre;
        inside[k] = squared_norm(u[k]) <= r2;
        all_inside = all_inside && inside[k];
    }

    Moments m;
    if (all_inside) {
        for (std::size_t k = 0; k < n; ++k) {
            add_triangle(m, u[k], u[(k + 1) % n]);
            out.edge_length[k] = norm(u[(k + 1) % n] - u[k]);
            out.edge_midpoint[k] = 0.5 * (polygon[k] + polygon[(k + 1) % n]);
            out.boundary.push_back({polygon[k], static_cast<int>(k)});
        }
        m.first_moment += m.area * centre;
        out.moments = m;
        return;
    }

    // Each edge's part inside the disk, from a to b, and whether it enters / leaves the disk there (G4).
    // Classifying vertices once keeps entries and exits alternating even when a vertex lies on the circle.
    struct Crossing {
        Vec2 point;
        bool entry;
        double angle;
    };
    struct Segment {
        std::size_t edge;
        Vec2 a, b;
        bool ends_in_exit;
    };
    thread_local std::vector<Crossing> crossings;
    thread_local std::vector<Segment> segments;
    crossings.clear();
    segments.clear();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 p = u[k];
        const Vec2 q = u[(k + 1) % n];
        const bool p_in = inside[k];
        const bool q_in = inside[(k + 1) % n];
        bool entry = false, exit = false;
        const LineCircle hit = line_circle(p, q, radius);
        // Each end of the inside part is a vertex (inside the disk) or a crossing point.
        Vec2 a = p, b = q;
        if (p_in && q_in) {
        } else if (p_in) {
            // Rounding may miss the circle or put the crossing past an end: p or q is then on the circle.
            b = !hit.meets || hit.t1 <= 0.0 ? p : hit.t1 >= 1.0 ? q : hit.second;
            exit = true;
        } else if (q_in) {
            a = !hit.meets || hit.t0 >= 1.0 ? q : hit.t0 <= 0.0 ? p : hit.first;
            entry = true;
        } else {
            // Both ends outside: a chord, unless the line meets the circle beyond the segment. A vertex on
            // the circle up to rounding can put one root just past 0 or 1: clamp rather than drop the chord.
            // Both roots past the ends would put the whole segment inside, against both classifications:
            // only the garbage direction of a near-zero-length edge does that, and it is no chord.
            if (!hit.meets || !(hit.t0 < 1.0 && hit.t1 > 0.0 && hit.t0 < hit.t1)) continue;
            if (hit.t0 <= 0.0 && hit.t1 >= 1.0) continue;
            a = hit.t0 > 0.0 ? hit.first : p;
            b = hit.t1 < 1.0 ? hit.second : q;
            entry = exit = true;
        }
        if (entry) crossings.push_back({a, true, std::atan2(a.y, a.x)});
        if (exit) crossings.push_back({b, false, std::atan2(b.y, b.x)});
        segments.push_back({k, a, b, exit});
    }

    if (crossings.empty()) {
        // No edge meets the circle: the disk lies inside the polygon, or they are disjoint.
        if (contains_origin(u)) {
            add_sector(m, radius, two_pi, arc_turn(0.0, two_pi));
            out.arc_length = two_pi * radius;
            out.boundary.push_back({centre + Vec2{radius, 0.0}, arc_piece});
        }
        m.first_moment += m.area * centre;
        out.moments = m;
        return;
    }

    // The crossings appear on the circle in the same counter-clockwise order as along the boundary, so
    // the gaps between consecutive crossings wind exactly once (G6). Rounding can turn a gap of ~0 (a
    // vertex on the circle) into ~2π; the winding count finds and corrects it.
    const std::size_t c = crossings.size();
    thread_local std::vector<double> gap;
    gap.assign(c, 0.0);
    double total = 0.0;
    for (std::size_t k = 0; k < c; ++k) {
        double g = crossings[(k + 1) % c].angle - crossings[k].angle;
        while (g < 0.0) g += two_pi;
        while (g >= two_pi) g -= two_pi;
        gap[k] = g;
        total += g;
    }
    const long windings = std::lround(total / two_pi);
    if (windings > 1) {
        std::vector<std::size_t> order(c);
        for (std::size_t k = 0; k < c; ++k) order[k] = k;
        std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return gap[a] > gap[b]; });
        for (long w = 0; w < windings - 1; ++w) gap[order[static_cast<std::size_t>(w)]] -= two_pi;
    } else if (windings == 0) {
        // Every crossing coincides (a tangent chord): the arc is the whole circle or nothing.
        for (std::size_t k = 0; k < c; ++k)
            if (!crossings[k].entry) gap[k] = contains_origin(u) ? two_pi : 0.0;
    }

    std::size_t next_crossing = 0;
    for (const Segment& s : segments) {
        add_triangle(m, s.a, s.b);
        out.edge_length[s.edge] = norm(s.b - s.a);
        out.edge_midpoint[s.edge] = 0.5 * (s.a + s.b) + centre;
        out.boundary.push_back({s.a + centre, static_cast<int>(s.edge)});
        // Crossings were recorded per segment in order (entry then exit); find this segment's exit.
        while (next_crossing < c && crossings[next_crossing].entry) ++next_crossing;
        if (s.ends_in_exit && next_crossing < c) {
            const double span = std::max(gap[next_crossing], 0.0);
            const Vec2 turn = arc_turn(crossings[next_crossing].angle, span);
            add_sector(m, radius, span, turn);
            out.arc_length += radius * span;
            // ∫ n ds = r ∫ (cos θ, sin θ) dθ over the arc (G8)
            out.arc_normal += radius * turn;
            // An arc of zero span (a vertex on the circle) is no piece of the boundary.
            if (span > 0.0) out.boundary.push_back({s.b + centre, arc_piece});
            ++next_crossing;
        }
    }
    m.first_moment += m.area * centre;
    out.moments = m;
    if (!(out.moments.area > 0.0)) {
        out.moments = Moments{};
        out.boundary.clear();
    }
    return;
}

double inside_side_distance(std::span<const Vec2> polygon, std::size_t k, Vec2 p) {
    const Vec2 a = polygon[k];
    const Vec2 e = polygon[(k + 1) % polygon.size()] - a;
    return cross(e, p - a) / norm(e);
}

double convex_polygon_depth(std::span<const Vec2> polygon, Vec2 p) {
    double depth = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < polygon.size(); ++k) depth = std::min(depth, inside_side_distance(polygon, k, p));
    return depth;
}

Box bounds_of(std::span<const Vec2> points) {
    Box b{points.front(), points.front()};
    for (const Vec2 v : points) {
        b.min = {std::min(b.min.x, v.x), std::min(b.min.y, v.y)};
        b.max = {std::max(b.max.x, v.x), std::max(b.max.y, v.y)};
    }
    return b;
}

double Shape::area() const {
    switch (kind) {
        case Kind::disk: return std::numbers::pi * radius * radius;
        case Kind::rectangle: return rectangle.area();
        case Kind::polygon: return vertices.size() < 3 ? 0.0 : polygon_area(vertices);
    }
    return 0.0;
}

bool Shape::contains(Vec2 p) const {
    switch (kind) {
        case Kind::disk: return squared_norm(p - centre) <= radius * radius;
        case Kind::rectangle: return rectangle.contains(p);
        case Kind::polygon: return vertices.size() >= 3 && convex_polygon_depth(vertices, p) >= 0.0;
    }
    return false;
}

Box Shape::bounds() const {
    if (kind == Kind::rectangle) return rectangle;
    if (kind == Kind::polygon) return vertices.empty() ? Box{centre, centre} : bounds_of(vertices);
    return Box{centre - Vec2{radius, radius}, centre + Vec2{radius, radius}};
}

bool operator==(const Shape& a, const Shape& b) {
    if (a.kind != b.kind) return false;
    switch (a.kind) {
        case Shape::Kind::disk: return a.centre == b.centre && a.radius == b.radius;
        case Shape::Kind::rectangle: return a.rectangle == b.rectangle;
        case Shape::Kind::polygon: return a.vertices == b.vertices;
    }
    return false;
}

void keep_inside(const Shape& shape, Vec2& p) {
    if (shape.contains(p)) return;
    if (shape.kind == Shape::Kind::rectangle) {
        const Box& r = shape.rectangle;
        p = {std::clamp(p.x, r.min.x, r.max.x), std::clamp(p.y, r.min.y, r.max.y)};
        return;
    }
    if (shape.kind == Shape::Kind::polygon) {
        // The nearest point of the boundary, moved a rounding error towards the centroid (inside).
        const std::vector<Vec2>& v = shape.vertices;
        if (v.size() < 3) return;
        Vec2 nearest = v[0];
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < v.size(); ++k) {
            const Vec2 a = v[k];
            const Vec2 d = v[(k + 1) % v.size()] - a;
            const double t = std::clamp(dot(p - a, d) / dot(d, d), 0.0, 1.0);
            const Vec2 q = a + t * d;
            if (squared_norm(p - q) < best) best = squared_norm(p - q), nearest = q;
        }
        const Vec2 centre = polygon_centroid(v);
        p = nearest + 1e-12 * (centre - nearest);
        return;
    }
    const Vec2 offset = p - shape.centre;
    p = shape.centre + (shape.radius * (1.0 - 1e-12) / norm(offset)) * offset;
}

}  // namespace otfluid
