// Scenes as data: a SceneDef (read from TOML, built in code, or a built-in preset) and the initial state
// it makes. Shared by the tests, the benchmarks and otfluid-run. One struct per TOML table, with the
// table's keys as its fields under the same names; scene_keys() lists them all (docs/scenes.md).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/diagnostics.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/initial_state.hpp"
#include "otfluid/names.hpp"
#include "otfluid/render.hpp"
#include "otfluid/probes.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/vtk.hpp"

namespace otfluid {

// The limits of a scene beyond each key's own range (docs/scenes.md, "Limits"), checked when the scene is
// read, before any layout work.
struct SceneLimits {
    // Particles of all fluids together; a run needs about bytes_per_particle of memory for each (the
    // measurement is in docs/scenes.md, "Limits").
    static constexpr long max_particles = 10'000'000;
    static constexpr double bytes_per_particle = 2.7e3;
    // Box corners lie within ±max_coordinate, its sides are at least min_side long and at least
    // min_relative_side of its largest corner coordinate (so that positions in it resolve it), and each
    // fluid's mean cell side sqrt(area / particles) is at least min_relative_cell of the box's longer side.
    static constexpr double max_coordinate = 1e50;
    static constexpr double min_side = 1e-50;
    static constexpr double min_relative_side = 1e-6;
    static constexpr double min_relative_cell = 1e-6;
    // Tables, arrays and dotted-key parts nested in a scene file or a --set value (a scene nests 6 deep);
    // deeper nesting is refused before parsing, since the TOML parser recurses once per level.
    static constexpr int max_nesting = 32;
    // The softest fluid a scene may have, S = ε²ρ|g|/h: ten times the softest the stability maps measured
    // (docs/validation.md); above it particles sink through their cells (`density = 1000` at the presets' ε).
    static constexpr double max_softness = 20.0;
};

// Why `box` is outside the box limits of SceneLimits (corners, side lengths), or "" when it is inside them;
// also used by `otfluid-run solve --box`.
std::string box_limit_violation(const Box& box);

enum class Layout {
    relaxed,      // random points spread evenly by a few centroid iterations inside the region
    hydrostatic,  // layers stacked on the floor at their discrete hydrostatic equilibrium (docs/math.md, (H1)-(H9))
    lattice,      // the points of a square or hexagonal lattice filling each shape
    file,         // positions (and velocities) read from a CSV file or a state dump
};
inline constexpr std::array<EnumName<Layout>, 4> layout_names{{{Layout::relaxed, "relaxed"},
                                                               {Layout::hydrostatic, "hydrostatic"},
                                                               {Layout::lattice, "lattice"},
                                                               {Layout::file, "file"}}};
constexpr std::span<const EnumName<Layout>> names_of(Layout) { return layout_names; }
constexpr std::string_view kind_of(Layout) { return "layout"; }

// A fluid's initial velocity: its x and y components, each an expression in the particle's position x, y
// (muparser syntax, docs/scenes.md, "Initial velocity"); a number is an expression too. In a file a
// component is a number or a string: velocity = [0.0, -1.0] or velocity = ["-100 * x", "100 * y"].
struct VelocityDef {
    std::string x = "0.0";
    std::string y = "0.0";

    friend bool operator==(const VelocityDef&, const VelocityDef&) = default;
};

// Whether a fluid's `particles` must make its layout as given, or is rounded to the nearest count that does
// (docs/scenes.md, "Particle counts"): the "about N" mode of the hydrostatic and lattice layouts.
enum class CountRounding {
    exact,    // a count the layout cannot make is an error suggesting the nearest one that it can
    nearest,  // reading the scene replaces the count by that nearest one (round_particle_counts)
};
inline constexpr std::array<EnumName<CountRounding>, 2> count_rounding_names{
    {{CountRounding::exact, "exact"}, {CountRounding::nearest, "nearest"}}};
constexpr std::span<const EnumName<CountRounding>> names_of(CountRounding) { return count_rounding_names; }
constexpr std::string_view kind_of(CountRounding) { return "particle count rounding"; }

// [[fluid]]
struct FluidDef {
    std::string name = "water";
    double density = 1.0;
    int particles = 1000;
    CountRounding particles_rounding = CountRounding::exact;
    Layout layout = Layout::relaxed;
    LatticeKind lattice = LatticeKind::hexagonal;
    VelocityDef velocity;
    std::string file;            // layout "file": a CSV with columns x, y (optional vx, vy, fluid)
    std::vector<Shape> region;   // a union of non-overlapping shapes
    double surface_tension = 0.0;  // σ ≥ 0 in N/m (energy per length in 2D); 0: none (docs/math.md, (C1))

