// Plane geometry in closed form: small value types (Vec2, Box) and the exact integrals of convex
// polygons and of a convex polygon intersected with a disk (straight edges and true circular arcs).
// Formulas and their derivation: docs/math.md, section "Geometry". Shape is a scene's region piece (a
// disk or a rectangle), which the initial-state layouts fill (otfluid/initial_state.hpp).
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <string_view>
#include <vector>

#include "otfluid/names.hpp"

namespace otfluid {

struct Vec2 {
    double x = 0.0;
    double y = 0.0;

    friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
    friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
    friend constexpr Vec2 operator-(Vec2 a) { return {-a.x, -a.y}; }
    friend constexpr Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
    friend constexpr Vec2 operator*(Vec2 a, double s) { return {s * a.x, s * a.y}; }
    friend constexpr Vec2 operator/(Vec2 a, double s) { return {a.x / s, a.y / s}; }
    constexpr Vec2& operator+=(Vec2 b) { x += b.x; y += b.y; return *this; }
    constexpr Vec2& operator-=(Vec2 b) { x -= b.x; y -= b.y; return *this; }
    friend constexpr bool operator==(Vec2 a, Vec2 b) = default;
};

constexpr double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
constexpr double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
constexpr double squared_norm(Vec2 a) { return dot(a, a); }
// sqrt(x² + y²), not std::hypot: otfluid's lengths are far from overflow, and hypot cost 4% of a run.
inline double norm(Vec2 a) { return std::sqrt(dot(a, a)); }

// Axis-aligned box [min.x, max.x] x [min.y, max.y]; the default is the unit square.
struct Box {
    Vec2 min{0.0, 0.0};
    Vec2 max{1.0, 1.0};

    constexpr double width() const { return max.x - min.x; }
    constexpr double height() const { return max.y - min.y; }
    constexpr double area() const { return width() * height(); }
    constexpr bool contains(Vec2 p) const { return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y; }
    friend constexpr bool operator==(const Box&, const Box&) = default;
};

// One piece of a fluid's region, or an obstacle: a disk, an axis-aligned rectangle or a convex polygon.
struct Shape {
    enum class Kind { disk, rectangle, polygon };
    Kind kind = Kind::disk;
    Vec2 centre{0.5, 0.5};   // disk
    double radius = 0.1;     // disk
    Box rectangle;           // rectangle: its keys are min and max
    std::vector<Vec2> vertices;   // polygon: convex, counter-clockwise, at least 3 (the scene checks it)

    double area() const;
    bool contains(Vec2 p) const;  // closed: the boundary belongs to the shape
    Box bounds() const;

    // Compares the fields the kind uses (a rectangle's centre and radius are ignored, and so on).
    friend bool operator==(const Shape& a, const Shape& b);
};
inline constexpr std::array<EnumName<Shape::Kind>, 3> shape_kind_names{
    {{Shape::Kind::disk, "disk"}, {Shape::Kind::rectangle, "rectangle"}, {Shape::Kind::polygon, "polygon"}}};
constexpr std::span<const EnumName<Shape::Kind>> names_of(Shape::Kind) { return shape_kind_names; }
constexpr std::string_view kind_of(Shape::Kind) { return "shape"; }

// Moves a point that lies outside the shape onto its boundary (the nearest point of a rectangle, radially
// for a disk, just inside).
void keep_inside(const Shape& shape, Vec2& p);

// The integrals of a region C that otfluid needs: |C|, the first moment ∫_C x dx (so the centroid is
// first_moment / area), and the second moment ∫_C |x − p|² dx about a point p stated by the function.
struct Moments {
    double area = 0.0;
    Vec2 first_moment;
    double second_moment = 0.0;

    Vec2 centroid() const { return area > 0.0 ? first_moment / area : Vec2{}; }
};

// A convex polygon given counter-clockwise (docs/math.md, eq. (G1)-(G3)). Second moment about `about`.
Moments polygon_moments(std::span<const Vec2> polygon, Vec2 about);
double polygon_area(std::span<const Vec2> polygon);
Vec2 polygon_centroid(std::span<const Vec2> polygon);
// The distance of p inside side k (vertex k to k + 1) of a counter-clockwise polygon, negative outside it:
// the side's inward normal is its direction turned by +90°.
double inside_side_distance(std::span<const Vec2> polygon, std::size_t k, Vec2 p);
// The smallest of those over the sides: how deep p lies inside a convex counter-clockwise polygon
// (negative outside it, +∞ for no sides).
double convex_polygon_depth(std::span<const Vec2> polygon, Vec2 p);
// The smallest box that holds the points (not empty).
Box bounds_of(std::span<const Vec2> points);

// One piece of the boundary of (convex polygon) ∩ (disk), counter-clockwise: either the part of polygon
// edge `edge` (index k: the edge from vertex k to vertex k+1) that lies in the disk, or an arc of the
// circle (edge == arc_piece), from `start` to the next piece's start.
inline constexpr int arc_piece = -1;
struct BoundaryPiece {
    Vec2 start;
    int edge = arc_piece;
};

struct DiskIntersection {
    Moments moments;                    // second moment about the disk's centre
    double arc_length = 0.0;            // length of the circular part of the boundary
    Vec2 arc_normal;                    // ∫ over the arcs of the outward unit normal (docs/math.md, (G8))
    std::vector<double> edge_length;    // per polygon edge: the length of its part inside the disk
    std::vector<Vec2> edge_midpoint;    // per polygon edge: the midpoint of that part (absolute coordinates)
    std::vector<BoundaryPiece> boundary;  // empty when the intersection has no area
};

// Exact intersection of a convex counter-clockwise polygon with the disk of `centre` and `radius`
// (docs/math.md, eq. (G4)-(G7)). Handles a disk inside the polygon, a polygon inside the disk,
// tangency, vertices on the circle, radius 0 (empty), and no intersection at all.
DiskIntersection intersect_polygon_disk(std::span<const Vec2> polygon, Vec2 centre, double radius);

namespace detail {
// The same, into `out`, reusing its memory: the power-diagram backends call it once per cell per diagram.
void intersect_polygon_disk(std::span<const Vec2> polygon, Vec2 centre, double radius, DiskIntersection& out);
}  // namespace detail

}  // namespace otfluid
