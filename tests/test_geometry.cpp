// Geometry layer: polygon moments against closed forms, and (convex polygon) ∩ (disk) against independent
// numerical quadrature. The quadrature never uses the library's fan-of-triangles-and-sectors idea:
//   - area, first moment and second moment: horizontal slabs. On each line y the region is one interval
//     [a, b] (polygon interval ∩ disk chord), integrated in x exactly; the integral in y uses the midpoint
//     rule in the angle φ with y = c_y − r cos φ, which removes the square-root singularity of the chord
//     width at the top and bottom of the circle (error O(h²) instead of O(h^1.5)).
//   - arc length: the fraction of M equally spaced points of the circle inside the polygon, × 2πr. Each arc
//     inside the polygon is one interval of angles, so the error is at most (number of arcs) · 2πr / M.
//   - edge length: the fraction of M equally spaced points of the edge inside the disk, × the edge length;
//     the part inside is one interval, so the error is at most the edge length / M. The part's midpoint is
//     the mean of those points, and the arcs' ∫ n ds the sum of the circle's sample directions inside.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/geometry.hpp"
#include "support.hpp"

using otfluid::DiskIntersection;
using otfluid::Moments;
using otfluid::Vec2;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double pi = std::numbers::pi;

using otfluid::test::Random;

// Counter-clockwise convex hull (Andrew's monotone chain), collinear points dropped.
std::vector<Vec2> convex_hull(std::vector<Vec2> points) {
    std::sort(points.begin(), points.end(), [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    std::vector<Vec2> hull(2 * points.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        while (k >= 2 && otfluid::cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0.0) --k;
        hull[k++] = points[i];
    }
    for (std::size_t i = points.size() - 1, lower = k + 1; i > 0; --i) {
        while (k >= lower && otfluid::cross(hull[k - 1] - hull[k - 2], points[i - 1] - hull[k - 2]) <= 0.0) --k;
        hull[k++] = points[i - 1];
    }
    hull.resize(k - 1);
    return hull;
}

std::vector<Vec2> random_convex_polygon(Random& random) {
    std::vector<Vec2> hull;
    while (hull.size() < 3) {
        const int count = 3 + static_cast<int>(random.uniform(0.0, 12.0));
        std::vector<Vec2> points;
        for (int k = 0; k < count; ++k) points.push_back({random.uniform(0.0, 1.0), random.uniform(0.0, 1.0)});
        hull = convex_hull(points);
    }
    return hull;
}

bool in_polygon(std::span<const Vec2> polygon, Vec2 x) {
    for (std::size_t k = 0; k < polygon.size(); ++k) {
        const Vec2 p = polygon[k];
        const Vec2 q = polygon[(k + 1) % polygon.size()];
        if (otfluid::cross(q - p, x - p) < 0.0) return false;
    }
    return true;
}

// The case, to the last bit, for a failure message that is a reproducer.
std::string describe(std::span<const Vec2> polygon, Vec2 c, double r) {
    std::ostringstream text;
    text.precision(17);
    text << "centre {" << c.x << ", " << c.y << "}, radius " << r << ", polygon {";
    for (Vec2 p : polygon) text << "{" << p.x << ", " << p.y << "}, ";
    text << "}";
    return text.str();
}

struct Quadrature {
    double area = 0.0;
    Vec2 first_moment;
    double second_moment = 0.0;  // about the disk's centre
};

// Slab quadrature of (polygon ∩ disk), see the file comment. `lines` midpoints in φ.
Quadrature quadrature(std::span<const Vec2> polygon, Vec2 c, double r, int lines = 200000) {
    Quadrature q;
    if (!(r > 0.0)) return q;
    double ymin = polygon[0].y, ymax = polygon[0].y;
    for (Vec2 p : polygon) {
        ymin = std::min(ymin, p.y);
        ymax = std::max(ymax, p.y);
    }
    const double lo = std::max(ymin, c.y - r), hi = std::min(ymax, c.y + r);
    if (!(hi > lo)) return q;
    const double phi_lo = std::acos(std::clamp((c.y - lo) / r, -1.0, 1.0));
    const double phi_hi = std::acos(std::clamp((c.y - hi) / r, -1.0, 1.0));
    const double dphi = (phi_hi - phi_lo) / lines;
    for (int k = 0; k < lines; ++k) {
        const double phi = phi_lo + (k + 0.5) * dphi;
        const double y = c.y - r * std::cos(phi);
        const double dy = r * std::sin(phi) * dphi;
        double xl = INFINITY, xr = -INFINITY;
        for (std::size_t e = 0; e < polygon.size(); ++e) {
            const Vec2 p = polygon[e];
            const Vec2 s = polygon[(e + 1) % polygon.size()];
            if ((p.y - y) * (s.y - y) > 0.0 || p.y == s.y) continue;
            const double x = p.x + (y - p.y) * (s.x - p.x) / (s.y - p.y);
            xl = std::min(xl, x);
            xr = std::max(xr, x);
        }
        const double half = r * std::sin(phi);  // half chord: sqrt(r² − (y − c_y)²)
        const double a = std::max(xl, c.x - half), b = std::min(xr, c.x + half);
        if (!(b > a)) continue;
        const double u = y - c.y, ua = a - c.x, ub = b - c.x;
        q.area += (b - a) * dy;
        q.first_moment += Vec2{0.5 * (b * b - a * a), y * (b - a)} * dy;
        q.second_moment += ((ub * ub * ub - ua * ua * ua) / 3.0 + u * u * (b - a)) * dy;
    }
    return q;
}

// Arc length by sampling the circle at M equally spaced angles; `bound` receives the sampling error bound.
double sampled_arc_length(std::span<const Vec2> polygon, Vec2 c, double r, double& bound) {
    constexpr int samples = 200000;
    static const std::vector<Vec2> circle = [] {
        std::vector<Vec2> points(samples);
        for (int k = 0; k < samples; ++k) {
            const double t = 2.0 * pi * (k + 0.5) / samples;
            points[static_cast<std::size_t>(k)] = {std::cos(t), std::sin(t)};
        }
        return points;
    }();
    int inside = 0;
    for (Vec2 u : circle)
        if (in_polygon(polygon, c + r * u)) ++inside;
    bound = static_cast<double>(polygon.size()) * 2.0 * pi * r / samples;
    return 2.0 * pi * r * inside / samples;
}

// ∫ n ds over the arcs (the outward normal of the circle where it lies in the polygon), sampled as the arc
// length is; `bound` receives the error bound per component.
Vec2 sampled_arc_normal(std::span<const Vec2> polygon, Vec2 c, double r, double& bound) {
    constexpr int samples = 200000;
    Vec2 sum;
    for (int k = 0; k < samples; ++k) {
        const double t = 2.0 * pi * (k + 0.5) / samples;
        const Vec2 u{std::cos(t), std::sin(t)};
        if (in_polygon(polygon, c + r * u)) sum += u;
    }
    bound = 2.0 * static_cast<double>(polygon.size()) * 2.0 * pi * r / samples;
    return (2.0 * pi * r / samples) * sum;
}

// The midpoint of the part of edge k inside the disk, as the mean of the edge's sample points inside it.
Vec2 sampled_edge_midpoint(std::span<const Vec2> polygon, std::size_t k, Vec2 c, double r, double& bound,
                           int samples = 100000) {
    const Vec2 p = polygon[k];
    const Vec2 q = polygon[(k + 1) % polygon.size()];
    Vec2 sum;
    int inside = 0;
    for (int s = 0; s < samples; ++s) {
        const Vec2 x = p + ((s + 0.5) / samples) * (q - p);
        if (otfluid::squared_norm(x - c) <= r * r) sum += x, ++inside;
    }
    bound = otfluid::norm(q - p) / samples;
    return inside > 0 ? sum / inside : Vec2{};
}

// Length of edge k inside the (closed) disk by sampling the edge; `bound` receives the error bound.
double sampled_edge_length(std::span<const Vec2> polygon, std::size_t k, Vec2 c, double r, double& bound,
                           int samples = 100000) {
    const Vec2 p = polygon[k];
    const Vec2 q = polygon[(k + 1) % polygon.size()];
    const double length = otfluid::norm(q - p);
    int inside = 0;
    for (int s = 0; s < samples; ++s)
        if (otfluid::squared_norm(p + ((s + 0.5) / samples) * (q - p) - c) <= r * r) ++inside;
    bound = length / samples;
    return length * inside / samples;
}

// The ccw angle from direction a to direction b about the origin, in (0, 2π].
double ccw_angle(Vec2 a, Vec2 b) {
    double t = std::atan2(otfluid::cross(a, b), otfluid::dot(a, b));
    if (t <= 0.0) t += 2.0 * pi;
    return t;
}

// The boundary pieces close into one counter-clockwise convex loop that encloses exactly the reported
// area and whose arcs and straight pieces add up to the reported lengths. `scale` is the size of the problem;
// the piece starts are absolute coordinates, so they also carry rounding relative to |c|.
void check_boundary_loop(const DiskIntersection& d, std::span<const Vec2> polygon, Vec2 c, double r, double scale) {
    const double tol = 1e-12 * scale + 1e-15 * (std::abs(c.x) + std::abs(c.y) + r);
    const std::size_t n = d.boundary.size();
    if (!(d.moments.area > 0.0)) {
        CHECK(n == 0);
        return;
    }
    REQUIRE(n > 0);
    double loop_area = 0.0, arc = 0.0, straight = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        const otfluid::BoundaryPiece& piece = d.boundary[k];
        const Vec2 a = piece.start, b = d.boundary[(k + 1) % n].start;
        INFO("piece " << k << " of " << n << ", edge " << piece.edge);
        if (piece.edge == otfluid::arc_piece) {
            CHECK_THAT(otfluid::norm(a - c), WithinAbs(r, tol));
            CHECK_THAT(otfluid::norm(b - c), WithinAbs(r, tol));
            const double span = n == 1 ? 2.0 * pi : ccw_angle(a - c, b - c);
            loop_area += 0.5 * r * r * span;
            arc += r * span;
        } else {
            REQUIRE(piece.edge >= 0);
            REQUIRE(static_cast<std::size_t>(piece.edge) < polygon.size());
            const Vec2 p = polygon[static_cast<std::size_t>(piece.edge)];
            const Vec2 q = polygon[(static_cast<std::size_t>(piece.edge) + 1) % polygon.size()];
            const Vec2 dir = (q - p) / otfluid::norm(q - p);
            // Both ends on the edge's segment, inside the disk, in the edge's direction.
            for (Vec2 x : {a, b}) {
                CHECK_THAT(otfluid::cross(dir, x - p), WithinAbs(0.0, tol));
                CHECK(otfluid::dot(x - p, dir) >= -tol);
                CHECK(otfluid::dot(x - q, dir) <= tol);
                CHECK(otfluid::norm(x - c) <= r + tol);
            }
            CHECK(otfluid::dot(b - a, dir) >= -tol);
            loop_area += 0.5 * otfluid::cross(a - c, b - c);
            straight += otfluid::norm(b - a);
            // Convex and counter-clockwise: every piece start lies on the left of this edge's line.
            for (const otfluid::BoundaryPiece& other : d.boundary) CHECK(otfluid::cross(dir, other.start - p) >= -tol);
        }
    }
    double edge_total = 0.0;
    for (double e : d.edge_length) edge_total += e;
    CHECK_THAT(loop_area, WithinAbs(d.moments.area, 10.0 * tol * scale));
    CHECK_THAT(arc, WithinAbs(d.arc_length, tol));
    CHECK_THAT(straight, WithinAbs(edge_total, tol));
}

// Everything intersect_polygon_disk reports, against the quadratures. Tolerances: the slab quadrature with
// 2·10⁵ lines is accurate to 5e-11·scale^k (measured worst case here); 1e-9 leaves a factor 20.
void check_against_quadrature(std::span<const Vec2> polygon, Vec2 c, double r, double scale = 1.0) {
    INFO(describe(polygon, c, r));
    const DiskIntersection d = otfluid::intersect_polygon_disk(polygon, c, r);
    const Quadrature q = quadrature(polygon, c, r);
    const double s2 = scale * scale;
    CHECK_THAT(d.moments.area, WithinAbs(q.area, 1e-9 * s2));
    CHECK_THAT(d.moments.first_moment.x, WithinAbs(q.first_moment.x, 1e-9 * s2 * scale));
    CHECK_THAT(d.moments.first_moment.y, WithinAbs(q.first_moment.y, 1e-9 * s2 * scale));
    CHECK_THAT(d.moments.second_moment, WithinAbs(q.second_moment, 1e-9 * s2 * s2));
    double bound = 0.0;
    const double arc = sampled_arc_length(polygon, c, r, bound);
    CHECK_THAT(d.arc_length, WithinAbs(arc, bound + 1e-12 * scale));
    REQUIRE(d.edge_length.size() == polygon.size());
    for (std::size_t k = 0; k < polygon.size(); ++k) {
        INFO("edge " << k);
        const double length = sampled_edge_length(polygon, k, c, r, bound);
        CHECK_THAT(d.edge_length[k], WithinAbs(length, bound + 1e-12 * scale));
        if (length > 10.0 * bound) {
            const Vec2 midpoint = sampled_edge_midpoint(polygon, k, c, r, bound);
            CHECK_THAT(d.edge_midpoint[k].x, WithinAbs(midpoint.x, bound + 1e-12 * scale));
            CHECK_THAT(d.edge_midpoint[k].y, WithinAbs(midpoint.y, bound + 1e-12 * scale));
        }
    }
    const Vec2 normal = sampled_arc_normal(polygon, c, r, bound);
    CHECK_THAT(d.arc_normal.x, WithinAbs(normal.x, bound + 1e-12 * scale));
    CHECK_THAT(d.arc_normal.y, WithinAbs(normal.y, bound + 1e-12 * scale));
    check_boundary_loop(d, polygon, c, r, scale);
}

const std::vector<Vec2> unit_square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};

}  // namespace

