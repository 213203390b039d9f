// Diagnostics of a free-surface power diagram: the air that opens inside the fluid where the pressure is low
// (docs/math.md, "Interior air" (A1)-(A3)). A cell's disk covers its power cell only while its pressure
// stays above about λ/(12ε²); below, the cell shrinks towards its disk and air appears between cells that
// are nowhere near the fluid's outer surface. This header measures it: the free surface is traced into
// closed loops, and a loop that runs clockwise encloses air.
#pragma once

#include <span>

#include "otfluid/geometry.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

struct InteriorAirReport {
    int fluid_cells = 0;        // cells with an area
    int isolated_cells = 0;     // of those, cells sharing no edge with another cell: lone disks
    int surface_cells = 0;      // cells with a free-surface arc
    int air_pockets = 0;        // closed loops of the free surface that enclose air
    int open_loops = 0;         // pieces of free surface that could not be closed into a loop (left out)
    double interior_air = 0.0;  // the area the pockets enclose
    double fluid_area = 0.0;    // Σ |C_i|

    // The fluid fraction inside the fluid, fluid / (fluid + interior air): 1 without pockets.
    double fluid_fraction() const { return fluid_area > 0.0 ? fluid_area / (fluid_area + interior_air) : 1.0; }
};

// The interior air of a diagram built with keep_boundaries and air weight 0 (the solver's gauge: the arc of
// cell i has radius sqrt(weights[i])), at `sites`. Air pockets that touch a wall are part of the outer
// surface there, and are not counted. A diagram without air has no free surface: every count is 0 but
// fluid_cells, and the fluid fraction is 1. Throws otfluid::Error when sizes differ or the boundaries are
// missing.
[[nodiscard]] InteriorAirReport interior_air(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                             std::span<const double> weights);

}  // namespace otfluid
