// Scene checks, the key list and the simulation a scene makes. Reading and writing TOML is in
// scene_toml.cpp, the layouts' checks and the file layout in scene_layout.cpp, the scene's hydrostatic
// stack in scene_hydrostatic.cpp, the layouts themselves in the core (otfluid/initial_state.hpp), the keys
// and their limits in scene_schema.hpp (listed in docs/scenes.md). Checking builds nothing and reads no
// file; only make_simulation does.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/initial_state.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/surface_tension.hpp"
#include "scene_internal.hpp"
#include "scene_schema.hpp"

namespace otfluid {

std::string box_limit_violation(const Box& box) {
    // Power diagrams square distances and integrate their squares over cells (second moments, ~ side⁴):
    // corners beyond ±1e50 or sides below 1e-50 would overflow or underflow them. Sides below 1e-6 of the
    // corners' magnitude would leave positions in the box too few distinct doubles.
    const double largest = std::max({std::abs(box.min.x), std::abs(box.min.y), std::abs(box.max.x), std::abs(box.max.y)});
    const double side = std::min(box.width(), box.height());
    if (!(largest <= SceneLimits::max_coordinate))
        return "its corners must lie within ±" + number_text(SceneLimits::max_coordinate);
    if (!(side >= SceneLimits::min_side) || !(side >= SceneLimits::min_relative_side * largest))
        return "its sides must be at least " + number_text(SceneLimits::min_side) + " long and at least " +
               number_text(SceneLimits::min_relative_side) + " of its largest corner coordinate (" +
               detail::format_number(largest) + ")";
    return {};
}

double FluidDef::area() const {
    double sum = 0.0;
    for (const Shape& shape : region) sum += shape.area();
    return sum;
}

double SceneDef::fluid_volume() const {
    double sum = 0.0;
    for (const FluidDef& fluid : fluids) sum += fluid.area();
    return sum;
}

double SceneDef::domain_area() const {
    double area = box.area();
    for (const Shape& obstacle : obstacles) area -= obstacle.area();
    return area;
}

bool SceneDef::free_surface() const { return fluid_volume() < domain_area() * (1.0 - 1e-12); }

Obstacle obstacle_of(const Shape& shape) {
    switch (shape.kind) {
        case Shape::Kind::disk: return Obstacle::disk(shape.centre, shape.radius);
        case Shape::Kind::rectangle: return Obstacle::rectangle(shape.rectangle);
        case Shape::Kind::polygon: return Obstacle::polygon(shape.vertices);
    }
    return Obstacle::rectangle(shape.rectangle);
}

std::vector<Obstacle> computed_obstacles(const SceneDef& scene) {
    std::vector<Obstacle> obstacles;
    const bool free_surface = scene.free_surface();
    for (const Shape& shape : scene.obstacles) {
        if (shape.kind != Shape::Kind::disk || !free_surface) {
            obstacles.push_back(obstacle_of(shape));
            continue;
        }
        // n sides of circumradius ρ hold n ρ² sin(2π/n) / 2 = π r².
        const int n = disk_obstacle_sides;
        const double turn = 2.0 * std::numbers::pi / n;
        const double circumradius = shape.radius * std::sqrt(2.0 * std::numbers::pi / (n * std::sin(turn)));
        std::vector<Vec2> vertices;
        for (int k = 0; k < n; ++k)
            vertices.push_back(shape.centre + circumradius * Vec2{std::cos(k * turn), std::sin(k * turn)});
        obstacles.push_back(Obstacle::polygon(std::move(vertices)));
    }
    return obstacles;
}

long SceneDef::particle_count() const {
    long sum = 0;
    for (const FluidDef& fluid : fluids) sum += fluid.particles;
    return sum;
}

namespace {
// A fluid's mean cell side h = sqrt(area / particles), the length its softness is measured in.
double cell_size_of(const FluidDef& fluid) { return std::sqrt(fluid.area() / static_cast<double>(fluid.particles)); }
}  // namespace

namespace detail {

namespace {

std::string shape_text(const Shape& shape) {
    if (shape.kind == Shape::Kind::disk)
        return "disk (centre " + vec_text(shape.centre) + ", radius " + format_number(shape.radius) + ")";
    if (shape.kind == Shape::Kind::polygon)
        return "polygon of " + std::to_string(shape.vertices.size()) + " vertices" +
               (shape.vertices.empty() ? std::string() : " from " + vec_text(shape.vertices.front()));
    return "rectangle " + vec_text(shape.rectangle.min) + "–" + vec_text(shape.rectangle.max);
}

// Checks one scene against the limits of the schema and docs/scenes.md; every message starts with where(key).
class Checker {
public:
    Checker(const SceneDef& scene, const KeyLocator& where) : scene_(scene), where_(where) {}

    void run() const {
        visit_tables(scene_, [&](std::string_view table, const auto& def) { check_table(table, def); });
        check_box();
        check_timed_counts();
        check_obstacles();
        check_fluids();
        check_fluids_clear_of_obstacles();
        check_probes();
        check_initial_pressure();
    }

private:
    [[noreturn]] void fail(std::string_view key, const std::string& value, std::string_view message) const {
        throw Error(where_(key) + ": " + std::string(key) + " = " + elided(value) + ": " + std::string(message));
    }
    [[noreturn]] void fail_about(std::string_view key, std::string_view message) const {
        throw Error(where_(key) + ": " + std::string(key) + ": " + std::string(message));
    }

    template <class Def>
    void check_table(std::string_view prefix, const Def& def) const { validate_fields(prefix, def, where_); }

    double tolerance() const { return 1e-12 * std::max(scene_.box.width(), scene_.box.height()); }

    void check_box() const {
        const Box& box = scene_.box;
        if (!(box.width() > 0.0) || !(box.height() > 0.0))
            fail("box", vec_text(box.min) + "–" + vec_text(box.max), "empty or inverted box: max must exceed min in x and y");
        // Finite corners can still be a box whose width or area overflows: nothing could be computed in it.
        if (!std::isfinite(box.width()) || !std::isfinite(box.height()) || !std::isfinite(box.area()))
            fail("box", vec_text(box.min) + "–" + vec_text(box.max),
                 "its width, height or area (" + rounded_text(box.area()) + ") overflows a double");
        if (const std::string why = box_limit_violation(box); !why.empty())
            fail("box", vec_text(box.min) + "–" + vec_text(box.max), why);
    }

    void check_fluids() const {
        if (scene_.fluids.empty()) fail_about("fluid", "a scene needs at least one [[fluid]]");
        for (std::size_t f = 0; f < scene_.fluids.size(); ++f) check_fluid(f);
        if (scene_.particle_count() > SceneLimits::max_particles)
            fail_about("fluid", "the fluids have " + std::to_string(scene_.particle_count()) + " particles in all: " +
                                    too_many_particles(scene_.particle_count()));
        check_overlaps();
        const double volume = scene_.fluid_volume();
        const double box_area = scene_.domain_area();
        if (volume > box_area * (1.0 + 1e-12))
            fail_about("fluid", "the fluids' total area " + format_number(volume) + " exceeds the box area " +
                                    format_number(box_area) +
                                    (scene_.obstacles.empty() ? std::string() : " less the obstacles'"));
    }

