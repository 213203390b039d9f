// Obstacles (otfluid/obstacles.hpp): their checks, the segment clipping the power diagrams trim shared
// edges with, and the wall rule. docs/math.md, "Obstacles".
#include "otfluid/obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid {
namespace {

bool finite(Vec2 p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "(" + std::string temporaries.
std::string point_text(Vec2 p) {
    std::string text = "(";
    text += number_text(p.x);
    text += ", ";
    text += number_text(p.y);
    text += ")";
    return text;
}

Vec2 inward_normal(std::span<const Vec2> polygon, std::size_t k) {
    const Vec2 e = polygon[(k + 1) % polygon.size()] - polygon[k];
    return Vec2{-e.y, e.x} / norm(e);
}

// The distance from p to the segment a–b.
double segment_distance(Vec2 p, Vec2 a, Vec2 b) {
    const Vec2 d = b - a;
    const double t = std::clamp(dot(p - a, d) / dot(d, d), 0.0, 1.0);
    return norm(p - (a + t * d));
}

// The overlap of two convex polygons along the separating axes of both (the smallest of the interval
// overlaps along every side normal): negative when a side separates them.
double polygon_overlap(std::span<const Vec2> p, std::span<const Vec2> q) {
    double depth = std::numeric_limits<double>::infinity();
    for (const std::span<const Vec2> side_of : {p, q})
        for (std::size_t k = 0; k < side_of.size(); ++k) {
            const Vec2 n = inward_normal(side_of, k);
            double p_lo = std::numeric_limits<double>::infinity(), p_hi = -p_lo, q_lo = p_lo, q_hi = -p_lo;
            for (const Vec2 v : p) p_lo = std::min(p_lo, dot(v, n)), p_hi = std::max(p_hi, dot(v, n));
            for (const Vec2 v : q) q_lo = std::min(q_lo, dot(v, n)), q_hi = std::max(q_hi, dot(v, n));
            depth = std::min(depth, std::min(p_hi, q_hi) - std::max(p_lo, q_lo));
        }
    return depth;
}

// Whether side k of the polygon lies on the box boundary: no fluid can reach the obstacle through it.
bool side_on_box(std::span<const Vec2> polygon, std::size_t k, const Box& box) {
    const Vec2 a = polygon[k];
    const Vec2 b = polygon[(k + 1) % polygon.size()];
    const double t = 1e-12 * std::max(box.width(), box.height());
    const auto on = [&](double u, double v, double wall) { return std::abs(u - wall) <= t && std::abs(v - wall) <= t; };
    return on(a.x, b.x, box.min.x) || on(a.x, b.x, box.max.x) || on(a.y, b.y, box.min.y) || on(a.y, b.y, box.max.y);
}

}  // namespace

Obstacle Obstacle::polygon(std::vector<Vec2> vertices) {
    Obstacle o;
    o.kind = Kind::polygon;
    o.vertices = std::move(vertices);
    return o;
}

Obstacle Obstacle::rectangle(const Box& box) {
    return polygon({box.min, {box.max.x, box.min.y}, box.max, {box.min.x, box.max.y}});
}

Obstacle Obstacle::disk(Vec2 centre, double radius) {
    Obstacle o;
    o.kind = Kind::disk;
    o.centre = centre;
    o.radius = radius;
    return o;
}

double Obstacle::area() const {
    return kind == Kind::disk ? std::numbers::pi * radius * radius : polygon_area(vertices);
}

Box Obstacle::bounds() const {
    if (kind == Kind::disk) return Box{centre - Vec2{radius, radius}, centre + Vec2{radius, radius}};
    return bounds_of(vertices);
}

bool Obstacle::contains(Vec2 p, double tolerance) const {
    if (kind == Kind::disk) return radius - norm(p - centre) > tolerance;
    return convex_polygon_depth(vertices, p) > tolerance;
}

double domain_area(const Box& box, std::span<const Obstacle> obstacles) {
    double area = box.area();
    for (const Obstacle& o : obstacles) area -= o.area();
    return area;
}

std::string obstacle_violation(const Obstacle& o, const Box& box, double tolerance) {
    if (o.kind == Obstacle::Kind::disk) {
        if (!finite(o.centre) || !std::isfinite(o.radius)) return "its centre and radius must be finite";
        if (!(o.radius > 0.0)) return "its radius " + number_text(o.radius) + " must be positive";
    } else {
        const std::size_t n = o.vertices.size();
        if (n < 3) return "a polygon needs at least 3 vertices, it has " + std::to_string(n);
        for (const Vec2 v : o.vertices)
            if (!finite(v)) return "its vertex " + point_text(v) + " is not finite";
        for (std::size_t k = 0; k < n; ++k) {
            const Vec2 e = o.vertices[(k + 1) % n] - o.vertices[k];
            const Vec2 f = o.vertices[(k + 2) % n] - o.vertices[(k + 1) % n];
            if (!(cross(e, f) > 0.0))
                return "it is not a convex counter-clockwise polygon (at vertex " +
                       point_text(o.vertices[(k + 1) % n]) + ")";
        }
    }
    if (!(o.area() > 0.0) || !std::isfinite(o.area())) return "its area " + number_text(o.area()) + " is not positive and finite";
    const Box b = o.bounds();
    if (b.min.x < box.min.x - tolerance || b.min.y < box.min.y - tolerance || b.max.x > box.max.x + tolerance ||
        b.max.y > box.max.y + tolerance)
        return "it reaches out of the box " + point_text(box.min) + "–" + point_text(box.max);
    return {};
}

bool obstacles_overlap(const Obstacle& a, const Obstacle& b, double tolerance) {
    using Kind = Obstacle::Kind;
    if (a.kind == Kind::disk && b.kind == Kind::disk) return a.radius + b.radius - norm(a.centre - b.centre) > tolerance;
    if (a.kind == Kind::polygon && b.kind == Kind::polygon) return polygon_overlap(a.vertices, b.vertices) > tolerance;
    const Obstacle& disk = a.kind == Kind::disk ? a : b;
    const Obstacle& polygon = a.kind == Kind::disk ? b : a;
    if (convex_polygon_depth(polygon.vertices, disk.centre) >= 0.0) return true;
    double distance = std::numeric_limits<double>::infinity();
    const std::size_t n = polygon.vertices.size();
    for (std::size_t k = 0; k < n; ++k)
        distance = std::min(distance, segment_distance(disk.centre, polygon.vertices[k], polygon.vertices[(k + 1) % n]));
    return disk.radius - distance > tolerance;
}

void validate_obstacles(std::span<const Obstacle> obstacles, const Box& box, bool free_surface) {
    const double tolerance = 1e-12 * std::max(box.width(), box.height());
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
        if (const std::string why = obstacle_violation(obstacles[k], box, tolerance); !why.empty())
            throw Error("obstacle " + std::to_string(k) + ": " + why);
        if (free_surface && obstacles[k].kind == Obstacle::Kind::disk)
            throw Error("obstacle " + std::to_string(k) +
                        ": disk obstacles need a fluid that fills the domain (no free surface); with air, use a "
                        "polygon obstacle");
        for (std::size_t j = 0; j < k; ++j)
            if (obstacles_overlap(obstacles[j], obstacles[k], tolerance))
                throw Error("obstacle " + std::to_string(k) + " overlaps obstacle " + std::to_string(j));
    }
    if (!(domain_area(box, obstacles) > 0.0)) throw Error("obstacles: they leave no area of the box to the fluid");
}