TEST_CASE("polygon_moments of the unit square and of triangles match closed forms", "[geometry]") {
    SECTION("unit square") {
        const Moments m = otfluid::polygon_moments(unit_square, {0.5, 0.5});
        CHECK_THAT(m.area, WithinAbs(1.0, 1e-15));
        CHECK_THAT(m.first_moment.x, WithinAbs(0.5, 1e-15));
        CHECK_THAT(m.first_moment.y, WithinAbs(0.5, 1e-15));
        CHECK_THAT(m.second_moment, WithinAbs(1.0 / 6.0, 1e-15));  // s⁴/6 about the centre
        CHECK_THAT(otfluid::polygon_area(unit_square), WithinAbs(1.0, 1e-15));
        const Vec2 g = otfluid::polygon_centroid(unit_square);
        CHECK_THAT(g.x, WithinAbs(0.5, 1e-15));
        CHECK_THAT(g.y, WithinAbs(0.5, 1e-15));
        // About an arbitrary point p: ∫(x − p_x)² + (y − p_y)² = ((1 − p_x)³ + p_x³ + (1 − p_y)³ + p_y³) / 3.
        const Vec2 p{-0.7, 2.3};
        const double expected = (std::pow(1 - p.x, 3) + std::pow(p.x, 3) + std::pow(1 - p.y, 3) + std::pow(p.y, 3)) / 3;
        CHECK_THAT(otfluid::polygon_moments(unit_square, p).second_moment, WithinAbs(expected, 1e-13));
    }
    SECTION("right triangle (0,0), (1,0), (0,1)") {
        const std::vector<Vec2> t{{0, 0}, {1, 0}, {0, 1}};
        const Moments m = otfluid::polygon_moments(t, {0, 0});
        CHECK_THAT(m.area, WithinAbs(0.5, 1e-15));
        CHECK_THAT(m.first_moment.x, WithinAbs(1.0 / 6.0, 1e-15));
        CHECK_THAT(m.first_moment.y, WithinAbs(1.0 / 6.0, 1e-15));
        CHECK_THAT(m.second_moment, WithinAbs(1.0 / 6.0, 1e-15));  // 2 ∫∫ x² = 2 ∫ x²(1 − x) dx
        CHECK_THAT(m.centroid().x, WithinAbs(1.0 / 3.0, 1e-15));
    }
    SECTION("general triangles: about the centroid A (a² + b² + c²) / 36, elsewhere the parallel-axis theorem") {
        Random random(11);
        for (int trial = 0; trial < 50; ++trial) {
            std::vector<Vec2> t{{random.uniform(-2, 2), random.uniform(-2, 2)},
                                {random.uniform(-2, 2), random.uniform(-2, 2)},
                                {random.uniform(-2, 2), random.uniform(-2, 2)}};
            if (otfluid::cross(t[1] - t[0], t[2] - t[0]) < 0.0) std::swap(t[1], t[2]);
            const double area = 0.5 * otfluid::cross(t[1] - t[0], t[2] - t[0]);
            if (area < 1e-3) continue;
            const Vec2 g = (t[0] + t[1] + t[2]) / 3.0;
            const double sides = otfluid::squared_norm(t[1] - t[0]) + otfluid::squared_norm(t[2] - t[1]) +
                                 otfluid::squared_norm(t[0] - t[2]);
            const Moments at_g = otfluid::polygon_moments(t, g);
            CHECK_THAT(at_g.area, WithinRel(area, 1e-13));
            CHECK_THAT(at_g.first_moment.x, WithinAbs(area * g.x, 1e-13));
            CHECK_THAT(at_g.first_moment.y, WithinAbs(area * g.y, 1e-13));
            CHECK_THAT(at_g.second_moment, WithinRel(area * sides / 36.0, 1e-12));
            const Vec2 p{random.uniform(-5, 5), random.uniform(-5, 5)};
            const double parallel = area * sides / 36.0 + area * otfluid::squared_norm(p - g);
            CHECK_THAT(otfluid::polygon_moments(t, p).second_moment, WithinRel(parallel, 1e-12));
        }
    }
    SECTION("random convex polygons: the second moment about any point obeys the parallel-axis theorem") {
        Random random(12);
        for (int trial = 0; trial < 50; ++trial) {
            const std::vector<Vec2> polygon = random_convex_polygon(random);
            const Moments m = otfluid::polygon_moments(polygon, {0, 0});
            const Vec2 g = m.centroid();
            const double about_g = otfluid::polygon_moments(polygon, g).second_moment;
            const Vec2 p{random.uniform(-3, 3), random.uniform(-3, 3)};
            const Moments at_p = otfluid::polygon_moments(polygon, p);
            CHECK_THAT(at_p.second_moment, WithinAbs(about_g + m.area * otfluid::squared_norm(p - g), 1e-13));
            CHECK_THAT(at_p.area, WithinAbs(m.area, 1e-14));
            CHECK_THAT(at_p.first_moment.x, WithinAbs(m.first_moment.x, 1e-14));
            CHECK_THAT(at_p.first_moment.y, WithinAbs(m.first_moment.y, 1e-14));
            CHECK_THAT(otfluid::polygon_area(polygon), WithinAbs(m.area, 1e-14));
            CHECK_THAT(otfluid::polygon_centroid(polygon).x, WithinAbs(g.x, 1e-14));
            CHECK_THAT(otfluid::polygon_centroid(polygon).y, WithinAbs(g.y, 1e-14));
        }
    }
    SECTION("fewer than three vertices: zero") {
        const std::vector<Vec2> segment{{0, 0}, {1, 1}};
        CHECK(otfluid::polygon_moments(segment, {0, 0}).area == 0.0);
        CHECK(otfluid::polygon_area({}) == 0.0);
    }
}

