// The scene schema, written once: for every TOML table, its keys, the field each key fills and the limits
// its value must meet. The reader (scene_toml.cpp), the checks (scene.cpp), the writer (to_toml) and the key
// list (scene_keys, which docs/scenes.md and otfluid-run's flags are tested against) all visit these lists.
//
//   visit_fields(def, visitor)   calls visitor(key, field, limit) for each key of def's table, in order
//
// A new key is one line here and one row in docs/scenes.md. Not installed.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "otfluid/format.hpp"
#include "otfluid/names.hpp"
#include "otfluid/scene.hpp"
#include "aggregate_fields.hpp"
#include "scene_internal.hpp"

namespace otfluid::detail {

// ---- Limits: what a value must be, said in words for messages ("must be positive") and docs ("> 0").

struct NoLimit {};
struct Finite {};
struct Positive {};
struct NonNegative {};
struct Between {
    double lo, hi;
};
struct AtLeast {
    long long minimum;
};
struct IntegerRange {
    long long lo, hi;
};
struct NotEmpty {};
// A fluid's particle count: at least 1, and at most SceneLimits::max_particles (all fluids together are
// checked against it too, in scene.cpp).
struct ParticleCount {};
struct Expressions {};  // a velocity's two components parse and evaluate (muparser)
struct BuiltIn {};      // a linear solver this build of otfluid has (ot_solver.hpp, built_in)
struct NonZero {};      // a finite vector other than [0, 0]
struct ProbeName {};    // a metrics.csv column name: letters, digits and '_', starting with a letter
struct Vertices {};     // a polygon's: at least 3 finite points (convex and counter-clockwise: scene.cpp)
struct GravityLimit {}; // finite numbers, or expressions in t whose value at t = 0 is the vector

// simulation.gravity as one key: the constant vector (DynamicsDef::gravity) and, when given, its expressions
// in t (SimulationDef::gravity_expressions), whose value at t = 0 the vector then holds.
template <class Vector, class Expressions>
struct GravityFieldOf {
    Vector& value;
    Expressions& expressions;
};
using GravityField = GravityFieldOf<Vec2, GravityExpressions>;
using ConstGravityField = GravityFieldOf<const Vec2, const GravityExpressions>;

inline std::string limit_text(NoLimit) { return ""; }
inline std::string limit_text(Finite) { return "finite"; }
inline std::string limit_text(Positive) { return "> 0"; }
inline std::string limit_text(NonNegative) { return "≥ 0"; }
inline std::string limit_text(Between b) { return "in [" + number_text(b.lo) + ", " + number_text(b.hi) + "]"; }
inline std::string limit_text(AtLeast a) { return "≥ " + std::to_string(a.minimum); }
inline std::string limit_text(IntegerRange r) {
    return r.hi == std::numeric_limits<std::int64_t>::max() ? "0 … 2⁶³ − 1"
                                                          : std::to_string(r.lo) + " … " + std::to_string(r.hi);
}
inline std::string limit_text(NotEmpty) { return "not empty"; }
inline std::string limit_text(ParticleCount) {
    return "1 … " + std::to_string(SceneLimits::max_particles) + ", all fluids together";
}
inline std::string limit_text(Expressions) { return "numbers or expressions in x, y"; }
inline std::string limit_text(BuiltIn) { return ""; }   // the key list shows the choices instead
inline std::string limit_text(NonZero) { return "finite, not [0, 0]"; }
inline std::string limit_text(ProbeName) { return "letters, digits and _, from a letter"; }
inline std::string limit_text(Vertices) { return "at least 3, finite, convex, counter-clockwise"; }
inline std::string limit_text(GravityLimit) { return "finite numbers, or expressions in t"; }

template <class T>
std::string violation(const T&, NoLimit) { return {}; }
inline std::string violation(double v, Finite) { return std::isfinite(v) ? "" : "must be finite"; }
inline std::string violation(Vec2 v, Finite) { return std::isfinite(v.x) && std::isfinite(v.y) ? "" : "must be finite"; }
inline std::string violation(double v, Positive) {
    if (!std::isfinite(v)) return "must be finite";
    return v > 0.0 ? "" : "must be positive";
}
inline std::string violation(double v, NonNegative) {
    if (!std::isfinite(v)) return "must be finite";
    return v >= 0.0 ? "" : "must not be negative";
}
inline std::string violation(double v, Between b) {
    if (!std::isfinite(v)) return "must be finite";
    return v >= b.lo && v <= b.hi ? "" : "must lie in [" + number_text(b.lo) + ", " + number_text(b.hi) + "]";
}
template <std::integral T>
std::string violation(T v, AtLeast a) {
    return static_cast<long long>(v) >= a.minimum ? "" : "must be at least " + std::to_string(a.minimum);
}
template <std::integral T>
std::string violation(T v, IntegerRange r) {
    const bool inside = std::is_signed_v<T> ? static_cast<long long>(v) >= r.lo && static_cast<long long>(v) <= r.hi
                                            : static_cast<unsigned long long>(v) <= static_cast<unsigned long long>(r.hi);
    return inside ? "" : "must lie in [" + std::to_string(r.lo) + ", " + std::to_string(r.hi) + "]";
}
inline std::string violation(const std::string& v, NotEmpty) { return v.empty() ? "must not be empty" : ""; }
// The message of a particle count above the maximum, with what it would cost.
inline std::string too_many_particles(long long count) {
    return "more than the " + std::to_string(SceneLimits::max_particles) + " particles otfluid runs (a run needs about " +
           rounded_text(SceneLimits::bytes_per_particle / 1e3, 2) + " kB per particle: about " +
           rounded_text(static_cast<double>(count) * SceneLimits::bytes_per_particle / 1e9, 2) + " GB for " +
           std::to_string(count) + ")";
}
template <std::integral T>
std::string violation(T v, ParticleCount) {
    if (v < 1) return "must be at least 1";
    return static_cast<long long>(v) > SceneLimits::max_particles ? too_many_particles(v) : "";
}
inline std::string violation(const VelocityDef& v, Expressions) { return velocity_error(v); }
inline std::string violation(const ConstGravityField& g, GravityLimit) {
    if (!std::isfinite(g.value.x) || !std::isfinite(g.value.y)) return "must be finite";
    if (g.expressions.empty()) return {};
    if (std::string why = gravity_error(g.expressions); !why.empty()) return why;
    const Vec2 g0 = evaluate_gravity(g.expressions, 0.0);
    if (g0.x != g.value.x || g0.y != g.value.y)
        return "the vector " + vec_text(g.value) + " is not the expressions' value at t = 0, " + vec_text(g0) +
               " (set simulation.gravity to it: gravity_at(simulation, 0))";
    return {};
}
inline std::string violation(NewtonLinearSolver v, BuiltIn) { return not_built_in_reason(v); }
inline std::string violation(Vec2 v, NonZero) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y)) return "must be finite";
    return v.x != 0.0 || v.y != 0.0 ? "" : "must not be [0, 0]";
}
inline std::string violation(const std::vector<Vec2>& v, Vertices) {
    if (v.size() < 3) return "a polygon needs at least 3 vertices, it has " + std::to_string(v.size());
    for (const Vec2 p : v)
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "must be finite";
    return "";
}
inline std::string violation(const std::string& v, ProbeName) {
    const auto word = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'; };
    const bool letter_first = !v.empty() && ((v[0] >= 'a' && v[0] <= 'z') || (v[0] >= 'A' && v[0] <= 'Z'));
    if (!letter_first || v.size() > 64 || !std::all_of(v.begin(), v.end(), word))
        return "must be a column name: up to 64 letters, digits and _, starting with a letter";
    return "";
}