    // A fluid's keys, shapes and layout key by key (the layouts' own checks: check_layouts).
    void check_fluid(std::size_t f) const {
        const FluidDef& fluid = scene_.fluids[f];
        const std::string key = fluid_key(f);
        check_table(key, fluid);
        if (fluid.region.empty()) fail_about(dotted(key, "region"), "a fluid needs at least one shape");
        for (std::size_t s = 0; s < fluid.region.size(); ++s) check_shape(f, s);
        // Cells far below the box's size cannot be resolved (nor laid out) in its coordinates.
        const double cell = cell_size_of(fluid);
        const double box_size = std::max(scene_.box.width(), scene_.box.height());
        if (!(cell >= SceneLimits::min_relative_cell * box_size))
            fail(dotted(key, "particles"), std::to_string(fluid.particles),
                 "too many for the fluid's area " + format_number(fluid.area()) + ": the mean cell side " +
                     rounded_text(cell) + " must be at least " + number_text(SceneLimits::min_relative_cell) +
                     " of the box's size " + format_number(box_size));
        if (!fluid.file.empty() && fluid.layout != Layout::file)
            fail(dotted(key, "file"), toml_value(fluid.file),
                 "only layout = \"file\" reads a file (this fluid's layout is " + toml_value(fluid.layout) + ")");
        if (fluid.layout == Layout::file && fluid.file.empty())
            fail(dotted(key, "file"), toml_value(fluid.file), "layout = \"file\" needs the file to read the particles from");
        // Surface tension is an energy of the free surface (docs/math.md, (C1)): a fluid that fills the box has none.
        if (fluid.surface_tension > 0.0 && !scene_.free_surface())
            fail(dotted(key, "surface_tension"), format_number(fluid.surface_tension),
                 "surface tension needs a free surface, but the fluids fill the box; leave air (a fluid volume below "
                 "the box's) or set it to 0");
        if (fluid.surface_tension > 0.0 && !scene_.obstacles.empty())
            fail(dotted(key, "surface_tension"), format_number(fluid.surface_tension),
                 "surface tension cannot be combined with [[obstacle]] yet; remove the obstacles or set it to 0");
        if (fluid.layout == Layout::hydrostatic || fluid.layout == Layout::file) return;
        const std::vector<int> counts = particles_per_shape(fluid.region, fluid.particles);
        for (std::size_t s = 0; s < counts.size(); ++s)
            if (counts[s] == 0)
                fail(dotted(key, "particles"), std::to_string(fluid.particles),
                     "too few: shape " + shape_key(f, s) + " gets none when the particles are shared by area");
    }

    std::string shape_name(std::size_t f, std::size_t s) const {
        return "the " + shape_text(scene_.fluids[f].region[s]) + " of fluid \"" + scene_.fluids[f].name + "\"";
    }

    void check_shape(std::size_t f, std::size_t s) const {
        const Shape& shape = scene_.fluids[f].region[s];
        const std::string key = shape_key(f, s);
        check_table(key, shape);
        if (shape.kind == Shape::Kind::rectangle &&
            (!(shape.rectangle.width() > 0.0) || !(shape.rectangle.height() > 0.0)))
            fail_about(key, "empty or inverted rectangle " + vec_text(shape.rectangle.min) + "–" +
                                vec_text(shape.rectangle.max));
        if (shape.kind == Shape::Kind::polygon)
            if (const std::string why = obstacle_violation(obstacle_of(shape), scene_.box, tolerance()); !why.empty())
                fail_about(key, "the " + shape_text(shape) + ": " + why);
        // An area that underflows to 0 or overflows to infinity (a radius of 1e-200 or 1e200) could not
        // share particles by area, nor be filled by them.
        const double area = shape.area();
        if (!(area > 0.0) || !std::isfinite(area))
            fail_about(key, shape_name(f, s) + " has area " + rounded_text(area) +
                                ", which a double cannot hold as a positive finite number");
        const Box bounds = shape.bounds();
        const Box& box = scene_.box;
        const double t = tolerance();
        if (bounds.min.x < box.min.x - t || bounds.min.y < box.min.y - t || bounds.max.x > box.max.x + t ||
            bounds.max.y > box.max.y + t)
            fail_about(key, shape_name(f, s) + " is not inside the box " + vec_text(box.min) + "–" + vec_text(box.max));
    }

    // Overlap means more than a rounding error of common depth: touching shapes are allowed.
    bool overlap(const Shape& a, const Shape& b) const {
        const double t = tolerance();
        if (a.kind == Shape::Kind::polygon || b.kind == Shape::Kind::polygon)
            return obstacles_overlap(obstacle_of(a), obstacle_of(b), t);
        if (a.kind == Shape::Kind::disk && b.kind == Shape::Kind::disk)
            return a.radius + b.radius - norm(a.centre - b.centre) > t;
        if (a.kind == Shape::Kind::rectangle && b.kind == Shape::Kind::rectangle) {
            const Box& p = a.rectangle;
            const Box& q = b.rectangle;
            return std::min(p.max.x, q.max.x) - std::max(p.min.x, q.min.x) > t &&
                   std::min(p.max.y, q.max.y) - std::max(p.min.y, q.min.y) > t;
        }
        const Shape& disk = a.kind == Shape::Kind::disk ? a : b;
        const Box& rectangle = a.kind == Shape::Kind::disk ? b.rectangle : a.rectangle;
        const Vec2 nearest{std::clamp(disk.centre.x, rectangle.min.x, rectangle.max.x),
                           std::clamp(disk.centre.y, rectangle.min.y, rectangle.max.y)};
        return disk.radius - norm(disk.centre - nearest) > t;
    }

    void check_overlaps() const {
        struct Ref {
            std::size_t fluid;
            std::size_t shape;
        };
        std::vector<Ref> all;
        for (std::size_t f = 0; f < scene_.fluids.size(); ++f)
            for (std::size_t s = 0; s < scene_.fluids[f].region.size(); ++s) all.push_back({f, s});
        for (std::size_t j = 0; j < all.size(); ++j)
            for (std::size_t i = 0; i < j; ++i) {
                const Ref a = all[i];
                const Ref b = all[j];
                if (overlap(scene_.fluids[a.fluid].region[a.shape], scene_.fluids[b.fluid].region[b.shape]))
                    fail_about(shape_key(b.fluid, b.shape), shape_name(b.fluid, b.shape) + " overlaps " +
                                                                shape_name(a.fluid, a.shape) + " (" +
                                                                shape_key(a.fluid, a.shape) + ")");
            }
    }