TEST_CASE("intersect_polygon_disk: a disk well inside the polygon is the whole disk", "[geometry]") {
    const Vec2 c{0.4, 0.55};
    const double r = 0.3;
    const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, c, r);
    CHECK_THAT(d.moments.area, WithinAbs(pi * r * r, 1e-15));
    CHECK_THAT(d.moments.first_moment.x, WithinAbs(pi * r * r * c.x, 1e-15));
    CHECK_THAT(d.moments.first_moment.y, WithinAbs(pi * r * r * c.y, 1e-15));
    CHECK_THAT(d.moments.second_moment, WithinAbs(pi * std::pow(r, 4) / 2.0, 1e-15));
    CHECK_THAT(d.arc_length, WithinAbs(2.0 * pi * r, 1e-15));
    for (double e : d.edge_length) CHECK(e == 0.0);
    REQUIRE(d.boundary.size() == 1);
    CHECK(d.boundary[0].edge == otfluid::arc_piece);
    check_against_quadrature(unit_square, c, r);
}

TEST_CASE("intersect_polygon_disk: a polygon inside the disk is the polygon", "[geometry]") {
    Random random(21);
    for (int trial = 0; trial < 10; ++trial) {
        const std::vector<Vec2> polygon = random_convex_polygon(random);
        const Vec2 c{random.uniform(0.3, 0.7), random.uniform(0.3, 0.7)};
        const double r = random.uniform(1.0, 3.0);  // ≥ the distance from c to any point of [0,1]²
        const DiskIntersection d = otfluid::intersect_polygon_disk(polygon, c, r);
        const Moments m = otfluid::polygon_moments(polygon, c);
        CHECK_THAT(d.moments.area, WithinAbs(m.area, 1e-15));
        CHECK_THAT(d.moments.first_moment.x, WithinAbs(m.first_moment.x, 1e-15));
        CHECK_THAT(d.moments.first_moment.y, WithinAbs(m.first_moment.y, 1e-15));
        CHECK_THAT(d.moments.second_moment, WithinAbs(m.second_moment, 1e-15));
        CHECK(d.arc_length == 0.0);
        for (std::size_t k = 0; k < polygon.size(); ++k)
            CHECK_THAT(d.edge_length[k], WithinAbs(otfluid::norm(polygon[(k + 1) % polygon.size()] - polygon[k]), 1e-15));
        check_boundary_loop(d, polygon, c, r, 1.0);
    }
}

