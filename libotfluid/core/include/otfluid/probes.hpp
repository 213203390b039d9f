// Probes: measurements of a state and its OT solve that a CFD user compares with experiments — the
// front position along a direction, the free-surface height at a station, the pressure at a point, the
// force on a box wall or an obstacle (docs/math.md, "Obstacles", (O3), and "Time step", (S6)). Each probe is
// one or two metrics.csv columns (probe_columns / probe_values); scenes list them as [[probe]] tables.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/names.hpp"
#include "otfluid/stepper.hpp"

namespace otfluid {

enum class ProbeKind { front, height, pressure, wall_force, obstacle_force };
inline constexpr std::array<EnumName<ProbeKind>, 5> probe_kind_names{{{ProbeKind::front, "front"},
                                                                      {ProbeKind::height, "height"},
                                                                      {ProbeKind::pressure, "pressure"},
                                                                      {ProbeKind::wall_force, "wall_force"},
                                                                      {ProbeKind::obstacle_force, "obstacle_force"}}};
constexpr std::span<const EnumName<ProbeKind>> names_of(ProbeKind) { return probe_kind_names; }
constexpr std::string_view kind_of(ProbeKind) { return "probe kind"; }

enum class Wall { left, right, floor, ceiling };
inline constexpr std::array<EnumName<Wall>, 4> wall_names{
    {{Wall::left, "left"}, {Wall::right, "right"}, {Wall::floor, "floor"}, {Wall::ceiling, "ceiling"}}};
constexpr std::span<const EnumName<Wall>> names_of(Wall) { return wall_names; }
constexpr std::string_view kind_of(Wall) { return "wall"; }

// [[probe]]: `name` names its column(s); each kind reads only its own field.
struct ProbeDef {
    ProbeKind kind = ProbeKind::front;
    std::string name = "probe";
    Vec2 direction{1.0, 0.0};   // front: the direction it is measured along (need not be a unit vector)
    double station = 0.5;       // height: the x of the vertical line it is measured on
    Vec2 point{0.5, 0.5};       // pressure
    Wall wall = Wall::left;     // wall_force
    int obstacle = 0;           // obstacle_force: the obstacle's index (StepperDef::obstacles)

    friend bool operator==(const ProbeDef&, const ProbeDef&) = default;
};

// The front: max_i (d·x_i + h_i / 2) with d the unit direction and h_i = sqrt(λ_i) the cell size: the
// farthest particle plus the half cell its cell reaches beyond it.
double front_position(const StepperDef& def, const State& state, Vec2 direction);
// The free-surface height at x = station: the highest y_i + h_i / 2 over the particles within h_i of the
// line (a staggered row may have none nearer); the floor (box.min.y) when no particle is there.
double surface_height(const StepperDef& def, const State& state, double station);
// The pressure of the cell containing `point` (docs/math.md, (O5)): the mean over the cell's boundary of
// the field of (S6), p_i = (w_i − w_air − |c_i − x_i|² − 2 J_i / |C_i|) / (2ε²), J_i the second moment about
// the centroid c_i; 0 in the air. Neither the site value w_i / (2ε²), offset from the hydrostatic pressure
// by ρgh(1/3 − S²)/(2S) (V2), nor the cell mean, offset by h²/(12ε²) on squares. Without air the weights,
// and so the pressure, are defined up to a constant (gauge: mean weight 0).
double pressure_at(const StepperDef& def, const OtResult& solve, std::span<const Vec2> sites, Vec2 point);
// The force the fluid puts on a box wall, ∫ p n ds over the wall's wet part (n pointing out of the fluid):
// the cells' box pieces on that wall, minus their parts inside obstacles. Needs the solve's cell
// boundaries (StepOptions::keep_boundaries); throws otfluid::Error without them.
Vec2 wall_force(const StepperDef& def, const OtResult& solve, std::span<const Vec2> sites, Wall wall);
// The force the fluid puts on obstacle k, from the diagram's obstacle terms (O3); throws otfluid::Error for
// an index out of range.
Vec2 obstacle_force(const StepperDef& def, const OtResult& solve, int obstacle);

// The metrics.csv columns of the probes, in order: one per scalar probe (its name), two per force
// (name_x, name_y).
std::vector<std::string> probe_columns(std::span<const ProbeDef> probes);
// Their values for a state and its solve, aligned with probe_columns.
std::vector<double> probe_values(std::span<const ProbeDef> probes, const StepperDef& def, const State& state,
                                 const OtResult& solve);
// Whether the probes need every step's cell boundaries (a wall force does).
bool probes_need_boundaries(std::span<const ProbeDef> probes);

}  // namespace otfluid
