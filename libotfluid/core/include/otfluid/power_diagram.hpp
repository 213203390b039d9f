// Power (Laguerre) diagrams of weighted sites in a box, optionally with a free surface:
//   Pow_i(w) = { x in box : |x − y_i|² − w_i ≤ |x − y_j|² − w_j for all j }          (docs/math.md, eq. (P1))
//   C_i      = Pow_i(w) ∩ disk(y_i, sqrt(max(w_i − air_weight, 0)))  with a free surface (eq. (P2))
// Two interchangeable backends: CGAL's Regular_triangulation_2 (default, exact predicates) and a
// hand-written O(N²) Sutherland–Hodgman clipper kept as the baseline. See docs/design.md.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "otfluid/geometry.hpp"
#include "otfluid/names.hpp"
#include "otfluid/obstacles.hpp"

namespace otfluid {

enum class DiagramBackend { cgal, clipper };
inline constexpr std::array<EnumName<DiagramBackend>, 2> diagram_backend_names{
    {{DiagramBackend::cgal, "cgal"}, {DiagramBackend::clipper, "clipper"}}};
constexpr std::span<const EnumName<DiagramBackend>> names_of(DiagramBackend) { return diagram_backend_names; }
constexpr std::string_view kind_of(DiagramBackend) { return "diagram backend"; }

// The piece of a cell's boundary that starts at `start` and runs to the next vertex counter-clockwise.
// `neighbour` >= 0 is the site across that straight edge; box_edge is the box; arc_edge is an arc of the
// cell's own disk (centred at its site). A cell cut by an obstacle keeps the boundary it has before the cut
// (its area, moments and shared edges are those after it).
inline constexpr int box_edge = -1;
inline constexpr int arc_edge = -2;
struct CellVertex {
    Vec2 start;
    int neighbour = box_edge;
};

struct Cell {
    double area = 0.0;
    Vec2 first_moment;            // ∫_C x dx
    Vec2 centroid;                // first_moment / area; the site itself when the cell is empty
    double second_moment = 0.0;   // ∫_C |x − y_i|² dx, about the cell's own site
    double arc_length = 0.0;      // length of the free-surface (disk) part of the boundary
    Vec2 arc_normal;              // ∫ of the outward unit normal over that part: how the area grows as the
                                  // disk moves with its site (docs/math.md, (G8), (S4))
    std::vector<CellVertex> boundary;  // counter-clockwise; filled only when DiagramDef::keep_boundaries

    bool empty() const { return area <= 0.0; }
};

// Two neighbouring cells, i < j, and the length of their common edge after box and disk clipping.
struct SharedEdge {
    int i = 0;
    int j = 0;
    double length = 0.0;
};

struct DiagramDef {
    Box box;
    std::optional<double> air_weight;     // set: free surface (cells clipped by their disks)
    DiagramBackend backend = DiagramBackend::cgal;
    bool keep_boundaries = true;          // false: skip storing boundaries (the solver's inner loop)
    bool edge_midpoints = false;          // fill PowerDiagram::edge_midpoints (the weight predictor needs them)
    std::vector<Obstacle> obstacles;      // cells are clipped to the box minus these (docs/math.md, (O1)-(O3))
    bool update_in_place = true;          // CGAL: the next diagram of the same sites by flips from the last
                                          // triangulation (bitwise the same cells); false: always a fresh one
};

struct PowerDiagram {
    std::vector<Cell> cells;              // one per input site, by input index
    std::vector<SharedEdge> edges;        // sorted by (i, j), each pair once
    std::vector<Vec2> edge_midpoints;     // aligned with edges, only with DiagramDef::edge_midpoints (G8): kept
                                          // apart so that solves without the predictor pay nothing for them
    double box_area = 0.0;                // the fluid domain's: the box minus the obstacles
    std::vector<Vec2> obstacle_terms;     // with obstacles only: cell i, obstacle k at [i · obstacles + k], the
                                          // force term of (O3) (otfluid/probes.hpp sums them into forces)

    double fluid_area() const;            // Σ |C_i|, summed in index order
    double air_area() const { return box_area - fluid_area(); }
};

// How a series of diagrams of the CGAL backend was made (OtSolver::diagram_counts): fresh insertions,
// updates of the last triangulation by flips (DiagramDef::update_in_place), updates given up for a fresh
// insertion (counted in rebuilds too), the flips of the updates kept, and the time spent making
// triangulations (insertions and updates, failed ones included), the rest of a diagram being its cells.
struct DiagramBuildCounts {
    long rebuilds = 0;
    long updates = 0;
    long fallbacks = 0;
    long flips = 0;
    long reinserted = 0;          // moved sites: vertices taken out where the move folded the last one
    double triangulation_ms = 0.0;
};

// Builds the diagram. `weights` has one entry per site. Throws otfluid::Error on non-finite input,
// mismatched sizes or an empty / inverted box, naming the offending index and value.
[[nodiscard]] PowerDiagram compute_power_diagram(std::span<const Vec2> sites, std::span<const double> weights,
                                                 const DiagramDef& def = {});

// Checks sites / weights / box as compute_power_diagram does; exposed for the layers above.
void validate_diagram_input(std::span<const Vec2> sites, std::span<const double> weights, const Box& box);

}  // namespace otfluid