TEST_CASE("intersect_polygon_disk: random convex polygons and random disks match quadrature", "[geometry]") {
    Random random(31);
    int partial = 0;
    for (int trial = 0; trial < 40; ++trial) {
        const std::vector<Vec2> polygon = random_convex_polygon(random);
        const Vec2 c{random.uniform(-0.2, 1.2), random.uniform(-0.2, 1.2)};
        const double r = random.uniform(0.05, 0.8);
        const DiskIntersection d = otfluid::intersect_polygon_disk(polygon, c, r);
        if (d.arc_length > 0.0 && d.moments.area < pi * r * r * (1 - 1e-9)) ++partial;
        check_against_quadrature(polygon, c, r);
    }
    CHECK(partial >= 20);  // the draw really exercises partial overlaps
}

TEST_CASE("intersect_polygon_disk: tangency to an edge from inside and from outside", "[geometry]") {
    SECTION("from inside: the whole disk") {
        const double r = 0.3;
        for (const Vec2 c : {Vec2{0.5, 0.3}, Vec2{0.3, 0.5}, Vec2{0.7, 0.5}, Vec2{0.5, 0.7}}) {
            const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, c, r);
            CHECK_THAT(d.moments.area, WithinAbs(pi * r * r, 1e-15));
            CHECK_THAT(d.moments.second_moment, WithinAbs(pi * std::pow(r, 4) / 2.0, 1e-15));
            CHECK_THAT(d.moments.centroid().x, WithinAbs(c.x, 1e-15));
            CHECK_THAT(d.moments.centroid().y, WithinAbs(c.y, 1e-15));
            // Tangency is ill-conditioned for lengths: a rounding error δ in the discriminant opens a chord
            // of length ~sqrt(δ), so the arc and the edge lengths are only good to ~1e-8 (areas to ~1e-24).
            CHECK_THAT(d.arc_length, WithinAbs(2.0 * pi * r, 1e-7));
            for (double e : d.edge_length) CHECK_THAT(e, WithinAbs(0.0, 1e-7));
            check_against_quadrature(unit_square, c, r);
        }
        // The inscribed disk touches all four edges.
        const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {0.5, 0.5}, 0.5);
        CHECK_THAT(d.moments.area, WithinAbs(pi / 4.0, 1e-15));
        CHECK_THAT(d.arc_length, WithinAbs(pi, 1e-7));
        check_against_quadrature(unit_square, {0.5, 0.5}, 0.5);
    }
    SECTION("from outside: empty") {
        const double r = 0.3;
        for (const Vec2 c : {Vec2{0.5, -0.3}, Vec2{-0.3, 0.5}, Vec2{1.3, 0.5}, Vec2{0.5, 1.3}}) {
            const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, c, r);
            CHECK_THAT(d.moments.area, WithinAbs(0.0, 1e-15));
            CHECK_THAT(d.arc_length, WithinAbs(0.0, 1e-7));
            for (double e : d.edge_length) CHECK_THAT(e, WithinAbs(0.0, 1e-7));
            check_against_quadrature(unit_square, c, r);
        }
    }
    SECTION("tangent to a slanted edge of a random polygon, both sides") {
        Random random(41);
        for (int trial = 0; trial < 12; ++trial) {
            const std::vector<Vec2> polygon = random_convex_polygon(random);
            const std::size_t k = static_cast<std::size_t>(random.uniform(0.0, static_cast<double>(polygon.size())));
            const Vec2 p = polygon[k], q = polygon[(k + 1) % polygon.size()];
            const Vec2 dir = (q - p) / otfluid::norm(q - p);
            const Vec2 inward{-dir.y, dir.x};
            const Vec2 foot = p + random.uniform(0.2, 0.8) * (q - p);
            const double r = random.uniform(0.01, 0.2);
            check_against_quadrature(polygon, foot + r * inward, r);
            check_against_quadrature(polygon, foot - r * inward, r);
            const DiskIntersection outside = otfluid::intersect_polygon_disk(polygon, foot - r * inward, r);
            CHECK_THAT(outside.moments.area, WithinAbs(0.0, 1e-12));
        }
    }
}