// ---- Values as TOML text (the writer, messages, the key list's defaults and types).

inline std::string toml_value(double v) { return format_number(v); }
template <std::integral T>
std::string toml_value(T v) { return std::to_string(v); }
inline std::string toml_value(bool v) { return v ? "true" : "false"; }
inline std::string toml_value(const std::string& v) { return quoted_string(v); }
inline std::string toml_value(Vec2 v) { return vec_text(v); }
inline std::string toml_value(const std::vector<Vec2>& points) {
    std::string text = "[";
    for (std::size_t k = 0; k < points.size(); ++k) text += (k ? ", " : "") + vec_text(points[k]);
    return text + "]";
}
template <NamedEnum E>
std::string toml_value(E v) { return quoted_string(to_string(v)); }
// A component that reads back as the same number is written as one, any other as a string.
std::string velocity_component_text(const std::string& component);
inline std::string toml_value(const VelocityDef& v) {
    return pair_text(velocity_component_text(v.x), velocity_component_text(v.y));
}
// Expressions are written as strings, both, so that they read back as expressions.
inline std::string toml_value(const ConstGravityField& g) {
    if (g.expressions.empty()) return vec_text(g.value);
    return pair_text(quoted_string(g.expressions.x), quoted_string(g.expressions.y));
}

inline std::string toml_type(double) { return "float"; }
template <std::integral T>
std::string toml_type(T) { return "integer"; }
inline std::string toml_type(bool) { return "boolean"; }
inline std::string toml_type(const std::string&) { return "string"; }
inline std::string toml_type(Vec2) { return "[x, y]"; }
inline std::string toml_type(const std::vector<Vec2>&) { return "array of [x, y]"; }
inline std::string toml_type(const VelocityDef&) { return "[x, y]"; }
inline std::string toml_type(const ConstGravityField&) { return "[x, y]"; }
template <NamedEnum E>
std::string toml_type(E) { return "string"; }