    // [[obstacle]]: shapes inside the box (touching it is fine), no two overlapping (otfluid/obstacles.hpp).
    static std::string obstacle_key(std::size_t k) { return "obstacle." + std::to_string(k); }

    void check_obstacles() const {
        const double t = tolerance();
        for (std::size_t k = 0; k < scene_.obstacles.size(); ++k) {
            const Shape& shape = scene_.obstacles[k];
            const std::string key = obstacle_key(k);
            check_table(key, shape);
            if (shape.kind == Shape::Kind::rectangle &&
                (!(shape.rectangle.width() > 0.0) || !(shape.rectangle.height() > 0.0)))
                fail_about(key, "empty or inverted rectangle " + vec_text(shape.rectangle.min) + "–" +
                                    vec_text(shape.rectangle.max));
            if (const std::string why = obstacle_violation(obstacle_of(shape), scene_.box, t); !why.empty())
                fail_about(key, "the obstacle " + shape_text(shape) + ": " + why);
            for (std::size_t j = 0; j < k; ++j)
                if (overlap(scene_.obstacles[j], shape))
                    fail_about(key, "the obstacle " + shape_text(shape) + " overlaps the obstacle " +
                                        shape_text(scene_.obstacles[j]) + " (" + obstacle_key(j) + ")");
        }
        if (!scene_.obstacles.empty() && !(scene_.domain_area() > 1e-9 * scene_.box.area()))
            fail_about("obstacle", "the obstacles leave no area of the box to the fluid");
        // The hydrostatic layout stacks its layers across the whole floor, which an obstacle would break.
        for (std::size_t f = 0; f < scene_.fluids.size() && !scene_.obstacles.empty(); ++f)
            if (scene_.fluids[f].layout == Layout::hydrostatic)
                fail(dotted(fluid_key(f), "layout"), toml_value(scene_.fluids[f].layout),
                     "the hydrostatic layout cannot be combined with [[obstacle]]; use \"relaxed\" or \"lattice\", "
                     "with initial.pressure = \"flow\" to start the water at its hydrostatic rest");
    }

    // The pressurised start (docs/scenes.md, "Pressurised start") needs each fluid's velocity gradient, which
    // only an expression gives; with obstacles a fluid at rest (its Poisson problem has no obstacle faces,
    // and at rest none is needed: docs/math.md (I7)).
    void check_initial_pressure() const {
        if (scene_.initial.pressure == InitialPressure::none) return;
        const std::string value = toml_value(scene_.initial.pressure);
        if (!scene_.obstacles.empty())
            for (std::size_t f = 0; f < scene_.fluids.size(); ++f)
                if (!(scene_.fluids[f].velocity == VelocityDef{}))
                    fail("initial.pressure", value,
                         "with [[obstacle]] the pressurised start holds a fluid at rest only, and " + fluid_key(f) +
                             ".velocity is set: remove it, or use \"none\"");
        for (std::size_t f = 0; f < scene_.fluids.size(); ++f)
            if (scene_.fluids[f].layout == Layout::file && scene_.fluids[f].velocity == VelocityDef{})
                fail("initial.pressure", value,
                     "the pressurised start needs each fluid's velocity as an expression of x and y, and " +
                         fluid_key(f) + " takes its velocities from its file: give " + fluid_key(f) +
                         ".velocity, or use \"none\"");
    }

    // Fluids start outside the obstacles.
    void check_fluids_clear_of_obstacles() const {
        for (std::size_t k = 0; k < scene_.obstacles.size(); ++k) {
            const Shape& obstacle = scene_.obstacles[k];
            for (std::size_t f = 0; f < scene_.fluids.size(); ++f) {
                for (std::size_t s = 0; s < scene_.fluids[f].region.size(); ++s)
                    if (overlap(scene_.fluids[f].region[s], obstacle))
                        fail_about(obstacle_key(k), "the obstacle " + shape_text(obstacle) + " overlaps " +
                                                        shape_name(f, s) + " (" + shape_key(f, s) + ")");
            }
        }
    }

    // The run's length and the output intervals in seconds: whole numbers of steps; a scene built in code
    // gives its output intervals' counts too (end_time alone sets the length: step_count).
    void check_timed_counts() const {
        visit_timed_counts(scene_, [&](std::string_view count_key, const auto& count, std::string_view seconds_key,
                                       double seconds) {
            const double dt = scene_.simulation.dt;
            using Count = std::decay_t<decltype(count)>;
            const std::string why = whole_steps_error(seconds, dt, seconds_key, std::numeric_limits<Count>::max());
            if (!why.empty()) fail_about(seconds_key, why);
            if (count_key != "simulation.steps" && seconds > 0.0 && dt > 0.0 && count != whole_steps(seconds, dt))
                fail(count_key, std::to_string(count), disagreement(seconds_key, seconds, dt));
        });
    }

    // [[probe]]: points and stations inside the box and out of the obstacles, obstacles that exist, names
    // that are distinct.
    void check_probes() const {
        std::vector<std::string> columns;
        for (std::size_t k = 0; k < scene_.probes.size(); ++k) {
            const ProbeDef& probe = scene_.probes[k];
            const std::string key = "probe." + std::to_string(k);
            check_table(key, probe);
            const Box& box = scene_.box;
            if (probe.kind == ProbeKind::pressure) {
                if (!box.contains(probe.point))
                    fail(dotted(key, "point"), vec_text(probe.point), "must lie inside the box");
                for (std::size_t j = 0; j < scene_.obstacles.size(); ++j)
                    if (obstacle_of(scene_.obstacles[j]).contains(probe.point))
                        fail(dotted(key, "point"), vec_text(probe.point),
                             "lies inside the obstacle " + obstacle_key(j) + ", where there is no fluid");
            }
            if (probe.kind == ProbeKind::height && !(probe.station >= box.min.x && probe.station <= box.max.x))
                fail(dotted(key, "station"), format_number(probe.station),
                     "must lie in the box's x range [" + format_number(box.min.x) + ", " + format_number(box.max.x) + "]");
            if (probe.kind == ProbeKind::obstacle_force && static_cast<std::size_t>(probe.obstacle) >= scene_.obstacles.size())
                fail(dotted(key, "obstacle"), std::to_string(probe.obstacle),
                     "no such obstacle: the scene has " + count_text(static_cast<long>(scene_.obstacles.size()), "[[obstacle]]"));
            for (const std::string& column : probe_columns(std::span<const ProbeDef>(&probe, 1))) {
                if (std::find(columns.begin(), columns.end(), column) != columns.end())
                    fail(dotted(key, "name"), toml_value(probe.name), "another probe already has the column " + column);
                columns.push_back(column);
            }
        }
    }