TEST_CASE("intersect_polygon_disk: vertices exactly on the circle", "[geometry]") {
    SECTION("the disk touches the square's corner from outside: empty") {
        // (−3/8, −1/2) and radius 5/8 are exact: |(0,0) − c|² = r² in floating point.
        const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {-0.375, -0.5}, 0.625);
        CHECK(d.moments.area == 0.0);
        CHECK(d.arc_length == 0.0);
        CHECK(d.boundary.empty());
        check_against_quadrature(unit_square, {-0.375, -0.5}, 0.625);
    }
    SECTION("the circle runs through two corners and cuts the square") {
        // Through (0,0) and (0,1) exactly, and through (0.75, 0) and (0.75, 1) on the opposite side.
        check_against_quadrature(unit_square, {0.375, 0.5}, 0.625);
        // Through all four corners: the square is inside, arc 0.
        const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {0.5, 0.5}, std::sqrt(0.5));
        CHECK_THAT(d.moments.area, WithinAbs(1.0, 1e-12));
        CHECK_THAT(d.arc_length, WithinAbs(0.0, 1e-6));
        check_against_quadrature(unit_square, {0.5, 0.5}, std::sqrt(0.5));
    }
    SECTION("a corner exactly on the circle, the disk reaching into the square from every side") {
        // Centres at exact distance 5/8 from the corner (0,0) (a 3-4-5 triangle), in eight directions.
        for (const Vec2 c : {Vec2{0.375, 0.5}, Vec2{0.5, 0.375}, Vec2{-0.375, 0.5}, Vec2{0.5, -0.375},
                             Vec2{0.625, 0.0}, Vec2{0.0, 0.625}, Vec2{-0.625, 0.0}, Vec2{0.0, -0.625}})
            check_against_quadrature(unit_square, c, 0.625);
    }
}