    double area() const;         // Σ shape areas

    friend bool operator==(const FluidDef&, const FluidDef&) = default;
};

// simulation.gravity given as expressions in the time t (muparser syntax, docs/scenes.md, "Time-dependent
// gravity"): gravity = ["0.5 * sin(4 * t)", "-9.81"] shakes a tank sideways, in the tank's frame. Empty for a
// constant gravity, DynamicsDef::gravity alone; when given, DynamicsDef::gravity is their value at t = 0,
// which the layouts, the softness and the potential energy use, and the stepper adds g(t) − g(0) as its
// body force (StepperDef::body_force) when an expression names t.
struct GravityExpressions {
    std::string x;
    std::string y;

    bool empty() const { return x.empty() && y.empty(); }
    friend bool operator==(const GravityExpressions&, const GravityExpressions&) = default;
};

// [simulation]: the stepper's own DynamicsDef (stepper.hpp: gravity, ε, dt, walls, sub-steps, the
// integrator), and how long the run is and the seed of its layouts.
struct SimulationDef : DynamicsDef {
    long steps = 200;
    double end_time = 0.0;              // > 0: the run's length in seconds, steps = round(end_time / dt)
    double softness = 0.0;              // > 0: ε follows from it, S = ε² ρ |g| / h of fluid 0 (epsilon_for_softness)
    GravityExpressions gravity_expressions;   // key simulation.gravity, when given as expressions in t
    std::uint64_t seed = 1;             // TOML integers are signed: at most 2^63 − 1 in a file

    friend bool operator==(const SimulationDef&, const SimulationDef&) = default;
};

// The displacement of [initial]'s perturbation (docs/scenes.md, "Perturbation").
enum class PerturbationShape {
    sine,       // y += a cos(2π k (x − x0) / W) sin(π (y − y0) / H), every particle
    interface,  // the solenoidal Rayleigh–Taylor eigenmode of the hydrostatic stack's interface (docs/math.md, (H8))
};
inline constexpr std::array<EnumName<PerturbationShape>, 2> perturbation_shape_names{
    {{PerturbationShape::sine, "sine"}, {PerturbationShape::interface, "interface"}}};
constexpr std::span<const EnumName<PerturbationShape>> names_of(PerturbationShape) { return perturbation_shape_names; }
constexpr std::string_view kind_of(PerturbationShape) { return "perturbation shape"; }

// What pressure [initial] starts the fluid with (docs/scenes.md, "Pressurised start").
enum class InitialPressure {
    none,  // the springs as the layout leaves them: the pressure a flow needs builds up in the first steps
    flow,  // the sites placed so that the springs hold the pressure of the velocity and gravity (docs/math.md (I6))
};
inline constexpr std::array<EnumName<InitialPressure>, 2> initial_pressure_names{
    {{InitialPressure::none, "none"}, {InitialPressure::flow, "flow"}}};
constexpr std::span<const EnumName<InitialPressure>> names_of(InitialPressure) { return initial_pressure_names; }
constexpr std::string_view kind_of(InitialPressure) { return "initial pressure"; }

// [initial]
struct InitialDef {
    int relax_iterations = 10;          // relaxed layout: centroid iterations, then as many settling solves
    double perturbation_amplitude = 0;  // a: 0 for none
    int perturbation_wavenumber = 1;    // k
    PerturbationShape perturbation_shape = PerturbationShape::sine;
    InitialPressure pressure = InitialPressure::none;