    const SceneDef& scene_;
    const KeyLocator& where_;
};

// The keys of one table into `keys`, with their defaults from a default-constructed definition.
template <class Def>
void list_keys(std::vector<SceneKey>& keys, std::string_view prefix, const Def& defaults, bool with_defaults = true) {
    visit_fields(defaults, [&](std::string_view key, const auto& value, const auto& limit) {
        std::string limits = limit_text(limit);
        const std::string choices = choices_text(value);
        if (!choices.empty()) limits = choices;
        keys.push_back({dotted(prefix, key), toml_type(value), with_defaults ? toml_value(value) : "", limits});
    });
}

}  // namespace

void validate_keys(const SceneDef& scene, const KeyLocator& where) { Checker(scene, where).run(); }

void validate_scene(const SceneDef& scene, const KeyLocator& where) {
    validate_keys(scene, where);
    check_softness(scene, where);
    check_stiffness(scene, where);
    check_layouts(scene, where);
}

void check_stiffness(const SceneDef& scene, const KeyLocator& where) {
    if (!(norm(scene.simulation.gravity) > 0.0)) return;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const double s = softness(scene, f);
        if (!(s > SceneLimits::max_softness)) continue;
        const FluidDef& fluid = scene.fluids[f];
        const double h = cell_size_of(fluid);
        const double fix = epsilon_for_softness(scene, 0.1, f);
        const std::string key = fluid_key(f) + ".density";
        throw Error(where(key) + ": " + key + " = " + format_number(fluid.density) + " gives the softness S = ε²ρ|g|/h = " +
                    rounded_text(s, 3) + " (ε = " + format_number(scene.simulation.epsilon) + ", h = " + rounded_text(h, 3) +
                    "): a resting particle would sit " + rounded_text(s, 3) +
                    " cells below its cell's centroid and sink through the cells. otfluid refuses S above " +
                    rounded_text(SceneLimits::max_softness, 3) + " (the stability maps of docs/validation.md reach " +
                    "S = 2); for S = 0.1 give simulation.epsilon = " + rounded_text(fix, 3) +
                    " or simulation.softness = 0.1 (docs/scenes.md, \"Softness\")");
    }
}

long long whole_steps(double seconds, double dt) {
    const double steps = seconds / dt;
    return std::isfinite(steps) && steps < 9e15 ? std::llround(steps) : -1;
}

std::string whole_steps_error(double seconds, double dt, std::string_view seconds_key, long long max_steps) {
    if (!(seconds > 0.0) || !(dt > 0.0)) return {};
    const long long whole = whole_steps(seconds, dt);
    const std::string name(seconds_key.substr(seconds_key.rfind('.') + 1));
    const std::string ratio = "(" + name + " / dt = " + rounded_text(seconds / dt, 6) + ")";
    if (seconds / dt > static_cast<double>(max_steps))
        return format_number(seconds) + " s is more than " + std::to_string(max_steps) +
               " steps of simulation.dt = " + format_number(dt) + " " + ratio;
    if (whole < 1 || std::abs(static_cast<double>(whole) * dt - seconds) > 1e-9 * seconds)
        return format_number(seconds) + " s is not a whole number of steps of simulation.dt = " + format_number(dt) +
               " " + ratio + ": make it a multiple of dt, within 1e-9 relative";
    return {};
}

std::string disagreement(std::string_view seconds_key, double seconds, double dt) {
    return "disagrees with " + std::string(seconds_key) + " = " + format_number(seconds) + " s (" +
           std::to_string(whole_steps(seconds, dt)) + " steps of dt = " + format_number(dt) + "): give one of them";
}

long long resolve_timed_count(long long count, double& seconds, double dt, int count_given, int seconds_given,
                              std::string_view count_key, std::string_view seconds_key, long long max_count,
                              const KeyLocator& where) {
    if (!(seconds > 0.0) || !(dt > 0.0)) return count;   // a bad dt is validate_scene's to report
    if (count_given > seconds_given) {
        seconds = 0.0;   // --steps on a scene with an end time, as --resume --steps does
        return count;
    }
    if (const std::string why = whole_steps_error(seconds, dt, seconds_key, max_count); !why.empty())
        throw Error(where(seconds_key) + ": " + std::string(seconds_key) + " = " + why);
    const long long steps = whole_steps(seconds, dt);
    if (count_given == seconds_given && count != steps)
        throw Error(where(count_key) + ": " + std::string(count_key) + " = " + std::to_string(count) + " " +
                    disagreement(seconds_key, seconds, dt));
    return steps;
}

void resolve_gravity(SceneDef& scene, const KeyLocator& where) {
    const GravityExpressions& expressions = scene.simulation.gravity_expressions;
    if (expressions.empty()) return;
    if (const std::string why = gravity_error(expressions); !why.empty())
        throw Error(where("simulation.gravity") + ": simulation.gravity = " +
                    elided(pair_text(quoted_string(expressions.x), quoted_string(expressions.y))) + ": " + why);
    scene.simulation.gravity = evaluate_gravity(expressions, 0.0);
}

void check_softness(const SceneDef& scene, const KeyLocator& where) {
    const SimulationDef& simulation = scene.simulation;
    if (!(simulation.softness > 0.0)) return;
    if (!(norm(simulation.gravity) > 0.0))
        throw Error(where("simulation.softness") + ": simulation.softness = " + format_number(simulation.softness) +
                    ": sets ε from S = ε² ρ |g| / h, which needs gravity: give simulation.epsilon instead");
    const double epsilon = epsilon_for_softness(scene, simulation.softness);
    if (simulation.epsilon != epsilon)
        throw Error(where("simulation.epsilon") + ": simulation.epsilon = " + format_number(simulation.epsilon) +
                    " disagrees with simulation.softness = " + format_number(simulation.softness) + ", which gives ε = " +
                    format_number(epsilon) + " for fluid 0: give one of them");
}

void resolve_epsilon(SceneDef& scene, int epsilon_given, int softness_given, const KeyLocator& where) {
    SimulationDef& simulation = scene.simulation;
    if (!(simulation.softness > 0.0)) return;
    if (epsilon_given > softness_given) {
        simulation.softness = 0.0;   // --set simulation.epsilon on a scene with a softness
        return;
    }
    // Given at the same level, ε must be the one the softness gives; given before it, it is replaced.
    if (epsilon_given < softness_given && norm(simulation.gravity) > 0.0)
        simulation.epsilon = epsilon_for_softness(scene, simulation.softness);
    check_softness(scene, where);
}

}  // namespace detail

