// What the parts of the scene layer share: scene_schema.hpp (the keys), scene.cpp (checks, simulation),
// scene_toml.cpp (reading and writing TOML, presets) and scene_layout.cpp (initial particle positions).
// Not installed.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/ot_solver.hpp"
#include "otfluid/scene.hpp"

namespace otfluid::detail {

// Where a dotted key of a scene came from ("drop.toml:12", "--set simulation.dt=-1", or "scene drop"
// for a scene built in code): the start of every error message about that key.
using KeyLocator = std::function<std::string(std::string_view dotted_key)>;

// "prefix.key", or "key" when the prefix is empty.
std::string dotted(std::string_view prefix, std::string_view key);

// Shortest round-trip form of a double that still reads as a TOML float: "0.004", "1.0", "1e-06"; non-finite
// values (only ever in messages) as TOML spells them.
std::string format_number(double value);
// "[0.5, 0.75]": a vector as a TOML array of floats.
std::string vec_text(Vec2 v);
// "[a, b]": two values' text as a TOML array.
std::string pair_text(const std::string& a, const std::string& b);

// The top row of a hydrostatic layer, relative to its site (docs/math.md, "Hydrostatic layout" (H1)-(H4)): the
// cell is [−h/2, h/2] × [bottom, ∞) ∩ disk(0, radius), of area h² and centroid (0, s).
struct TopRowCell {
    double bottom = 0.0;
    double radius = 0.0;
};
// Nested bisection on (bottom, radius) for spacing h and sag s > 0; throws otfluid::Error if it fails.
TopRowCell solve_top_row(double spacing, double sag);

// The hydrostatic stack (docs/math.md, "Hydrostatic layout" (H1)-(H4) and "Stratified layers" (H5)-(H8)): the
// scene's hydrostatic fluids, each one rectangle, stacked from the floor, sharing `columns` columns of
// width `spacing` between x = box.min.x and box.max.x. `box` is where the stack rests: its columns' x-range
// from the floor to the lid, its sides walls or gates (removed at t = 0). Layer j has `rows` rows of height
// `row_height`; on a square lattice (row_height = spacing) the positions and weights are the closed form
// of (H2)-(H7); on a hexagonal one the rows are staggered by half a column and settle_hydrostatic_stack
// moves the sites to the discrete equilibrium (H9). With a free surface (air above the top layer) the air
// weight is 0; without one the weights have mean 0.
struct HydrostaticLayer {
    std::size_t fluid = 0;
    int rows = 0;
    double row_height = 0.0;
    double sag = 0.0;
    double bottom = 0.0;
    double top = 0.0;
    std::size_t first = 0;                 // its first particle in `positions`
};
struct HydrostaticStack {
    Box box;
    LatticeKind lattice = LatticeKind::hexagonal;
    int columns = 1;
    double spacing = 0.0;
    bool free_surface = false;
    TopRowCell top;                        // square lattice: the top row's cell, with a free surface
    std::vector<HydrostaticLayer> layers;  // bottom first
    std::vector<Vec2> positions;           // layer by layer from the bottom, row by row, columns left to right
    std::vector<double> weights;           // empty until known (hexagonal: after settling)
    std::vector<double> sags;              // per particle
    std::vector<double> target_areas;      // per particle