    friend bool operator==(const InitialDef&, const InitialDef&) = default;
};

// How cell boundaries are drawn in the pictures.
enum class CellEdges {
    automatic,  // drawn when cells are at least 6 pixels across on average, in a darker shade of the fluid
    always,
    never,
};
inline constexpr std::array<EnumName<CellEdges>, 3> cell_edges_names{
    {{CellEdges::automatic, "auto"}, {CellEdges::always, "always"}, {CellEdges::never, "never"}}};
constexpr std::span<const EnumName<CellEdges>> names_of(CellEdges) { return cell_edges_names; }
constexpr std::string_view kind_of(CellEdges) { return "cell edge setting"; }

// [output]: what otfluid-run writes (the library's scene layer only reads, checks and writes it back).
struct OutputDef {
    int frame_every = 4;         // frame 0 is the initial state; the final state always gets a frame
    int image_size = 512;        // longer side in pixels
    bool frames = true;
    bool gif = true;
    int dump_every = 0;          // 0: only the final state
    double frame_interval = 0.0; // > 0: seconds between frames, frame_every = round(frame_interval / dt)
    double dump_interval = 0.0;  // > 0: seconds between dumps, dump_every = round(dump_interval / dt)
    bool shade_by_speed = false;
    CellEdges cell_edges = CellEdges::automatic;
    bool vtk = false;            // each frame's cells also as VTK PolyData, with a .pvd series (ParaView)
    bool vtk_particles = false;  // each frame's particles also as a VTK point cloud, with a .pvd series
    VtkEncoding vtk_encoding = VtkEncoding::ascii;   // of both: ASCII, or appended raw binary
    bool interior_air = false;   // metrics.csv gets the interior-air columns (every step keeps its boundaries)
    RenderStyle render = RenderStyle::cells;   // frames: the cells as computed, or the fluid's outline over them

    friend bool operator==(const OutputDef&, const OutputDef&) = default;
};

struct SceneDef {
    std::string name = "scene";
    Box box;
    SimulationDef simulation;
    SolverDef solver;
    InitialDef initial;
    OutputDef output;
    std::vector<FluidDef> fluids;
    std::vector<Shape> obstacles;       // [[obstacle]]: fixed shapes the fluid flows around (otfluid/obstacles.hpp)
    std::vector<ProbeDef> probes;       // [[probe]]: metrics.csv columns (otfluid/probes.hpp)

    double fluid_volume() const;        // Σ fluid areas
    double domain_area() const;         // the box's area minus the obstacles'
    bool free_surface() const;          // fluid volume below the domain area by more than 1e-12 relative
    long particle_count() const;