std::vector<SceneKey> scene_keys() {
    using namespace detail;
    const SceneDef defaults;
    std::vector<SceneKey> keys;
    keys.push_back({"name", "string", toml_value(defaults.name), ""});
    visit_tables(defaults, [&](std::string_view table, const auto& def) { list_keys(keys, table, def); });
    list_keys(keys, "fluid.N", FluidDef{});
    keys.push_back({"fluid.N.region", "array of shapes", "", "at least one shape"});
    keys.push_back({"fluid.N.region.M.shape", "string", "", names_text<Shape::Kind>()});
    Shape disk;
    disk.kind = Shape::Kind::disk;
    list_keys(keys, "fluid.N.region.M", disk, false);
    Shape rectangle;
    rectangle.kind = Shape::Kind::rectangle;
    list_keys(keys, "fluid.N.region.M", rectangle, false);
    Shape polygon;
    polygon.kind = Shape::Kind::polygon;
    list_keys(keys, "fluid.N.region.M", polygon, false);
    keys.push_back({"obstacle.N.shape", "string", "", names_text<Shape::Kind>()});
    list_keys(keys, "obstacle.N", disk, false);
    list_keys(keys, "obstacle.N", rectangle, false);
    list_keys(keys, "obstacle.N", polygon, false);
    keys.push_back({"probe.N.kind", "string", "", names_text<ProbeKind>()});
    for (const ProbeKind kind : {ProbeKind::front, ProbeKind::height, ProbeKind::pressure, ProbeKind::wall_force,
                                 ProbeKind::obstacle_force}) {
        ProbeDef probe;
        probe.kind = kind;
        std::vector<SceneKey> of_kind;
        // Only the front's direction has a default; the name is listed once.
        list_keys(of_kind, "probe.N", probe, kind == ProbeKind::front);
        for (SceneKey& key : of_kind) {
            if (key.key == "probe.N.name" && kind != ProbeKind::front) continue;
            if (key.key == "probe.N.name") key.default_value.clear();
            keys.push_back(key);
        }
    }
    return keys;
}

void validate_scene(const SceneDef& scene) {
    const std::string where = "scene " + scene.name;
    detail::validate_scene(scene, [&](std::string_view) { return where; });
}

std::vector<std::string> round_particle_counts(SceneDef& scene) {
    const std::string where = "scene " + scene.name;
    return detail::round_particle_counts(scene, [&](std::string_view) { return where; });
}

namespace {

using Clock = std::chrono::steady_clock;
double milliseconds_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void add_warning(SetupReport& setup, const std::string& warning) {
    if (warning.empty()) return;
    if (!setup.warning.empty()) setup.warning += "; ";
    setup.warning += warning;
}

// A relaxed fluid that rests on the floor: one rectangle on the box's floor, gravity straight down.
bool rests_on_floor(const SceneDef& scene, const FluidDef& fluid) {
    const Vec2 g = scene.simulation.gravity;
    // The settling between gates (below) solves in the fluid's own column, which knows no obstacles.
    return scene.obstacles.empty() && fluid.layout == Layout::relaxed && fluid.region.size() == 1 &&
           fluid.region[0].kind == Shape::Kind::rectangle && g.x == 0.0 && g.y < 0.0 &&
           std::abs(fluid.region[0].rectangle.min.y - scene.box.min.y) <= 1e-12 * scene.box.height();
}

// A relaxed fluid resting on the floor (a dam-break column) settles towards its hydrostatic rest between
// the walls and gates of its rectangle's columns (docs/math.md (H9); relax_iterations iterations), as a
// column held by a gate until t = 0: its cells then fill the rectangle to the gate, at a pressure that
// holds them together. The settled weights are those of its own box, not the scene's.
void settle_resting_fluid(const SceneDef& scene, std::size_t f, Simulation& simulation) {
    State& state = simulation.state;
    const FluidDef& fluid = scene.fluids[f];
    const Box& region = fluid.region[0].rectangle;
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < state.positions.size(); ++i)
        if (static_cast<std::size_t>(state.fluid[i]) == f) members.push_back(i);
    std::vector<Vec2> positions;
    std::vector<double> targets, weights;
    for (const std::size_t i : members) {
        positions.push_back(state.positions[i]);
        targets.push_back(simulation.stepper.target_areas[i]);
    }
    const double sag = scene.simulation.epsilon * scene.simulation.epsilon * fluid.density * norm(scene.simulation.gravity);
    const std::vector<double> sags(members.size(), sag);
    OtDef def;
    def.box = Box{{region.min.x, scene.box.min.y}, {region.max.x, scene.box.max.y}};
    def.free_surface = region.max.y < scene.box.max.y - 1e-12 * scene.box.height();
    def.solver = scene.solver;
    const StackSettling settling = settle_to_rest(positions, weights, targets, sags, def, scene.initial.relax_iterations);
    if (!settling.warning.empty())
        add_warning(simulation.setup, "settling fluid." + std::to_string(f) + " on the floor failed at once: " +
                                          settling.warning + "; it starts as laid out");
    simulation.setup.settle_iterations += settling.iterations;
    for (std::size_t k = 0; k < members.size(); ++k) {
        keep_inside(fluid.region[0], positions[k]);
        state.positions[members[k]] = positions[k];
    }
}

// The relaxed layout spreads points within each region with Voronoi cells, but the first step sees OT
// cells (targets met, disks at the free surface), whose centroids differ: the drop started with twice
// its resting spring energy, which turned into 0.4 m/s of random motion and dispersed it before it
// reached the floor. relax_iterations more iterations move each relaxed particle to the centroid of its
// OT cell, so the fluid starts with every particle at its cell's centroid (no spring force), and the
// last weights become the warm start of step 0. Fluids resting on the floor settle towards their
// hydrostatic rest instead (settle_resting_fluid); the other layouts' particles stay where they were put.
void settle_relaxed_fluids(const SceneDef& scene, Simulation& simulation, std::span<const Shape* const> shape_of) {
    State& state = simulation.state;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f)
        if (rests_on_floor(scene, scene.fluids[f]) && scene.initial.relax_iterations > 0)
            settle_resting_fluid(scene, f, simulation);
    std::vector<char> movable(state.positions.size(), 0);
    bool any = false;
    for (std::size_t i = 0; i < state.positions.size(); ++i) {
        const FluidDef& fluid = scene.fluids[static_cast<std::size_t>(state.fluid[i])];
        movable[i] = fluid.layout == Layout::relaxed && !rests_on_floor(scene, fluid);
        any = any || movable[i];
    }
    if (!any) return;
    OtDef def;
    def.box = simulation.stepper.box;
    def.free_surface = simulation.stepper.free_surface;
    def.solver = simulation.stepper.solver;
    def.obstacles = simulation.stepper.obstacles;
    OtSolver solver;
    for (int iteration = 0; iteration < scene.initial.relax_iterations; ++iteration) {
        const OtResult ot = solver.solve(state.positions, simulation.stepper.target_areas, def, state.weights);
        if (!ot.converged()) {
            add_warning(simulation.setup, "settling the relaxed fluids stopped after " +
                                              count_text(iteration, "iteration") + " of " +
                                              std::to_string(scene.initial.relax_iterations) + ": the OT solve " +
                                              std::string(to_string(ot.status)) + ": " + ot.reason +
                                              "; the fluid starts less settled");
            return;
        }
        state.weights = ot.weights;
        ++simulation.setup.settle_iterations;
        // A centroid of a cell cut by the free surface can lie past the region's edge: kept on it.
        for (std::size_t i = 0; i < state.positions.size(); ++i)
            if (movable[i]) {
                state.positions[i] = ot.diagram.cells[i].centroid;
                keep_inside(*shape_of[i], state.positions[i]);
            }
    }
}