// BUG (library, geometry.cpp, intersect_polygon_disk): when a vertex lies on the circle up to rounding but
// is classified outside (|v − c|² > r² by one ulp) while the disk covers the polygon next to that vertex,
// the two edges meeting there have both ends "outside", and line_circle's chord on them ends at t1 ≥ 1
// (resp. starts at t0 ≤ 0) by rounding; the test `t0 > 0 && t1 < 1` then drops the whole chord. The
// result loses pieces of the boundary: area 0 instead of 0.059, or the arc closes the long way round
// (area 0.179 instead of 0.088). Clamping [t0, t1] to [0, 1] when it overlaps (0, 1) with positive length
// (and letting the winding correction absorb the zero-length arc at the vertex) would fix it.
TEST_CASE("intersect_polygon_disk: a vertex on the circle up to rounding", "[geometry]") {
    SECTION("reproducer: vertex 3 is outside by 7e-18 in |v − c|² − r²") {
        const std::vector<Vec2> polygon{{0.31354571447184265, 0.31703530843913008},
                                        {0.3622935467681484, 0.071167991932292729},
                                        {0.96520063509169063, 0.16340328927883108},
                                        {0.7424910336958952, 0.93921660255574058}};
        const Vec2 c{0.79875904854029545, 0.69732426059659214};
        const double r = 0.24835054780090832;
        // Quadrature: area 0.08831; the library returns 0.17891.
        check_against_quadrature(polygon, c, r);
    }
    SECTION("random polygons, a circle through a vertex in a random direction") {
        Random random(51);
        for (int trial = 0; trial < 30; ++trial) {
            const std::vector<Vec2> polygon = random_convex_polygon(random);
            const Vec2 v = polygon[static_cast<std::size_t>(random.uniform(0.0, static_cast<double>(polygon.size())))];
            const double r = random.uniform(0.05, 0.6);
            const double t = random.uniform(0.0, 2.0 * pi);
            check_against_quadrature(polygon, v + r * Vec2{std::cos(t), std::sin(t)}, r);
        }
    }
}

