// Diagnostics of a solve: the scheme's pressure (docs/math.md (S6)), and the air that opens inside the fluid
// where that pressure is low ("Interior air" (A1)-(A4)). A cell's disk covers its power cell only while the
// pressure on its faces stays above the foaming threshold Δp* ≈ 0.032 h²/ε² (hexagonal cells, (A4)); below,
// the cell shrinks towards its disk and air appears between cells that are nowhere near the fluid's outer
// surface. This header predicts where that happens (foaming_regime) and measures it (interior_air: the free
// surface is traced into closed loops, and a loop that runs clockwise encloses air).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "otfluid/geometry.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/stepper.hpp"

namespace otfluid {

// The pressure at each site, p_i = (w_i − w_air)/(2ε²) (docs/math.md (S6)): the top of the paraboloid
// p_ε = (w_i − w_air − |x − x_i|²)/(2ε²) whose gradient is the spring force. `weights` are in the solver's
// gauge (OtResult::weights): with a free surface w_air = 0, so p = 0 on the surface; without air they have
// mean 0 and the pressure is defined up to that constant (T3). Throws otfluid::Error unless ε > 0 is finite.
[[nodiscard]] std::vector<double> site_pressures(std::span<const double> weights, double epsilon, double air_weight = 0.0);

// The mean of p_ε over the straight piece a → b of cell i's boundary (site `site`, weight `weight`, same
// gauge): (w_i − w_air − (|a'|² + a'·b' + |b'|²)/3)/(2ε²) with a' = a − x_i, b' = b − x_i. On a shared edge it
// is the same from both sides (p_ε is continuous); its length times it is the force the face carries.
[[nodiscard]] double face_pressure(Vec2 site, double weight, Vec2 a, Vec2 b, double epsilon, double air_weight = 0.0);

// The foaming constant c of (A4): the face pressure, in units of h²/ε² (h² = λ the cell's area), at which an
// interior cell's disk just covers its power cell. Regular hexagons 1/(18√3), squares 1/12 (2.6 times more).
inline constexpr double hexagonal_foaming_constant = 0.032075014954979206;   // 1/(18√3)
inline constexpr double square_foaming_constant = 1.0 / 12.0;

// The scales a scene's regime is read from (docs/math.md (A4)); all ≥ 0, ε > 0.
struct RegimeScales {
    double cell_size = 0.0;   // h = sqrt(λ), λ the mean target area
    double epsilon = 0.0;     // ε
    double density = 1.0;     // ρ: the densest fluid's, for the pressure scales and ε√ρU/L
    double lightest_density = 1.0;   // the lightest fluid's: its ω = 1/(ε√ρ) is the largest
    double dt = 0.0;
    double gravity = 0.0;     // |g|
    double height = 0.0;      // H, the fluid's extent along g (its depth at rest)
    double length = 0.0;      // L, the fluid's largest extent
    double speed = 0.0;       // U, the largest particle speed (0 at rest)
    bool free_surface = true; // without air nothing can open: the threshold does not apply
};

// Where a scene sits against the foaming threshold (docs/math.md (A4)): air opens inside the fluid wherever
// its pressure is below Δp*, so Δp*/P ≪ 1 confines it to a skin under the free surface, while a fluid at
// zero pressure (free fall, a stretching drop's tips, a dam break's toe) foams throughout, at any N at a
// fixed h/ε. A prediction from scales; interior_air measures what happens.
struct FoamingRegime {
    double threshold = 0.0;          // Δp* = c_hex h²/ε²
    double hydrostatic_pressure = 0.0;   // ρ|g|H: the pressure scale of a column at rest
    double dynamic_pressure = 0.0;   // ρU²: that of a flow
    double pressure_scale = 0.0;     // P, the larger of the two
    double threshold_ratio = 0.0;    // Δp*/P (infinite when P = 0: the whole fluid is at zero pressure)
    double skin_cells = 0.0;         // at rest, the depth below the surface where air opens, Δp*/(ρ|g|h), in
                                     // cells: c_hex/S with S the softness (infinite without gravity)
    double h_over_epsilon = 0.0;     // h/ε
    double epsilon_speed = 0.0;      // ε√ρ U/L = U/(ωL): the spring's period against the flow's time L/U
    double omega_dt = 0.0;           // ω dt = dt/(ε√ρ), the lightest fluid's
    double cut_fraction = -1.0;      // measured: the share of fluid cells cut by their disks (−1: no solve)
    bool free_surface = true;

    // One sentence of what it means for this scene, with its figures.
    std::string meaning() const;
};

[[nodiscard]] FoamingRegime foaming_regime(const RegimeScales& scales);

// The regime of a stepper's current state and solve: h from the targets, H and L from the particles'
// extent (plus one cell), U their largest speed, and the measured share of cells cut by their disks.
[[nodiscard]] FoamingRegime foaming_regime(const Stepper& stepper);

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
