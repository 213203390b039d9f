// Closed-form integrals of convex polygons and of (convex polygon) ∩ (disk). docs/math.md, "Geometry".
// Everything is integrated as a fan of signed pieces about a reference point o: a straight edge p→q
// contributes the triangle (o, p, q) (G1)-(G3), an arc the circular sector it subtends (G5).
#include "otfluid/geometry.hpp"

#include <algorithm>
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

// Adds the sector of the circle of radius r about 0 from angle a to angle a + span (G5).
void add_sector(Moments& m, double r, double a, double span) {
    const double b = a + span;
    m.area += 0.5 * r * r * span;
    m.first_moment += (r * r * r / 3.0) * Vec2{std::sin(b) - std::sin(a), std::cos(a) - std::cos(b)};
    m.second_moment += 0.25 * r * r * r * r * span;
}

bool contains_origin(std::span<const Vec2> relative) {
    const std::size_t n = relative.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 p = relative[k];
        const Vec2 q = relative[(k + 1) % n];
        if (cross(q - p, -p) < 0.0) return false;
    }
    return true;
}

// Where the infinite line p + t (q − p) meets the circle |x| = r: t0 ≤ t1, or false when it misses.
// The roots use the cancellation-free form of the quadratic formula.
bool line_circle(Vec2 p, Vec2 q, double r, double& t0, double& t1) {
    const Vec2 d = q - p;
    const double a = dot(d, d);
    if (a <= 0.0) return false;
    const double b = dot(p, d);
    const double c = dot(p, p) - r * r;
    const double disc = b * b - a * c;
    if (disc < 0.0) return false;
    const double root = std::sqrt(disc);
    const double qq = b >= 0.0 ? -(b + root) : -(b - root);
    if (qq == 0.0) {
        t0 = t1 = 0.0;
        return true;
    }
    const double r1 = qq / a;
    const double r2 = c / qq;
    t0 = std::min(r1, r2);
    t1 = std::max(r1, r2);
    return true;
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
    const std::size_t n = polygon.size();
    out.edge_length.assign(n, 0.0);
    if (n < 3 || !(radius > 0.0)) return out;

    std::vector<Vec2> u(n);
    std::vector<char> inside(n);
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
            out.boundary.push_back({polygon[k], static_cast<int>(k)});
        }
        m.first_moment += m.area * centre;
        out.moments = m;
        return out;
    }

    // Each edge's part inside the disk, [t_in, t_out] along it, and whether it enters / leaves there (G4).
    // Classifying vertices once keeps entries and exits alternating even when a vertex lies on the circle.
    struct Crossing {
        Vec2 point;
        bool entry;
        double angle;
    };
    std::vector<Crossing> crossings;
    struct Segment {
        std::size_t edge;
        Vec2 a, b;
        bool ends_in_exit;
    };
    std::vector<Segment> segments;
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 p = u[k];
        const Vec2 q = u[(k + 1) % n];
        const bool p_in = inside[k];
        const bool q_in = inside[(k + 1) % n];
        double t_in = 0.0, t_out = 1.0;
        bool entry = false, exit = false;
        double t0 = 0.0, t1 = 1.0;
        const bool meets = line_circle(p, q, radius, t0, t1);
        if (p_in && q_in) {
        } else if (p_in) {
            t_out = meets ? std::clamp(t1, 0.0, 1.0) : 0.0;
            exit = true;
        } else if (q_in) {
            t_in = meets ? std::clamp(t0, 0.0, 1.0) : 1.0;
            entry = true;
        } else {
            if (!meets || !(t0 > 0.0 && t1 < 1.0 && t0 < t1)) continue;
            t_in = t0;
            t_out = t1;
            entry = exit = true;
        }
        const Vec2 a = p + t_in * (q - p);
        const Vec2 b = p + t_out * (q - p);
        if (entry) crossings.push_back({a, true, std::atan2(a.y, a.x)});
        if (exit) crossings.push_back({b, false, std::atan2(b.y, b.x)});
        segments.push_back({k, a, b, exit});
    }

    if (crossings.empty()) {
        // No edge meets the circle: the disk lies inside the polygon, or they are disjoint.
        if (contains_origin(u)) {
            add_sector(m, radius, 0.0, two_pi);
            out.arc_length = two_pi * radius;
            out.boundary.push_back({centre + Vec2{radius, 0.0}, arc_piece});
        }
        m.first_moment += m.area * centre;
        out.moments = m;
        return out;
    }

    // The crossings appear on the circle in the same counter-clockwise order as along the boundary, so
    // the gaps between consecutive crossings wind exactly once (G6). Rounding can turn a gap of ~0 (a
    // vertex on the circle) into ~2π; the winding count finds and corrects it.
    const std::size_t c = crossings.size();
    std::vector<double> gap(c);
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
        out.boundary.push_back({s.a + centre, static_cast<int>(s.edge)});
        // Crossings were recorded per segment in order (entry then exit); find this segment's exit.
        while (next_crossing < c && crossings[next_crossing].entry) ++next_crossing;
        if (s.ends_in_exit && next_crossing < c) {
            const double span = std::max(gap[next_crossing], 0.0);
            add_sector(m, radius, crossings[next_crossing].angle, span);
            out.arc_length += radius * span;
            out.boundary.push_back({s.b + centre, arc_piece});
            ++next_crossing;
        }
    }
    m.first_moment += m.area * centre;
    out.moments = m;
    if (!(out.moments.area > 0.0)) {
        out.moments = Moments{};
        out.boundary.clear();
    }
    return out;
}

}  // namespace otfluid