// The pressurised start (docs/math.md (I6), docs/scenes.md "Pressurised start"): each fluid's velocity
// gradient at its particles by central differences of its expression (step 10⁻⁶ of the box: the round-off
// of a difference is 10⁻¹⁰ of |u|/L, its truncation 10⁻¹² L² |∇³u|), refused when the field is not
// divergence-free; then the sites moved so that the springs hold the pressure the flow needs.
void pressurise_start(const SceneDef& scene, Simulation& simulation) {
    State& state = simulation.state;
    const std::size_t n = state.positions.size();
    const double step = 1e-6 * std::max(scene.box.width(), scene.box.height());
    std::vector<VelocityGradient> gradients(n);
    std::vector<double> densities(n);
    std::size_t first = 0;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        const std::size_t count = static_cast<std::size_t>(fluid.particles);
        std::fill_n(densities.begin() + static_cast<std::ptrdiff_t>(first), count, fluid.density);
        if (fluid.velocity == VelocityDef{}) {
            first += count;
            continue;
        }
        const std::string key = "fluid." + std::to_string(f) + ".velocity";
        const std::string where = "scene " + scene.name + ": " + key + " = " + detail::toml_value(fluid.velocity);
        const std::span<const Vec2> at(state.positions.data() + first, count);
        std::vector<Vec2> shifted(count);
        const auto values_at = [&](Vec2 shift) {
            for (std::size_t k = 0; k < count; ++k) shifted[k] = at[k] + shift;
            return detail::evaluate_velocity(fluid.velocity, shifted, where);
        };
        const std::vector<Vec2> centre = values_at({}), east = values_at({step, 0.0}), west = values_at({-step, 0.0}),
                                north = values_at({0.0, step}), south = values_at({0.0, -step});
        double largest = 0.0;
        for (std::size_t k = 0; k < count; ++k) {
            VelocityGradient& d = gradients[first + k];
            d.xx = (east[k].x - west[k].x) / (2.0 * step);
            d.yx = (east[k].y - west[k].y) / (2.0 * step);
            d.xy = (north[k].x - south[k].x) / (2.0 * step);
            d.yy = (north[k].y - south[k].y) / (2.0 * step);
            largest = std::max({largest, std::abs(d.xx), std::abs(d.xy), std::abs(d.yx), std::abs(d.yy),
                                norm(centre[k]) / std::max(scene.box.width(), scene.box.height())});
        }
        for (std::size_t k = 0; k < count; ++k)
            if (const double divergence = gradients[first + k].divergence(); !(std::abs(divergence) <= 1e-6 * largest))
                throw Error(where + ": initial.pressure = \"flow\" needs a divergence-free velocity (the pressure "
                            "of a flow that changes volume is not defined), but ∇·u = " + number_text(divergence) +
                            " at the particle at " + detail::vec_text(at[k]) + " (|∇u| up to " + number_text(largest) +
                            "); use initial.pressure = \"none\"");
        first += count;
    }
    PressurisedStartDef def;
    def.ot.box = simulation.stepper.box;
    def.ot.free_surface = simulation.stepper.free_surface;
    def.ot.solver = simulation.stepper.solver;
    def.ot.obstacles = simulation.stepper.obstacles;
    def.epsilon = scene.simulation.epsilon;
    def.gravity = scene.simulation.gravity;
    if (has_surface_tension(simulation.stepper))
        for (const int f : state.fluid) def.tensions.push_back(scene.fluids[static_cast<std::size_t>(f)].surface_tension);
    std::vector<double> weights = state.weights;
    std::vector<Vec2> positions = state.positions;
    const PressurisedStart start =
        pressurised_start(positions, weights, simulation.stepper.target_areas, densities, gradients, def);
    simulation.setup.settle_iterations += start.settling.iterations;
    constexpr double warning_residual = 1e-3;
    if (!start.settling.warning.empty()) {
        add_warning(simulation.setup, "the pressurised start failed: " + start.settling.warning +
                                          "; the fluid starts as laid out");
        return;
    }
    if (!(start.settling.residual <= warning_residual))
        add_warning(simulation.setup, "the pressurised start stopped after " +
                                          count_text(start.settling.iterations, "iteration") + ", " +
                                          number_text(start.settling.residual) +
                                          " of a cell from its springs holding the flow's pressure");
    state.positions = std::move(positions);
    state.weights = std::move(weights);
}

// Each fluid's `velocity` at its particles' final positions; a file's vx, vy where its fluid keeps the
// default velocity.
void set_velocities(const SceneDef& scene, std::span<const std::vector<Vec2>> file_velocities, State& state) {
    std::size_t first = 0;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        const std::size_t count = static_cast<std::size_t>(fluid.particles);
        const std::span<Vec2> velocities(state.velocities.data() + first, count);
        const std::vector<Vec2>& from_file = file_velocities[f];
        if (fluid.velocity == VelocityDef{} && !from_file.empty()) {
            std::copy(from_file.begin(), from_file.end(), velocities.begin());
        } else if (fluid.velocity != VelocityDef{}) {
            const std::string where = "scene " + scene.name + ": fluid." + std::to_string(f) +
                                      ".velocity = " + detail::toml_value(fluid.velocity);
            const std::vector<Vec2> values = detail::evaluate_velocity(
                fluid.velocity, std::span<const Vec2>(state.positions.data() + first, count), where);
            std::copy(values.begin(), values.end(), velocities.begin());
        }
        first += count;
    }
}

}  // namespace

namespace {

// The definition every step of the scene uses; the target areas follow the particle order of the layouts.
StepperDef stepper_def_of(const SceneDef& scene) {
    StepperDef stepper;
    stepper.densities.clear();
    for (const FluidDef& fluid : scene.fluids) {
        stepper.target_areas.insert(stepper.target_areas.end(), static_cast<std::size_t>(fluid.particles),
                                    fluid.area() / static_cast<double>(fluid.particles));
        stepper.densities.push_back(fluid.density);
    }
    stepper.box = scene.box;
    stepper.free_surface = scene.free_surface();
    static_cast<DynamicsDef&>(stepper) = scene.simulation;   // [simulation] is the stepper's own definition
    stepper.solver = scene.solver;
    stepper.obstacles = computed_obstacles(scene);
    // A gravity that changes in time: g(0) is the stepper's gravity, the change its body force.
    if (detail::depends_on_time(scene.simulation.gravity_expressions))
        stepper.body_force = detail::gravity_change(scene.simulation.gravity_expressions, scene.simulation.gravity);
    // Surface tension (C1): set only when some fluid has it, so that a scene without it pays nothing.
    for (const FluidDef& fluid : scene.fluids)
        if (fluid.surface_tension > 0.0) {
            for (const FluidDef& each : scene.fluids) stepper.surface_tensions.push_back(each.surface_tension);
            break;
        }
    return stepper;
}

}  // namespace