    friend bool operator==(const SceneDef&, const SceneDef&) = default;
};

// One key of a scene file: its dotted name ("simulation.dt"; N and M stand for fluid and shape indices, as
// in "fluid.N.region.M.radius"), its TOML type, its default as TOML, and its limits in words.
struct SceneKey {
    std::string key;
    std::string type;
    std::string default_value;   // empty when the key is required or has no default
    std::string limits;
};
// Every key, table by table, in the order of docs/scenes.md. The reader, the checks, to_toml and
// otfluid-run's flags all work from the same list.
std::vector<SceneKey> scene_keys();

// Throws otfluid::Error if the scene is not one parse_scene would accept (same checks, for scenes built
// in code; messages name the scene instead of a file line). make_simulation calls it.
void validate_scene(const SceneDef& scene);

// `overrides` are "dotted.key=value" strings applied on top of the file (value in TOML syntax), as
// otfluid-run's --set does. Every error (syntax, unknown key, wrong type, nan/inf, out-of-range value,
// overlapping or out-of-box regions) throws otfluid::Error naming the source, line and key.
[[nodiscard]] SceneDef parse_scene(std::string_view toml_text, std::string_view source_name,
                                   std::span<const std::string> overrides = {});
// Reads a regular file of at most max_scene_file_bytes (otfluid/files.hpp).
[[nodiscard]] SceneDef load_scene(const std::filesystem::path& file, std::span<const std::string> overrides = {});
// The [solver] table alone, from "solver.key=value" overrides on its defaults, read and checked by the same
// schema as a scene's: what `otfluid-run solve` takes. Errors name the override, as parse_scene's do.
[[nodiscard]] SolverDef parse_solver(std::span<const std::string> overrides);

// An obstacle shape as the core's obstacle: a rectangle as the polygon of its corners, a polygon and a disk
// as themselves.
Obstacle obstacle_of(const Shape& shape);
// The scene's obstacles as its stepper computes them: obstacle_of each, except that with a free surface a
// disk becomes the regular polygon of disk_obstacle_sides sides with the disk's area (a cell cut by its own
// disk and an obstacle's has no closed form in otfluid/obstacles.hpp; docs/scenes.md, [[obstacle]]).
inline constexpr int disk_obstacle_sides = 128;
std::vector<Obstacle> computed_obstacles(const SceneDef& scene);

// Built-in presets (the files under scenes/, compiled in): drop (default), course, dam-break,
// two-drops, tank, rayleigh-taylor, sloshing, droplets.
std::vector<std::string> preset_names();
std::string_view preset_text(std::string_view name);  // throws otfluid::Error for an unknown name
// The leading comment of a preset's file, without the '#' marks, as one paragraph.
std::string preset_description(std::string_view name);
[[nodiscard]] SceneDef preset_scene(std::string_view name, std::span<const std::string> overrides = {});

// Each fluid with particles_rounding = "nearest" and a hydrostatic or lattice layout gets the count nearest
// to its `particles` that its layout makes (ties: the smaller; hydrostatic layers from the floor up, each
// after the ones below). Returns one line per changed count ("fluid.0.particles: 1200 -> 1224 (the nearest
// count the hydrostatic layout makes)"). parse_scene and load_scene call it, before their layout checks;
// for a scene built in code, call it before make_simulation. Throws otfluid::Error as validate_scene does
// for keys out of range.
std::vector<std::string> round_particle_counts(SceneDef& scene);

// The fully resolved scene as TOML, numbers in shortest round-trip form; parse_scene reads it back equal.
std::string to_toml(const SceneDef& scene);

// How long making the initial state took, and what did not go as planned (the run goes on).
struct SetupReport {
    double layout_ms = 0.0;             // random points and Lloyd relaxation, lattices
    double settle_ms = 0.0;             // settling relaxed fluids on their OT cells
    int settle_iterations = 0;          // settling solves that converged
    std::string warning;                // e.g. a settling solve that did not converge; empty when none
};

// The initial state and stepper definition of a scene (deterministic for a given seed): positions by the
// fluids' layouts (docs/scenes.md), zero velocities, one target area per particle (its fluid's area over
// its particle count), a fluid index per particle, the settled weights as the warm start.
struct Simulation {
    StepperDef stepper;
    State state;
    SetupReport setup;
};
[[nodiscard]] Simulation make_simulation(const SceneDef& scene);
// The stepper definition alone (what make_simulation puts in Simulation::stepper), without the layout
// work: for resuming a run from a state dump. Throws otfluid::Error if the scene does not validate.
[[nodiscard]] StepperDef make_stepper_def(const SceneDef& scene);

// The run's length in steps: round(end_time / dt) when simulation.end_time > 0 (validate_scene checks that
// it is a whole number of steps within 1e-9 relative), else simulation.steps. A scene read from TOML already
// has steps set so (docs/scenes.md, "[simulation]").
long step_count(const SimulationDef& simulation);

// The scene's gravity at time t: its gravity expressions' value (simulation.gravity_expressions), or the
// constant simulation.gravity without them. Throws otfluid::Error if an expression fails or is not finite.
Vec2 gravity_at(const SimulationDef& simulation, double t);

// The softness S = ε² ρ |g| / h of a fluid (h = sqrt(mean target area)): how far a resting particle sits
// below its cell's centroid, in cell sizes (docs/scenes.md).
double softness(const SceneDef& scene, std::size_t fluid_index);
// The ε that gives a fluid (fluid 0 by default) the softness S: sqrt(S h / (ρ |g|)), h = sqrt(its area / its
// particles). For fluid 0 it is what a scene's simulation.softness sets ε to when the scene is read, so that
// the model stays the same as the particle count changes (docs/scenes.md, "Softness"). Throws otfluid::Error
// without gravity or for an index out of range.
double epsilon_for_softness(const SceneDef& scene, double softness, std::size_t fluid_index = 0);

// Whether the scene's time step and softness lie in the region where the stability maps of
// docs/validation.md ("Where the methods fail": drop and dam-break over ω dt and S, both solvers, both
// backends) found runs stable: "" inside it, else a warning naming the fluid, its ω dt = dt / (ε √ρ) and
// S, and what the maps found there. otfluid-run prints it and runs anyway.
std::string stability_warning(const SceneDef& scene);

// The foaming regime of the scene at rest (docs/math.md (A4)), from its keys alone: h from each fluid's
// area per particle, H and L from the extent of the fluids' regions, U = 0 (otfluid-run's summary.json
// reports the regime of the first solved state, speeds and cut cells included).
FoamingRegime foaming_regime(const SceneDef& scene);

// "" unless the scene has a free surface and even its deepest fluid at rest is below the foaming threshold
// (Δp* ≥ ρ|g|H): then a warning that it foams throughout, with the regime's sentence. Part of
// stability_warning.
std::string foaming_warning(const SceneDef& scene);

}  // namespace otfluid