TEST_CASE("intersect_polygon_disk: centre on an edge or at a vertex", "[geometry]") {
    const double r = 0.3;
    SECTION("on an edge: a half disk") {
        const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {0.5, 0.0}, r);
        CHECK_THAT(d.moments.area, WithinAbs(pi * r * r / 2.0, 1e-15));
        CHECK_THAT(d.moments.centroid().y, WithinAbs(4.0 * r / (3.0 * pi), 1e-15));
        CHECK_THAT(d.moments.centroid().x, WithinAbs(0.5, 1e-15));
        CHECK_THAT(d.moments.second_moment, WithinAbs(pi * std::pow(r, 4) / 4.0, 1e-15));
        CHECK_THAT(d.arc_length, WithinAbs(pi * r, 1e-15));
        CHECK_THAT(d.edge_length[0], WithinAbs(2.0 * r, 1e-15));
        check_against_quadrature(unit_square, {0.5, 0.0}, r);
    }
    SECTION("at a corner: a quarter disk") {
        const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {1.0, 1.0}, r);
        CHECK_THAT(d.moments.area, WithinAbs(pi * r * r / 4.0, 1e-15));
        CHECK_THAT(d.moments.centroid().x, WithinAbs(1.0 - 4.0 * r / (3.0 * pi), 1e-15));
        CHECK_THAT(d.moments.centroid().y, WithinAbs(1.0 - 4.0 * r / (3.0 * pi), 1e-15));
        CHECK_THAT(d.moments.second_moment, WithinAbs(pi * std::pow(r, 4) / 8.0, 1e-15));
        CHECK_THAT(d.arc_length, WithinAbs(pi * r / 2.0, 1e-15));
        CHECK_THAT(d.edge_length[1], WithinAbs(r, 1e-15));
        CHECK_THAT(d.edge_length[2], WithinAbs(r, 1e-15));
        check_against_quadrature(unit_square, {1.0, 1.0}, r);
    }
}

