// Fixed obstacles inside the box: convex polygons and disks. The fluid domain is the box minus the
// obstacles; power cells are clipped to it (docs/math.md, "Obstacles", (O1)-(O4)) and particles are kept
// out of the obstacles by the wall rule of the box (mirror, normal velocity × −restitution).
// Supported: any convex polygon (counter-clockwise, at least 3 vertices) with or without a free surface;
// disks only without a free surface (a cell cut by its own disk and an obstacle disk has no closed form here).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "otfluid/geometry.hpp"

namespace otfluid {

struct Obstacle {
    enum class Kind { polygon, disk };
    Kind kind = Kind::polygon;
    std::vector<Vec2> vertices;   // polygon: convex, counter-clockwise
    Vec2 centre;                  // disk
    double radius = 0.0;          // disk

    static Obstacle polygon(std::vector<Vec2> vertices);
    static Obstacle rectangle(const Box& box);   // the polygon of its four corners
    static Obstacle disk(Vec2 centre, double radius);

    double area() const;
    Box bounds() const;
    // Strictly inside (more than `tolerance` from the boundary): a particle on the boundary is in the fluid.
    bool contains(Vec2 p, double tolerance = 0.0) const;

    friend bool operator==(const Obstacle&, const Obstacle&) = default;
};

// |box| − Σ |obstacle|: the area the cells tile (the obstacles lie in the box and do not overlap).
double domain_area(const Box& box, std::span<const Obstacle> obstacles);

// Why `obstacle` (index `index` in messages) is unusable in `box`, or "": a polygon that is not convex and
// counter-clockwise or has no area, a disk of non-positive radius, non-finite values, or a shape reaching
// out of the box by more than `tolerance` (touching the box is fine).
std::string obstacle_violation(const Obstacle& obstacle, const Box& box, double tolerance);
// Whether two obstacles share more than a sliver of depth `tolerance` (touching is fine).
bool obstacles_overlap(const Obstacle& a, const Obstacle& b, double tolerance);
// Throws otfluid::Error when an obstacle is unusable or two overlap, or a disk obstacle meets a free
// surface, naming the obstacle by index.
void validate_obstacles(std::span<const Obstacle> obstacles, const Box& box, bool free_surface);

// The part [t0, t1] ⊂ [0, 1] of the segment a + t (b − a) inside the obstacle (a polygon's boundary included,
// a disk's not); t0 >= t1 when none.
struct SegmentPart {
    double t0 = 0.0;
    double t1 = 0.0;
    double fraction() const { return t1 > t0 ? t1 - t0 : 0.0; }
};
SegmentPart segment_inside(const Obstacle& obstacle, Vec2 a, Vec2 b);

// ε² times the pressure force ∫ p n ds on the straight boundary piece a→b of cell i (counter-clockwise, n
// its outward normal), p = (w_i − w_air − |x − y_i|²) / (2ε²) the field of docs/math.md (S6); `pressure_weight`
// is w_i − w_air. Exact: the mean of |x − y|² along the piece is (|a'|² + a'·b' + |b'|²)/3, a' = a − y.
Vec2 pressure_on_piece(Vec2 a, Vec2 b, Vec2 site, double pressure_weight);

// The obstacle wall rule, called by the stepper after the box walls (docs/math.md, (O4)): a particle
// inside an obstacle is mirrored across the nearest side that is not on the box boundary (a disk: across
// its circle, radially) and its normal velocity is multiplied by −restitution. False when the particle
// still lies inside an obstacle or outside the box afterwards (it moved too far in one step).
bool keep_out_of_obstacles(std::span<const Obstacle> obstacles, const Box& box, double restitution, Vec2& position,
                           Vec2& velocity);

}  // namespace otfluid
