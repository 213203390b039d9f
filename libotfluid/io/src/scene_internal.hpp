// What the parts of the scene layer share: scene_schema.hpp (the keys), scene_text.cpp (key and number
// text), scene.cpp (checks, simulation), scene_toml.cpp (reading and writing TOML, presets),
// scene_layout.cpp (the layouts' checks and file layout) and scene_hydrostatic.cpp (the scene's stack).
// The layouts themselves are the core's (otfluid/initial_state.hpp). Not installed.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/initial_state.hpp"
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

// "fluid.F" and "fluid.F.region.S": the keys of a fluid and of one of its shapes.
std::string fluid_key(std::size_t fluid);
std::string shape_key(std::size_t fluid, std::size_t shape);

// Every check of the layouts (scene_layout.cpp) that needs no file and builds nothing: lattice counts,
// the hydrostatic stack's plan, the perturbation. Throws otfluid::Error starting with where(key).
void check_layouts(const SceneDef& scene, const KeyLocator& where);

// The hydrostatic stack of the scene's hydrostatic fluids (scene_hydrostatic.cpp): the core's inputs,
// its layers in fluid order (`fluids` maps a layer to its fluid).
struct SceneStack {
    HydrostaticDef def;
    std::vector<std::size_t> fluids;
};
// Throws otfluid::Error at where(key) for the key-level conditions (one rectangle per layer, one lattice).
SceneStack scene_stack(const SceneDef& scene, const KeyLocator& where);
// An InitialStateError of the core as an otfluid::Error naming the key: fluid.F.region.S, fluid.F.particles,
// fluid.F.layout (softness), simulation.gravity, initial.perturbation_*; `fluids` maps layers to fluids
// (empty: the layer is the fluid). With `value`, the message reads "key = value: reason".
[[noreturn]] void throw_at_key(const InitialStateError& error, std::span<const std::size_t> fluids,
                               const KeyLocator& where, const std::string& value = "");

// Particles read from a file (layout "file"): positions, and velocities when the file has vx, vy.
struct FileParticles {
    std::vector<Vec2> positions;
    std::vector<Vec2> velocities;
};
// The file layout of fluid `fluid_index` (docs/scenes.md, "File"): its rows (those of its fluid index when
// the file has a `fluid` column); throws otfluid::Error at fluid.F.file naming the file, line and value.
// Only make_simulation calls it: checking a scene reads no file.
FileParticles file_layout(const SceneDef& scene, std::size_t fluid_index, const KeyLocator& where);

// Every range and geometry check of docs/scenes.md; the types were checked by whoever built the scene.
// validate_keys is all but the layouts' own checks (check_layouts), which validate_scene adds.
void validate_keys(const SceneDef& scene, const KeyLocator& where);
void validate_scene(const SceneDef& scene, const KeyLocator& where);
// round_particle_counts, after validate_keys; `where` names the scene's keys in messages.
std::vector<std::string> round_particle_counts(SceneDef& scene, const KeyLocator& where);

// Text the user gave, cut to its first 100 characters and its length for a message (scene_toml.cpp).
std::string elided(std::string_view text);
// The step counts a scene may also give in seconds of simulation.dt (docs/scenes.md): the run's length and
// the output intervals, each visitor(count_key, count, seconds_key, seconds).
template <class Scene, class Visitor>
void visit_timed_counts(Scene& scene, Visitor&& v) {
    v("simulation.steps", scene.simulation.steps, "simulation.end_time", scene.simulation.end_time);
    v("output.frame_every", scene.output.frame_every, "output.frame_interval", scene.output.frame_interval);
    v("output.dump_every", scene.output.dump_every, "output.dump_interval", scene.output.dump_interval);
}
// round(seconds / dt), or −1 when that is not a finite count below 9e15.
long long whole_steps(double seconds, double dt);
// Seconds (a timed count's, seconds_key) against dt: "" when 0 or a whole number of steps, at most
// max_steps, within 1e-9 relative, else why not, starting with the value.
std::string whole_steps_error(double seconds, double dt, std::string_view seconds_key, long long max_steps);
// "disagrees with seconds_key = … s (N steps of dt = …): give one of them".
std::string disagreement(std::string_view seconds_key, double seconds, double dt);
// A timed count of a scene read from a file, given as a count or in seconds (> 0) or both: the one given later
// wins, an override (--set, --steps) over the file (the count winning clears the seconds); given at the same
// level, they must agree. `*_given`: 0 not given, 1 in the file, 2 by an override. Returns the count; throws
// otfluid::Error naming the key.
long long resolve_timed_count(long long count, double& seconds, double dt, int count_given, int seconds_given,
                              std::string_view count_key, std::string_view seconds_key, long long max_count,
                              const KeyLocator& where);
// simulation.epsilon from simulation.softness (> 0), by the same rule: the one given later wins (epsilon
// winning clears softness); given at the same level they must agree. After the keys are checked.
void resolve_epsilon(SceneDef& scene, int epsilon_given, int softness_given, const KeyLocator& where);
// A softness (> 0) needs gravity and the ε it gives (epsilon_for_softness); validate_scene checks it.
void check_softness(const SceneDef& scene, const KeyLocator& where);
// No fluid softer than SceneLimits::max_softness: such a fluid sinks through its cells (docs/scenes.md,
// "Softness"); the message gives the ε of S = 0.1. After resolve_epsilon.
void check_stiffness(const SceneDef& scene, const KeyLocator& where);

// Why a velocity's expressions cannot be evaluated (empty, or muparser's reason), or "" when they can.
std::string velocity_error(const VelocityDef& velocity);
// Why simulation.gravity's expressions in t cannot be evaluated (or name x or y, or are not finite at
// t = 0), or "" when they can or there are none.
std::string gravity_error(const GravityExpressions& gravity);
// Whether an expression names t: a gravity that does not is constant, and the stepper gets no body force.
bool depends_on_time(const GravityExpressions& gravity);
// g(t); throws otfluid::Error if an expression fails.
Vec2 evaluate_gravity(const GravityExpressions& gravity, double t);
// The stepper's body force of a time-dependent gravity: g(t) − constant_part for every particle.
BodyForce gravity_change(const GravityExpressions& gravity, Vec2 constant_part);

// simulation.gravity from its expressions (when given): their value at t = 0. Throws otfluid::Error at the key
// when they cannot be evaluated.
void resolve_gravity(SceneDef& scene, const KeyLocator& where);

// The velocity at each position; throws otfluid::Error starting with `where` (the key and its value) when
// an expression fails or gives a value that is not finite.
std::vector<Vec2> evaluate_velocity(const VelocityDef& velocity, std::span<const Vec2> positions,
                                    const std::string& where);

}  // namespace otfluid::detail