TEST_CASE("intersect_polygon_disk: tiny zero or negative radius and disjoint disks", "[geometry]") {
    SECTION("radius 1e-9 inside") {
        const double r = 1e-9;
        const Vec2 c{0.3, 0.6};
        const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, c, r);
        CHECK_THAT(d.moments.area, WithinRel(pi * r * r, 1e-12));
        CHECK_THAT(d.moments.centroid().x, WithinAbs(c.x, 1e-15));
        CHECK_THAT(d.moments.centroid().y, WithinAbs(c.y, 1e-15));
        CHECK_THAT(d.moments.second_moment, WithinRel(pi * std::pow(r, 4) / 2.0, 1e-12));
        CHECK_THAT(d.arc_length, WithinRel(2.0 * pi * r, 1e-12));
        check_boundary_loop(d, unit_square, c, r, 1e-9);
    }
    SECTION("radius 0 and negative: empty") {
        for (const double r : {0.0, -0.5}) {
            const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {0.5, 0.5}, r);
            CHECK(d.moments.area == 0.0);
            CHECK(d.moments.second_moment == 0.0);
            CHECK(d.arc_length == 0.0);
            CHECK(d.boundary.empty());
            REQUIRE(d.edge_length.size() == 4);
            for (double e : d.edge_length) CHECK(e == 0.0);
        }
    }
    SECTION("disjoint") {
        for (const Vec2 c : {Vec2{3.0, 0.5}, Vec2{-1.0, -1.0}, Vec2{1.3, 1.3}}) {
            const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, c, 0.4);
            CHECK(d.moments.area == 0.0);
            CHECK(d.arc_length == 0.0);
            CHECK(d.boundary.empty());
            for (double e : d.edge_length) CHECK(e == 0.0);
        }
    }
}

TEST_CASE("intersect_polygon_disk: scale invariance far from the origin", "[geometry]") {
    // The same partial overlap, translated by 1e3 and scaled by 1e-3: results scale exactly as the units do.
    const std::vector<Vec2> base{{0.1, 0.0}, {1.0, 0.2}, {0.8, 0.9}, {0.0, 0.7}};
    const Vec2 c{0.9, 0.5};
    const double r = 0.45;
    const DiskIntersection ref = otfluid::intersect_polygon_disk(base, c, r);
    const double s = 1e-3;
    const Vec2 shift{1e3, -2e3};
    std::vector<Vec2> moved;
    for (Vec2 p : base) moved.push_back(shift + s * p);
    const DiskIntersection d = otfluid::intersect_polygon_disk(moved, shift + s * c, s * r);
    CHECK_THAT(d.moments.area, WithinRel(s * s * ref.moments.area, 1e-9));
    CHECK_THAT(d.moments.second_moment, WithinRel(std::pow(s, 4) * ref.moments.second_moment, 1e-9));
    CHECK_THAT(d.arc_length, WithinRel(s * ref.arc_length, 1e-9));
    const Vec2 g = d.moments.centroid();
    CHECK_THAT(g.x, WithinAbs(shift.x + s * ref.moments.centroid().x, 1e-12));
    CHECK_THAT(g.y, WithinAbs(shift.y + s * ref.moments.centroid().y, 1e-12));
}

// BUG (library, geometry.cpp, line_circle): the discriminant b² − a c with c = |p|² − r² cancels
// catastrophically when the disk is small next to the edge's distance from the centre (|p| ≫ r): its
// absolute error is ~ε |p|² |d|², so chord ends are off by ~ε |p|² / r. With r = 1e-9 and the centre on the
// edge x = 0 of the unit square, 0.36 − 1e-18 rounds to 0.36, the discriminant is 0, the chord is dropped
// and the whole disk is returned (area π r², arc 2π r) instead of the half disk; at distance r/2 the area
// is 24 % off, at r = 1e-6 the arc length is ~6e-6 relative off. Lagrange's identity gives the same
// discriminant without cancellation: b² − a c = a r² − cross(p, d)².
TEST_CASE("intersect_polygon_disk: a tiny disk cut by a long edge", "[geometry]") {
    for (const double r : {1e-9, 1e-7, 1e-6}) {
        for (const double h : {0.0, 0.5}) {
            INFO("radius " << r << ", centre at " << h << " r from the edge x = 0");
            const DiskIntersection d = otfluid::intersect_polygon_disk(unit_square, {h * r, 0.4}, r);
            const double cut = std::acos(h);  // half the angle of the arc outside the square
            const double area = r * r * (pi - cut + h * std::sqrt(1.0 - h * h));
            CHECK_THAT(d.moments.area, WithinRel(area, 1e-9));
            CHECK_THAT(d.arc_length, WithinRel(r * (2.0 * pi - 2.0 * cut), 1e-9));
            CHECK_THAT(d.edge_length[3], WithinRel(2.0 * r * std::sqrt(1.0 - h * h), 1e-9));
        }
    }
}
