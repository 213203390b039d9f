// Surface tension as an energy of the free boundary (docs/math.md, "Surface tension", (C1)-(C10)):
//   E = Σ_i σ_i L_i^arc, L_i^arc the length of cell i's free-surface arcs (the boundary of the union of
//   the cells, arcs of the circles of radius r_i = sqrt(w_i − w_air), solver gauge w_air = 0),
// and its force taken through the transport: the weights follow the sites so that the areas stay at their
// targets, dE/dy = ∂E/∂y|_w − J_yᵀ μ with J_w μ = ∂E/∂w (C6). Arcs end where a cell's circle meets a
// neighbour's (on their radical line) or a box wall; walls carry no energy (the box clips the arcs).
#pragma once

#include <span>
#include <vector>

#include "otfluid/geometry.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

// One end of a free-surface arc: where the cell's circle meets neighbour j's circle (neighbour >= 0), or a
// box wall (neighbour == box_edge) whose outward unit normal is wall_normal.
struct SurfaceArcEnd {
    int neighbour = box_edge;
    Vec2 wall_normal;
};

// A free-surface arc of one cell: the angles [start, start + angle] counter-clockwise on the circle about
// its site of radius sqrt(w_i). A whole circle (a cell alone in the air) has angle 2π and ends that mean
// nothing (full == true).
struct SurfaceArc {
    double start = 0.0;
    double angle = 0.0;
    SurfaceArcEnd from;
    SurfaceArcEnd to;
    bool full = false;
};

// The free-surface arcs of cell i (C2): its circle clipped by the half-planes of its diagram neighbours and
// by the box. `diagram` is the one at `sites` and `weights` (air weight 0), without obstacles.
[[nodiscard]] std::vector<SurfaceArc> free_surface_arcs(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                                        std::span<const double> weights, const Box& box, std::size_t i);

// E and its partial derivatives at the diagram (C3)-(C5): ∂E/∂w_i at fixed sites, ∂E/∂y_i at fixed weights.
struct SurfaceEnergy {
    double energy = 0.0;
    std::vector<double> d_weights;
    std::vector<Vec2> d_sites;
};
// `tension`: σ_i per site (N/m in 2D), ≥ 0.
[[nodiscard]] SurfaceEnergy surface_energy(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                           std::span<const double> weights, const Box& box,
                                           std::span<const double> tension);

// The forces −dE/dy_i through the transport (C6)-(C7), at `solve`, a converged solve of the problem `def`
// at `sites`. One linear solve with J_w, whose factorisation `solver` keeps for its next predict_weights
// from the same solve. Throws otfluid::Error when J_w cannot be factorised.
[[nodiscard]] std::vector<Vec2> surface_tension_forces(OtSolver& solver, const OtResult& solve,
                                                       std::span<const Vec2> sites, std::span<const double> target_areas,
                                                       const OtDef& def, std::span<const double> tension);

// 1/ω = sqrt(ρh³/(π³σ)) of the fastest capillary wave cells of size h carry, k = π/h in ω² = σk³/ρ
// (docs/math.md, (C9)): the time an explicit step of the surface's force must resolve. σ > 0.
[[nodiscard]] double capillary_wave_time(double density, double cell_size, double tension);

}  // namespace otfluid