StepperDef make_stepper_def(const SceneDef& scene) {
    validate_scene(scene);
    return stepper_def_of(scene);
}

namespace {

// The scene's hydrostatic stack, built and settled: its sites at rest (docs/math.md (H9)).
struct BuiltStack {
    detail::SceneStack scene;
    HydrostaticStack stack;
};
BuiltStack settled_stack(const SceneDef& scene, const detail::KeyLocator& where, SetupReport& setup) {
    BuiltStack built{detail::scene_stack(scene, where), {}};
    try {
        built.stack = hydrostatic_stack(built.scene.def);
    } catch (const InitialStateError& e) {
        detail::throw_at_key(e, built.scene.fluids, where);
    }
    try {
        const StackSettling settling = settle_hydrostatic_stack(built.stack, scene.solver);
        setup.settle_iterations += settling.iterations;
        add_warning(setup, settling.warning);
    } catch (const Error& e) {
        throw Error(where("") + ": " + e.what());
    }
    return built;
}

std::size_t layer_of_fluid(const detail::SceneStack& stack, std::size_t fluid) {
    for (std::size_t j = 0; j < stack.fluids.size(); ++j)
        if (stack.fluids[j] == fluid) return j;
    throw Error("no hydrostatic layer for fluid " + std::to_string(fluid));
}

}  // namespace

Simulation make_simulation(const SceneDef& scene) {
    const std::string where_text = "scene " + scene.name;
    const detail::KeyLocator where = [&](std::string_view) { return where_text; };
    detail::validate_scene(scene, where);
    std::mt19937_64 random(scene.simulation.seed);
    Simulation simulation;
    State& state = simulation.state;
    simulation.stepper = stepper_def_of(scene);
    auto start = Clock::now();
    const bool any_hydrostatic = std::any_of(scene.fluids.begin(), scene.fluids.end(),
                                             [](const FluidDef& f) { return f.layout == Layout::hydrostatic; });
    std::optional<BuiltStack> built;
    if (any_hydrostatic) {
        built = settled_stack(scene, where, simulation.setup);
        simulation.setup.settle_ms = milliseconds_since(start);
        start = Clock::now();
    }
    // The stack's weights are the warm start when they are the weights of the whole scene: every fluid
    // hydrostatic and the stack resting in the scene's own box (no gate).
    const bool stack_weights = built && built->stack.box == scene.box &&
                               built->stack.weights.size() == built->stack.positions.size() &&
                               std::all_of(scene.fluids.begin(), scene.fluids.end(),
                                           [](const FluidDef& f) { return f.layout == Layout::hydrostatic; });
    std::vector<const Shape*> shape_of;  // relaxed particles: the shape they were placed in
    std::vector<std::vector<Vec2>> file_velocities(scene.fluids.size());
    std::vector<int> layer_of_particle;  // the hydrostatic layer of each particle, or no_layer
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        std::vector<Vec2> positions;
        int layer = no_layer;
        switch (fluid.layout) {
            case Layout::hydrostatic:
                layer = static_cast<int>(layer_of_fluid(built->scene, f));
                positions = built->stack.layer_positions(static_cast<std::size_t>(layer));
                break;
            case Layout::lattice: positions = lattice_layout(fluid.region, fluid.particles, fluid.lattice, f); break;
            case Layout::file: {
                detail::FileParticles particles = detail::file_layout(scene, f, where);
                positions = std::move(particles.positions);
                file_velocities[f] = std::move(particles.velocities);
                break;
            }
            case Layout::relaxed: {
                positions = relaxed_layout(fluid.region, fluid.particles, scene.initial.relax_iterations,
                                           scene.solver.backend, random);
                const std::vector<int> counts = particles_per_shape(fluid.region, fluid.particles);
                for (std::size_t s = 0; s < counts.size(); ++s) shape_of.insert(shape_of.end(), counts[s], &fluid.region[s]);
                break;
            }
        }
        // The target areas (stepper_def_of) follow the particle counts: every layout must make exactly those.
        if (positions.size() != static_cast<std::size_t>(fluid.particles))
            throw Error(where_text + ": the layout of fluid " + std::to_string(f) + " made " +
                        std::to_string(positions.size()) + " positions for " + std::to_string(fluid.particles) +
                        " particles");
        if (fluid.layout != Layout::relaxed) shape_of.insert(shape_of.end(), positions.size(), nullptr);
        if (stack_weights) {
            const std::vector<double> weights = built->stack.layer_weights(static_cast<std::size_t>(layer));
            state.weights.insert(state.weights.end(), weights.begin(), weights.end());
        }
        state.positions.insert(state.positions.end(), positions.begin(), positions.end());
        state.fluid.insert(state.fluid.end(), positions.size(), static_cast<int>(f));
        layer_of_particle.insert(layer_of_particle.end(), positions.size(), layer);
    }
    simulation.setup.layout_ms = milliseconds_since(start);

    start = Clock::now();
    state.velocities.assign(state.positions.size(), Vec2{});
    settle_relaxed_fluids(scene, simulation, shape_of);
    simulation.setup.settle_ms += milliseconds_since(start);
    const InitialDef& initial = scene.initial;
    if (initial.perturbation_amplitude != 0.0) {
        if (initial.perturbation_shape == PerturbationShape::interface)
            apply_interface_perturbation(built->stack, initial.perturbation_amplitude, initial.perturbation_wavenumber,
                                         layer_of_particle, state.positions);
        else
            apply_sine_perturbation(scene.box, initial.perturbation_amplitude, initial.perturbation_wavenumber,
                                    state.positions);
    }
    if (initial.pressure == InitialPressure::flow) {
        start = Clock::now();
        pressurise_start(scene, simulation);
        simulation.setup.settle_ms += milliseconds_since(start);
    }
    set_velocities(scene, file_velocities, state);
    // Surface tension is explicit (docs/math.md, (C9)): a step beyond the cell-size capillary wave's
    // 1/ω = sqrt(ρh³/(π³σ)) is past half of Verlet's bound.
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        if (!(fluid.surface_tension > 0.0)) continue;
        const double h = std::sqrt(fluid.area() / static_cast<double>(fluid.particles));
        const double inverse_omega = capillary_wave_time(fluid.density, h, fluid.surface_tension);
        if (scene.simulation.dt > inverse_omega)
            add_warning(simulation.setup, detail::fluid_key(f) + ".surface_tension = " + detail::format_number(fluid.surface_tension) +
                                              ": simulation.dt = " + detail::format_number(scene.simulation.dt) +
                                              " is beyond the cell-size capillary wave's sqrt(ρh³/(π³σ)) = " +
                                              rounded_text(inverse_omega, 3) + " (docs/math.md, (C9)); the run may blow up. "
                                              "The validation runs at dt = " + rounded_text(0.25 * inverse_omega, 3));
    }
    return simulation;
}