template <class T>
std::string choices_text(const T&) {
    if constexpr (NamedEnum<T>) return names_text<T>();
    else return {};
}

template <class Def, class Plain>
concept DefOf = std::same_as<std::remove_const_t<Def>, Plain>;

// ---- The tables.

template <class Def, class Visitor>
    requires DefOf<Def, Box>
void visit_fields(Def& d, Visitor&& v) {
    v("min", d.min, Finite{});
    v("max", d.max, Finite{});
}

// The stepper's part of [simulation] (DynamicsDef): every field once, which the static_assert below checks.
template <class Def, class Visitor>
    requires DefOf<Def, DynamicsDef>
constexpr void visit_fields(Def& d, Visitor&& v) {
    v("gravity", d.gravity, Finite{});
    v("epsilon", d.epsilon, Positive{});
    v("dt", d.dt, Positive{});
    v("restitution", d.restitution, Between{0.0, 1.0});
    v("max_cfl", d.max_cfl, NonNegative{});
    v("integrator", d.integrator, NoLimit{});
    v("adaptive", d.adaptive, NoLimit{});
    v("max_relative_move", d.max_relative_move, Positive{});
}
constexpr std::size_t schema_field_count(DynamicsDef d) {
    std::size_t count = 0;
    visit_fields(d, [&](auto&&...) { ++count; });
    return count;
}
static_assert(aggregate_field_count<DynamicsDef>() == schema_field_count(DynamicsDef{}),
              "every field of otfluid::DynamicsDef (stepper.hpp) must be a [simulation] key here: the scene's "
              "table is the stepper's definition");

template <class Def, class Visitor>
    requires DefOf<Def, SimulationDef>
void visit_fields(Def& d, Visitor&& v) {
    using Dynamics = std::conditional_t<std::is_const_v<Def>, const DynamicsDef, DynamicsDef>;
    // simulation.gravity is the vector with its expressions in t (GravityField), the other keys the stepper's.
    visit_fields(static_cast<Dynamics&>(d), [&](std::string_view key, auto& field, const auto& limit) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(field)>, Vec2>) {
            if (key == "gravity") {
                std::conditional_t<std::is_const_v<Def>, ConstGravityField, GravityField> gravity{d.gravity,
                                                                                               d.gravity_expressions};
                v(key, gravity, GravityLimit{});
                return;
            }
        }
        v(key, field, limit);
    });
    v("steps", d.steps, AtLeast{0});
    v("end_time", d.end_time, NonNegative{});
    v("softness", d.softness, NonNegative{});
    v("seed", d.seed, IntegerRange{0, std::numeric_limits<std::int64_t>::max()});
}

template <class Def, class Visitor>
    requires DefOf<Def, SolverDef>
void visit_fields(Def& d, Visitor&& v) {
    v("method", d.method, NoLimit{});
    v("backend", d.backend, NoLimit{});
    v("tolerance", d.tolerance, Positive{});
    v("max_evaluations", d.max_evaluations, AtLeast{1});
    v("linear_solver", d.linear_solver, BuiltIn{});
    v("line_search", d.line_search, NoLimit{});
    v("lbfgs_memory", d.lbfgs_memory, IntegerRange{1, 1000});
}

template <class Def, class Visitor>
    requires DefOf<Def, InitialDef>
void visit_fields(Def& d, Visitor&& v) {
    v("relax_iterations", d.relax_iterations, IntegerRange{0, 1000});
    v("perturbation_amplitude", d.perturbation_amplitude, Finite{});
    v("perturbation_wavenumber", d.perturbation_wavenumber, AtLeast{0});
    v("perturbation_shape", d.perturbation_shape, NoLimit{});
    v("pressure", d.pressure, NoLimit{});
}