SegmentPart segment_inside(const Obstacle& o, Vec2 a, Vec2 b) {
    const Vec2 d = b - a;
    if (o.kind == Obstacle::Kind::disk) {
        // As geometry.cpp's line_circle: from the foot of the perpendicular, which stays accurate for a
        // short segment far from the centre.
        const double len2 = dot(d, d);
        if (!(len2 > 0.0)) return {};
        const Vec2 p = a - o.centre;
        const double off_line = cross(d, p);
        const double disc = len2 * o.radius * o.radius - off_line * off_line;
        if (!(disc > 0.0)) return {};
        const double half = std::sqrt(disc) / len2;
        const double foot = -dot(p, d) / len2;
        return {std::max(foot - half, 0.0), std::min(foot + half, 1.0)};
    }
    // Cyrus–Beck: inside every side, each an affine condition in t. Closed: a segment along a side (a box
    // wall under a block) counts as inside, as the clipping of cells by the obstacle keeps it.
    SegmentPart part{0.0, 1.0};
    const std::size_t n = o.vertices.size();
    for (std::size_t k = 0; k < n && part.t0 < part.t1; ++k) {
        const double fa = inside_side_distance(o.vertices, k, a);
        const double fb = inside_side_distance(o.vertices, k, b);
        if (fa < 0.0 && fb < 0.0) return {};
        if (fa < 0.0) part.t0 = std::max(part.t0, fa / (fa - fb));
        else if (fb < 0.0) part.t1 = std::min(part.t1, fa / (fa - fb));
    }
    return part;
}

Vec2 pressure_on_piece(Vec2 a, Vec2 b, Vec2 site, double pressure_weight) {
    const Vec2 p = a - site;
    const Vec2 q = b - site;
    const Vec2 e = b - a;
    const double mean_square = (dot(p, p) + dot(p, q) + dot(q, q)) / 3.0;
    return (0.5 * (pressure_weight - mean_square)) * Vec2{e.y, -e.x};
}

bool keep_out_of_obstacles(std::span<const Obstacle> obstacles, const Box& box, double restitution, Vec2& p, Vec2& v) {
    for (const Obstacle& o : obstacles) {
        if (!o.contains(p)) continue;
        Vec2 n;          // the outward normal of the side it is mirrored across
        double depth;    // how far inside that side it is
        if (o.kind == Obstacle::Kind::disk) {
            const Vec2 u = p - o.centre;
            const double r = norm(u);
            n = r > 0.0 ? u / r : Vec2{0.0, 1.0};
            depth = o.radius - r;
        } else {
            depth = std::numeric_limits<double>::infinity();
            for (std::size_t k = 0; k < o.vertices.size(); ++k) {
                if (side_on_box(o.vertices, k, box)) continue;
                const double d = inside_side_distance(o.vertices, k, p);
                if (d < depth) {
                    depth = d;
                    n = -inward_normal(o.vertices, k);
                }
            }
            if (!std::isfinite(depth)) return false;   // every side on the box: the obstacle fills it
        }
        p += (2.0 * depth) * n;
        v -= ((1.0 + restitution) * dot(v, n)) * n;
    }
    if (!box.contains(p)) return false;
    return std::none_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) { return o.contains(p); });
}

}  // namespace otfluid