    const HydrostaticLayer* layer_of(std::size_t fluid) const;
};
// Throws otfluid::Error, each message starting with where(key) of the offending fluid's key, when the
// hydrostatic fluids cannot rest as such a stack: wrong regions, particle counts that are no lattice (the
// message suggests one), too soft or too stiff a layer (it gives the ε that works).
HydrostaticStack hydrostatic_stack(const SceneDef& scene, const KeyLocator& where);
// The positions and weights of one hydrostatic fluid (no weights when they are not known).
std::vector<Vec2> hydrostatic_layout(const HydrostaticStack& stack, std::size_t fluid);
std::vector<double> hydrostatic_weights(const HydrostaticStack& stack, std::size_t fluid);
// Square lattice: the derivation checked on the real diagram of the stack alone in its box (every cell of
// area λ with its centroid its row's sag above its site); hexagonal: the sites moved to that equilibrium
// by the iteration (H9), to 1e-9 of a cell or until it stalls (cells cut by a free surface, an unstable
// interface). Returns the iterations and the residual; a warning when it stopped more than 1e-3 of a cell
// from rest (the run goes on). Throws otfluid::Error (naming the scene) when the square lattice is wrong.
struct StackSettling {
    int iterations = 0;
    double residual = 0.0;                 // max |c_i − x_i − s_i ŷ| / h at the end
    std::string warning;
};
StackSettling settle_hydrostatic_stack(const SceneDef& scene, HydrostaticStack& stack);
// The iteration (H9) itself, for any particles in the OT problem `def` (its box the walls and gates they
// rest between): at most max_iterations, from `positions` and the warm start `weights`, both replaced by
// the iterate nearest to rest. The warning is set only when the very first solve failed.
StackSettling settle_to_rest(std::vector<Vec2>& positions, std::vector<double>& weights,
                             std::span<const double> target_areas, std::span<const double> sags, const OtDef& def,
                             int max_iterations);

// The perturbation of a shape "interface": the solenoidal displacement of the linear Rayleigh–Taylor
// eigenmode (docs/math.md, (H8)) about the stack's interface with the largest density jump upwards,
// amplitude a and wavenumber κ = 2π k / W. Moves the stack's particles only (`fluid` per particle).
void apply_interface_perturbation(const SceneDef& scene, const HydrostaticStack& stack, std::span<const int> fluid,
                                  std::span<Vec2> positions);
// The interface the "interface" perturbation displaces: the index of the layer above it (≥ 1), or 0 when
// the stack has a single layer.
std::size_t perturbed_interface(const SceneDef& scene, const HydrostaticStack& stack);

// Particles read from a file (layout "file"): positions, and velocities when the file has vx, vy.
struct FileParticles {
    std::vector<Vec2> positions;
    std::vector<Vec2> velocities;
};

// What the checks computed that the layouts need.
struct ScenePlan {
    std::optional<HydrostaticStack> stack;      // when some fluid is hydrostatic
    std::vector<FileParticles> particles;       // per fluid: lattice and file layouts (empty for the others)
};

// Every range and geometry check of docs/scenes.md; the types were checked by whoever built the scene.
ScenePlan validate_scene(const SceneDef& scene, const KeyLocator& where);

// Text the user gave, cut to its first 100 characters and its length for a message (scene_toml.cpp).
std::string elided(std::string_view text);
// simulation.end_time against dt: "" when it is 0 or a whole number of steps within 1e-9 relative, else why not.
std::string end_time_error(const SimulationDef& simulation);
// A scene read from a file, its run's length given by steps or end_time (> 0) or both: the one given later
// wins, an override (--set, --steps) over the file (steps winning clears end_time); given at the same level,
// they must agree. `*_given`: 0 not given, 1 in the file, 2 by an override. Throws otfluid::Error naming the key.
void resolve_step_count(SceneDef& scene, int steps_given, int end_time_given, const KeyLocator& where);

// Why a velocity's expressions cannot be evaluated (empty, or muparser's reason), or "" when they can.
std::string velocity_error(const VelocityDef& velocity);
// The velocity at each position; throws otfluid::Error starting with `where` (the key and its value) when
// an expression fails or gives a value that is not finite.
std::vector<Vec2> evaluate_velocity(const VelocityDef& velocity, std::span<const Vec2> positions,
                                    const std::string& where);

// A uniform double in [0, 1) from the top 53 bits of one draw: the same on every platform, unlike
// std::uniform_real_distribution.
inline double uniform01(std::mt19937_64& random) { return static_cast<double>(random() >> 11) * 0x1.0p-53; }

// Positions of one fluid. relaxed_layout draws from `random`; hydrostatic_layout is deterministic.
std::vector<Vec2> relaxed_layout(const SceneDef& scene, const FluidDef& fluid, std::mt19937_64& random);

// The lattice layout of one fluid (docs/scenes.md, "Lattice"); throws otfluid::Error at `fluid_key`.particles
// when a shape's count makes no lattice filling it, with counts that would.
std::vector<Vec2> lattice_layout(const FluidDef& fluid, std::string_view fluid_key, const KeyLocator& where);
// The file layout of fluid `fluid_index` (docs/scenes.md, "File"): its rows (those of its fluid index when
// the file has a `fluid` column); throws otfluid::Error at `fluid_key`.file naming the file, line and value.
FileParticles file_layout(const SceneDef& scene, std::size_t fluid_index, std::string_view fluid_key,
                          const KeyLocator& where);
// Moves a point that lies outside the shape onto its boundary (the nearest point of a rectangle, radially
// for a disk).
void keep_inside(const Shape& shape, Vec2& p);

// y += a cos(2π k (x − x0) / W) sin(π (y − y0) / H), then kept strictly inside the box.
void apply_perturbation(const SceneDef& scene, std::span<Vec2> positions);

// Particles per shape of a relaxed fluid: its count split by area, largest remainder first. The shapes'
// areas must be positive and finite (validate_scene checks it first).
std::vector<int> particles_per_shape(const FluidDef& fluid);

}  // namespace otfluid::detail