template <class Def, class Visitor>
    requires DefOf<Def, OutputDef>
void visit_fields(Def& d, Visitor&& v) {
    v("frame_every", d.frame_every, AtLeast{1});
    v("image_size", d.image_size, IntegerRange{16, 8192});
    v("frames", d.frames, NoLimit{});
    v("gif", d.gif, NoLimit{});
    v("dump_every", d.dump_every, AtLeast{0});
    v("shade_by_speed", d.shade_by_speed, NoLimit{});
    v("cell_edges", d.cell_edges, NoLimit{});
    v("vtk", d.vtk, NoLimit{});
    v("vtk_particles", d.vtk_particles, NoLimit{});
    v("vtk_encoding", d.vtk_encoding, NoLimit{});
    v("interior_air", d.interior_air, NoLimit{});
    v("render", d.render, NoLimit{});
    v("frame_interval", d.frame_interval, NonNegative{});
    v("dump_interval", d.dump_interval, NonNegative{});
}

// A fluid's own keys; its `region` (an array of shapes) is read, checked and written apart.
template <class Def, class Visitor>
    requires DefOf<Def, FluidDef>
void visit_fields(Def& d, Visitor&& v) {
    v("name", d.name, NotEmpty{});
    v("density", d.density, Positive{});
    v("particles", d.particles, ParticleCount{});
    v("particles_rounding", d.particles_rounding, NoLimit{});
    v("layout", d.layout, NoLimit{});
    v("lattice", d.lattice, NoLimit{});
    v("velocity", d.velocity, Expressions{});
    v("file", d.file, NoLimit{});
    v("surface_tension", d.surface_tension, NonNegative{});
}

// A shape's keys besides `shape` (its kind), which depend on the kind.
template <class Def, class Visitor>
    requires DefOf<Def, Shape>
void visit_fields(Def& d, Visitor&& v) {
    if (d.kind == Shape::Kind::disk) {
        v("centre", d.centre, Finite{});
        v("radius", d.radius, Positive{});
    } else if (d.kind == Shape::Kind::rectangle) {
        v("min", d.rectangle.min, Finite{});
        v("max", d.rectangle.max, Finite{});
    } else {
        v("vertices", d.vertices, Vertices{});
    }
}

// A probe's keys besides `kind`, which depend on the kind ([[probe]], otfluid/probes.hpp).
template <class Def, class Visitor>
    requires DefOf<Def, ProbeDef>
void visit_fields(Def& d, Visitor&& v) {
    v("name", d.name, ProbeName{});
    switch (d.kind) {
        case ProbeKind::front: v("direction", d.direction, NonZero{}); break;
        case ProbeKind::height: v("station", d.station, Finite{}); break;
        case ProbeKind::pressure: v("point", d.point, Finite{}); break;
        case ProbeKind::wall_force: v("wall", d.wall, NoLimit{}); break;
        case ProbeKind::obstacle_force: v("obstacle", d.obstacle, AtLeast{0}); break;
    }
}

// The scene's tables in file order, each with its name: visitor(table_name, def).
template <class Scene, class Visitor>
    requires DefOf<Scene, SceneDef>
void visit_tables(Scene& s, Visitor&& v) {
    v("box", s.box);
    v("simulation", s.simulation);
    v("solver", s.solver);
    v("initial", s.initial);
    v("output", s.output);
}

// The key names of a table, in order.
template <class Def>
std::vector<std::string> key_names(const Def& def) {
    std::vector<std::string> names;
    visit_fields(def, [&](std::string_view key, const auto&, const auto&) { names.emplace_back(key); });
    return names;
}

// Every key of one table against its limit; throws otfluid::Error "where: table.key = value: why". The
// scene's checks and parse_solver (otfluid-run solve) both go through it.
template <class Def>
void validate_fields(std::string_view prefix, const Def& def, const KeyLocator& where) {
    visit_fields(def, [&](std::string_view key, const auto& value, const auto& limit) {
        const std::string why = violation(value, limit);
        if (why.empty()) return;
        const std::string dotted_key = dotted(prefix, key);
        throw Error(where(dotted_key) + ": " + dotted_key + " = " + elided(toml_value(value)) + ": " + why);
    });
}

}  // namespace otfluid::detail
