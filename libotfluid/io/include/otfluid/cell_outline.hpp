// A computed cell as polygons, for the outputs that take polygons (VTK, CSV): its straight pieces as they
// are and its free-surface arcs sampled by chords. A cell that an obstacle cuts keeps, in the diagram, its
// boundary from before the cut (power_diagram.hpp: the boundary is one convex loop); its outline here is cut
// to the fluid domain, into convex pieces (docs/output-formats.md, "Cell polygons").
#pragma once

#include <span>
#include <string>
#include <vector>

#include "otfluid/obstacles.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

// The largest angle one chord of a sampled arc spans: the polygon stays within r (1 − cos(π/64)) ≈ 1.2e-3 r
// of the true arc, and loses at most r L θ²/12 of the area along arcs of length L.
inline constexpr double outline_max_arc_angle = 3.141592653589793 / 32.0;

// The counter-clockwise angle swept from `from` to `to` around `centre`, in (0, 2π]; a full turn when the
// two points coincide (a cell that is a whole disk has one vertex and one arc).
double arc_sweep(Vec2 centre, Vec2 from, Vec2 to);

// The cell's boundary (kept: DiagramDef::keep_boundaries) as a convex counter-clockwise polygon, arcs
// (centred on `site`) sampled with chords of at most outline_max_arc_angle; empty for an empty cell.
std::vector<Vec2> cell_outline(const Cell& cell, Vec2 site);

// The outline minus the obstacles, as convex counter-clockwise pieces: for each obstacle met, the outline
// C is split into C ∩ H_1 ∩ … ∩ H_{k−1} ∩ ¬H_k over its sides k (H_k the side's inner half-plane), which
// tile C minus the obstacle without overlap; a disk obstacle is its polygon of vertices on the circle, at
// the arcs' chord angle. Pieces of no area are dropped; no obstacle: the outline itself.
std::vector<std::vector<Vec2>> outline_outside_obstacles(std::vector<Vec2> outline, std::span<const Obstacle> obstacles);

// Every non-empty cell's pieces as a CSV table, one row per vertex, counter-clockwise: columns particle (the
// cell's index), piece (0, 1, … within the cell: more than one only where an obstacle splits it), x, y.
// Throws otfluid::Error on mismatched sizes or a non-empty cell without a boundary.
std::string cell_polygons_csv(const PowerDiagram& diagram, std::span<const Vec2> sites,
                              std::span<const Obstacle> obstacles = {});

}  // namespace otfluid
