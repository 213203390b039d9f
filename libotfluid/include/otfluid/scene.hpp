// Scenes as data: a SceneDef (read from TOML, built in code, or a built-in preset) and the initial state
// it makes. Shared by the tests, the benchmarks and otfluid-run. Keys: docs/scenes.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/stepper.hpp"

namespace otfluid {

struct Shape {
    enum class Kind { disk, rectangle };
    Kind kind = Kind::disk;
    Vec2 centre{0.5, 0.5};   // disk
    double radius = 0.1;     // disk
    Box rectangle;           // rectangle

    double area() const;
    bool contains(Vec2 p) const;  // closed: the boundary belongs to the shape
    Box bounds() const;

    // Compares the fields the kind uses (a rectangle's centre and radius are ignored, and so on).
    friend bool operator==(const Shape& a, const Shape& b);
};

enum class Layout {
    relaxed,      // random points spread evenly by a few centroid iterations inside the region
    hydrostatic,  // a layer on the floor at its discrete hydrostatic equilibrium (docs/math.md, eq. (H1)-(H4))
};

struct FluidDef {
    std::string name = "water";
    double density = 1.0;
    std::vector<Shape> region;   // a union of non-overlapping shapes
    int particles = 1000;
    Layout layout = Layout::relaxed;

    double area() const;         // Σ shape areas

    friend bool operator==(const FluidDef&, const FluidDef&) = default;
};

struct OutputDef {
    int frame_every = 4;         // frame 0 is the initial state
    int image_size = 512;        // longer side in pixels
    bool frames = true;
    bool gif = true;
    int dump_every = 0;          // 0: only the final state
    bool shade_by_speed = false;
    bool cell_edges = true;

    friend bool operator==(const OutputDef&, const OutputDef&) = default;
};

struct SceneDef {
    std::string name = "scene";
    Box box;
    Vec2 gravity{0.0, -9.81};
    double epsilon = 0.01;
    double dt = 0.002;
    long steps = 200;
    double restitution = 0.5;
    OtMethod solver = OtMethod::newton;
    DiagramBackend diagram = DiagramBackend::cgal;
    double tolerance = 1e-6;
    int max_evaluations = 500;
    std::uint64_t seed = 1;             // TOML integers are signed: at most 2^63 − 1 in a file
    int relax_iterations = 10;          // relaxed layout: centroid iterations
    double perturbation_amplitude = 0;  // vertical displacement a cos(2π k x / W) sin(π (y − y0) / H)
    int perturbation_wavenumber = 1;
    OutputDef output;
    std::vector<FluidDef> fluids;

    double fluid_volume() const;        // Σ fluid areas
    bool free_surface() const;          // fluid volume below the box area by more than 1e-12 relative
    long particle_count() const;

    friend bool operator==(const SceneDef&, const SceneDef&) = default;
};

// Throws otfluid::Error if the scene is not one parse_scene would accept (same checks, for scenes built
// in code; messages name the scene instead of a file line). make_simulation calls it.
void validate_scene(const SceneDef& scene);

// `overrides` are "dotted.key=value" strings applied on top of the file (value in TOML syntax), as
// otfluid-run's --set does. Every error (syntax, unknown key, wrong type, nan/inf, out-of-range value,
// overlapping or out-of-box regions) throws otfluid::Error naming the source, line and key.
SceneDef parse_scene(std::string_view toml_text, std::string_view source_name,
                     std::span<const std::string> overrides = {});
SceneDef load_scene(const std::filesystem::path& file, std::span<const std::string> overrides = {});

// Built-in presets (the files under scenes/, compiled in): drop (default), course, dam-break,
// two-drops, tank, rayleigh-taylor.
std::vector<std::string> preset_names();
std::string_view preset_text(std::string_view name);  // throws otfluid::Error for an unknown name
SceneDef preset_scene(std::string_view name, std::span<const std::string> overrides = {});

// The fully resolved scene as TOML, numbers in shortest round-trip form; parse_scene reads it back equal.
std::string to_toml(const SceneDef& scene);

// The initial state and stepper definition of a scene (deterministic for a given seed): positions by the
// fluids' layouts (docs/scenes.md), zero velocities, one target area per particle (its fluid's area over
// its particle count), a fluid index per particle only when there are several fluids, no weights.
struct Simulation {
    StepperDef stepper;
    State state;
};
Simulation make_simulation(const SceneDef& scene);

// The softness S = ε² ρ |g| / h of a fluid (h = sqrt(mean target area)): how far a resting particle sits
// below its cell's centroid, in cell sizes (docs/scenes.md).
double softness(const SceneDef& scene, std::size_t fluid_index);

}  // namespace otfluid