Vec2 gravity_at(const SimulationDef& simulation, double t) {
    if (simulation.gravity_expressions.empty()) return simulation.gravity;
    if (const std::string why = detail::gravity_error(simulation.gravity_expressions); !why.empty())
        throw Error("simulation.gravity: " + why);
    return detail::evaluate_gravity(simulation.gravity_expressions, t);
}

long step_count(const SimulationDef& simulation) {
    return simulation.end_time > 0.0 && simulation.dt > 0.0 ? std::lround(simulation.end_time / simulation.dt)
                                                            : simulation.steps;
}

double softness(const SceneDef& scene, std::size_t fluid_index) {
    if (fluid_index >= scene.fluids.size())
        throw Error("softness: fluid index " + std::to_string(fluid_index) + " out of range (the scene has " +
                    count_text(static_cast<long>(scene.fluids.size()), "fluid") + ")");
    const FluidDef& fluid = scene.fluids[fluid_index];
    return scene.simulation.epsilon * scene.simulation.epsilon * fluid.density * norm(scene.simulation.gravity) /
           cell_size_of(fluid);
}

double epsilon_for_softness(const SceneDef& scene, double softness, std::size_t fluid_index) {
    if (fluid_index >= scene.fluids.size())
        throw Error("epsilon_for_softness: fluid index " + std::to_string(fluid_index) + " out of range (the scene has " +
                    count_text(static_cast<long>(scene.fluids.size()), "fluid") + ")");
    const double g = norm(scene.simulation.gravity);
    if (!(g > 0.0)) throw Error("epsilon_for_softness: a softness needs gravity (S = ε² ρ |g| / h)");
    const FluidDef& fluid = scene.fluids[fluid_index];
    return std::sqrt(softness * cell_size_of(fluid) / (fluid.density * g));
}

FoamingRegime foaming_regime(const SceneDef& scene) {
    RegimeScales s;
    s.epsilon = scene.simulation.epsilon;
    s.dt = scene.simulation.dt;
    s.gravity = norm(scene.simulation.gravity);
    s.free_surface = scene.free_surface();
    s.density = 0.0;
    s.lightest_density = std::numeric_limits<double>::infinity();
    const Vec2 down = s.gravity > 0.0 ? (1.0 / s.gravity) * scene.simulation.gravity : Vec2{0.0, -1.0};
    const Vec2 across{-down.y, down.x};
    double low = std::numeric_limits<double>::infinity(), high = -low, left = low, right = -low;
    for (const FluidDef& fluid : scene.fluids) {
        s.density = std::max(s.density, fluid.density);
        s.lightest_density = std::min(s.lightest_density, fluid.density);
        for (const Shape& shape : fluid.region) {
            const Box b = shape.bounds();
            for (const Vec2 corner : {b.min, b.max, Vec2{b.min.x, b.max.y}, Vec2{b.max.x, b.min.y}}) {
                low = std::min(low, dot(corner, down));
                high = std::max(high, dot(corner, down));
                left = std::min(left, dot(corner, across));
                right = std::max(right, dot(corner, across));
            }
        }
    }
    const long particles = scene.particle_count();
    s.cell_size = particles > 0 ? std::sqrt(scene.fluid_volume() / static_cast<double>(particles)) : 0.0;
    s.height = high > low ? high - low : 0.0;
    s.length = std::max(s.height, right > left ? right - left : 0.0);
    if (scene.fluids.empty()) s.density = s.lightest_density = 1.0;
    return foaming_regime(s);
}

std::string foaming_warning(const SceneDef& scene) {
    const FoamingRegime regime = foaming_regime(scene);
    if (!regime.free_surface || regime.hydrostatic_pressure <= 0.0 || regime.threshold_ratio < 1.0) return {};
    return "even at rest the fluid foams throughout (docs/math.md (A4)): " + regime.meaning() +
           "; make ε larger or the cells smaller (more particles): Δp*/ρ|g|H = c h²/(ε²ρ|g|H)";
}

std::string stability_warning(const SceneDef& scene) {
    // The region measured by `otfluid-validate stability` (docs/validation.md, "Where the methods fail"):
    // drop and dam-break at 300 particles over ω dt in [0.1, 2.2] and S in [0.02, 2], Newton and L-BFGS,
    // CGAL and the clipper. Every run with ω dt ≤ stable_omega_dt and S in [lowest, highest] was stable
    // (or only showed interior air): up to ω dt = 1 with Newton on CGAL; with L-BFGS or the clipper the dam
    // break's energy grew by 5-12 % at ω dt = 1, S = 0.05, so there up to the grid's 0.6. From ω dt = 1.5
    // every method grew at the low softnesses.
    // Velocity Verlet has Euler's linear limit ω dt < 2 (docs/math.md, (S7)), and the small map of both
    // (benchmarks/cost_accuracy.sh, results/stability_integrators.csv: drop, Newton on CGAL, ω dt up to 2.2)
    // found it stable wherever Euler was up to ω dt = 1.5, and growing at 1.9 where Euler grew: one limit
    // serves both integrators. With the adaptive step no sub-step exceeds ω τ = adaptive_omega_dt.
    const bool default_solver = scene.solver.method == OtMethod::newton && scene.solver.backend == DiagramBackend::cgal;
    const double stable_omega_dt = default_solver ? 1.0 : 0.6;
    constexpr double lowest_softness = 0.02;
    constexpr double highest_softness = 2.0;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        const double omega_dt = scene.simulation.dt / (scene.simulation.epsilon * std::sqrt(fluid.density));
        const double s = norm(scene.simulation.gravity) > 0.0 ? softness(scene, f) : 0.0;
        const std::string where = "fluid." + std::to_string(f) + " (\"" + fluid.name + "\"): ω dt = " +
                                  rounded_text(omega_dt, 3) + ", S = " + rounded_text(s, 3);
        if (!scene.simulation.adaptive && omega_dt > stable_omega_dt)
            return where + ": above ω dt = " + rounded_text(stable_omega_dt, 3) +
                   " the stability maps of docs/validation.md found energy growth or particles leaving the box; "
                   "make dt smaller or ε larger";
        if (s > 0.0 && (s < lowest_softness || s > highest_softness))
            return where + ": outside the softness S = ε²ρ|g|/h in [" + rounded_text(lowest_softness, 3) + ", " +
                   rounded_text(highest_softness, 3) + "] where the stability maps of docs/validation.md were measured";
    }
    return foaming_warning(scene);
}

}  // namespace otfluid
