// Scene checks and the simulation a scene makes. Reading and writing TOML is in scene_toml.cpp, the
// initial particle positions in scene_layout.cpp; the keys and their limits are listed in docs/scenes.md.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/scene.hpp"
#include "scene_internal.hpp"

namespace otfluid {

double Shape::area() const {
    return kind == Kind::disk ? std::numbers::pi * radius * radius : rectangle.area();
}

bool Shape::contains(Vec2 p) const {
    return kind == Kind::disk ? squared_norm(p - centre) <= radius * radius : rectangle.contains(p);
}

Box Shape::bounds() const {
    if (kind == Kind::rectangle) return rectangle;
    return Box{centre - Vec2{radius, radius}, centre + Vec2{radius, radius}};
}

bool operator==(const Shape& a, const Shape& b) {
    if (a.kind != b.kind) return false;
    return a.kind == Shape::Kind::disk ? a.centre == b.centre && a.radius == b.radius : a.rectangle == b.rectangle;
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

bool SceneDef::free_surface() const { return fluid_volume() < box.area() * (1.0 - 1e-12); }

long SceneDef::particle_count() const {
    long sum = 0;
    for (const FluidDef& fluid : fluids) sum += fluid.particles;
    return sum;
}

namespace detail {

std::string format_number(double value) {
    // Non-finite values only appear in error messages (the checks reject them), in TOML spelling.
    if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
    std::string text = format_double(value);
    // "1" or "-9" would read back as TOML integers; "1e-06" and "0.5" are already floats.
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
}

std::string_view to_string(Layout layout) {
    switch (layout) {
        case Layout::relaxed: return "relaxed";
        case Layout::hydrostatic: return "hydrostatic";
    }
    return "unknown";
}

std::string_view to_string(Shape::Kind kind) {
    switch (kind) {
        case Shape::Kind::disk: return "disk";
        case Shape::Kind::rectangle: return "rectangle";
    }
    return "unknown";
}

namespace {

// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "[" + std::string temporaries.
std::string vec_text(Vec2 v) {
    std::string text = "[";
    text += format_number(v.x);
    text += ", ";
    text += format_number(v.y);
    text += "]";
    return text;
}

std::string shape_text(const Shape& shape) {
    if (shape.kind == Shape::Kind::disk)
        return "disk (centre " + vec_text(shape.centre) + ", radius " + format_number(shape.radius) + ")";
    return "rectangle " + vec_text(shape.rectangle.min) + "–" + vec_text(shape.rectangle.max);
}

std::string join(std::string_view prefix, std::string_view key) {
    return std::string(prefix) + "." + std::string(key);
}

// Checks one scene against the limits of docs/scenes.md; every message starts with where(key).
class Checker {
public:
    Checker(const SceneDef& scene, const KeyLocator& where) : scene_(scene), where_(where) {}

    [[noreturn]] void fail(std::string_view key, const std::string& value, std::string_view message) const {
        throw Error(where_(key) + ": " + std::string(key) + " = " + value + ": " + std::string(message));
    }
    [[noreturn]] void fail_about(std::string_view key, std::string_view message) const {
        throw Error(where_(key) + ": " + std::string(key) + ": " + std::string(message));
    }

    void finite(std::string_view key, double value) const {
        if (!std::isfinite(value)) fail(key, format_number(value), "must be finite");
    }
    void finite(std::string_view key, Vec2 value) const {
        if (!std::isfinite(value.x) || !std::isfinite(value.y)) fail(key, vec_text(value), "must be finite");
    }
    void positive(std::string_view key, double value) const {
        finite(key, value);
        if (!(value > 0.0)) fail(key, format_number(value), "must be positive");
    }
    void at_least(std::string_view key, long value, long minimum) const {
        if (value < minimum) fail(key, std::to_string(value), "must be at least " + std::to_string(minimum));
    }

    void run() const {
        check_box();
        check_simulation();
        check_fluids();
    }

private:
    double tolerance() const { return 1e-12 * std::max(scene_.box.width(), scene_.box.height()); }

    void check_box() const {
        finite("box.min", scene_.box.min);
        finite("box.max", scene_.box.max);
        if (!(scene_.box.width() > 0.0) || !(scene_.box.height() > 0.0))
            fail("box", vec_text(scene_.box.min) + "–" + vec_text(scene_.box.max),
                 "empty or inverted box: max must exceed min in x and y");
    }

    void check_simulation() const {
        finite("simulation.gravity", scene_.gravity);
        positive("simulation.epsilon", scene_.epsilon);
        positive("simulation.dt", scene_.dt);
        at_least("simulation.steps", scene_.steps, 0);
        if (scene_.seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            fail("simulation.seed", std::to_string(scene_.seed), "must be at most 2^63 − 1 (a TOML integer)");
        finite("simulation.restitution", scene_.restitution);
        if (scene_.restitution < 0.0 || scene_.restitution > 1.0)
            fail("simulation.restitution", format_number(scene_.restitution), "must lie in [0, 1]");
        positive("solver.tolerance", scene_.tolerance);
        at_least("solver.max_evaluations", scene_.max_evaluations, 1);
        at_least("initial.relax_iterations", scene_.relax_iterations, 0);
        finite("initial.perturbation_amplitude", scene_.perturbation_amplitude);
        at_least("initial.perturbation_wavenumber", scene_.perturbation_wavenumber, 0);
        at_least("output.frame_every", scene_.output.frame_every, 1);
        at_least("output.image_size", scene_.output.image_size, 16);
        if (scene_.output.image_size > 8192)
            fail("output.image_size", std::to_string(scene_.output.image_size), "must be at most 8192");
        at_least("output.dump_every", scene_.output.dump_every, 0);
    }

    void check_fluids() const {
        if (scene_.fluids.empty()) fail_about("fluid", "a scene needs at least one [[fluid]]");
        for (std::size_t f = 0; f < scene_.fluids.size(); ++f) check_fluid(f);
        check_overlaps();
        const double volume = scene_.fluid_volume();
        const double box_area = scene_.box.area();
        if (volume > box_area * (1.0 + 1e-12))
            fail_about("fluid", "the fluids' total area " + format_number(volume) + " exceeds the box area " +
                                    format_number(box_area));
    }

    void check_fluid(std::size_t f) const {
        const FluidDef& fluid = scene_.fluids[f];
        const std::string key = "fluid." + std::to_string(f);
        if (fluid.name.empty()) fail(join(key, "name"), "\"\"", "must not be empty");
        positive(join(key, "density"), fluid.density);
        at_least(join(key, "particles"), fluid.particles, 1);
        if (fluid.region.empty()) fail_about(join(key, "region"), "a fluid needs at least one shape");
        for (std::size_t s = 0; s < fluid.region.size(); ++s) check_shape(f, s);
        if (fluid.layout == Layout::hydrostatic) {
            hydrostatic_lattice(scene_, fluid, key, where_);
            return;
        }
        const std::vector<int> counts = particles_per_shape(fluid);
        for (std::size_t s = 0; s < counts.size(); ++s)
            if (counts[s] == 0)
                fail(join(key, "particles"), std::to_string(fluid.particles),
                     "too few: shape " + join(key, "region." + std::to_string(s)) +
                         " gets none when the particles are shared by area");
    }

    std::string shape_key(std::size_t f, std::size_t s) const {
        return "fluid." + std::to_string(f) + ".region." + std::to_string(s);
    }
    std::string shape_name(std::size_t f, std::size_t s) const {
        return "the " + shape_text(scene_.fluids[f].region[s]) + " of fluid \"" + scene_.fluids[f].name + "\"";
    }

    void check_shape(std::size_t f, std::size_t s) const {
        const Shape& shape = scene_.fluids[f].region[s];
        const std::string key = shape_key(f, s);
        if (shape.kind == Shape::Kind::disk) {
            finite(join(key, "centre"), shape.centre);
            positive(join(key, "radius"), shape.radius);
        } else {
            finite(join(key, "min"), shape.rectangle.min);
            finite(join(key, "max"), shape.rectangle.max);
            if (!(shape.rectangle.width() > 0.0) || !(shape.rectangle.height() > 0.0))
                fail_about(key, "empty or inverted rectangle " + vec_text(shape.rectangle.min) + "–" +
                                    vec_text(shape.rectangle.max));
        }
        const Box bounds = shape.bounds();
        const Box& box = scene_.box;
        const double t = tolerance();
        if (bounds.min.x < box.min.x - t || bounds.min.y < box.min.y - t || bounds.max.x > box.max.x + t ||
            bounds.max.y > box.max.y + t)
            fail_about(key, shape_name(f, s) + " is not inside the box " + vec_text(box.min) + "–" +
                                vec_text(box.max));
    }

    // Overlap means more than a rounding error of common depth: touching shapes are allowed.
    bool overlap(const Shape& a, const Shape& b) const {
        const double t = tolerance();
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
                    fail_about(shape_key(b.fluid, b.shape),
                               shape_name(b.fluid, b.shape) + " overlaps " + shape_name(a.fluid, a.shape) + " (" +
                                   shape_key(a.fluid, a.shape) + ")");
            }
    }

    const SceneDef& scene_;
    const KeyLocator& where_;
};

}  // namespace

void validate_scene(const SceneDef& scene, const KeyLocator& where) { Checker(scene, where).run(); }

std::vector<int> particles_per_shape(const FluidDef& fluid) {
    const double total = fluid.area();
    std::vector<int> counts(fluid.region.size(), 0);
    std::vector<double> remainder(fluid.region.size(), 0.0);
    int given = 0;
    for (std::size_t s = 0; s < fluid.region.size(); ++s) {
        const double quota = static_cast<double>(fluid.particles) * fluid.region[s].area() / total;
        counts[s] = static_cast<int>(std::floor(quota));
        remainder[s] = quota - counts[s];
        given += counts[s];
    }
    std::vector<std::size_t> order(fluid.region.size());
    for (std::size_t s = 0; s < order.size(); ++s) order[s] = s;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return remainder[a] > remainder[b]; });
    for (std::size_t k = 0; given < fluid.particles && !order.empty(); ++given, k = (k + 1) % order.size())
        counts[order[k]] += 1;
    return counts;
}

}  // namespace detail

void validate_scene(const SceneDef& scene) {
    const std::string where = "scene " + scene.name;
    detail::validate_scene(scene, [&](std::string_view) { return where; });
}

namespace {

// The relaxed layout spreads points within each region with Voronoi cells, but the first step sees OT
// cells (targets met, disks at the free surface), whose centroids differ: the drop started with twice
// its resting spring energy, which turned into 0.4 m/s of random motion and dispersed it before it
// reached the floor. relax_iterations more iterations move each relaxed particle to the centroid of its
// OT cell, so the fluid starts with every particle at its cell's centroid (no spring force), and the
// last weights become the warm start of step 0. Hydrostatic particles stay where their layout put them.
void settle_relaxed_fluids(const SceneDef& scene, Simulation& simulation) {
    State& state = simulation.state;
    std::vector<char> movable(state.positions.size(), 0);
    bool any = false;
    std::size_t first = 0;
    for (const FluidDef& fluid : scene.fluids) {
        const bool relaxed = fluid.layout == Layout::relaxed;
        std::fill(movable.begin() + static_cast<std::ptrdiff_t>(first),
                  movable.begin() + static_cast<std::ptrdiff_t>(first + static_cast<std::size_t>(fluid.particles)), relaxed);
        any = any || relaxed;
        first += static_cast<std::size_t>(fluid.particles);
    }
    if (!any) return;
    for (int iteration = 0; iteration < scene.relax_iterations; ++iteration) {
        const OtResult ot = solve_ot(state.positions, simulation.stepper.target_areas, simulation.stepper.ot, state.weights);
        if (!ot.converged()) break;
        state.weights = ot.weights;
        for (std::size_t i = 0; i < state.positions.size(); ++i)
            if (movable[i]) state.positions[i] = ot.diagram.cells[i].centroid;
    }
}

}  // namespace

Simulation make_simulation(const SceneDef& scene) {
    validate_scene(scene);
    std::mt19937_64 random(scene.seed);
    Simulation simulation;
    State& state = simulation.state;
    StepperDef& stepper = simulation.stepper;
    const bool several_fluids = scene.fluids.size() > 1;
    stepper.densities.clear();
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        const std::vector<Vec2> positions = fluid.layout == Layout::hydrostatic
                                                ? detail::hydrostatic_layout(scene, fluid)
                                                : detail::relaxed_layout(scene, fluid, random);
        state.positions.insert(state.positions.end(), positions.begin(), positions.end());
        if (several_fluids) state.fluid.insert(state.fluid.end(), positions.size(), static_cast<int>(f));
        stepper.target_areas.insert(stepper.target_areas.end(), positions.size(),
                                    fluid.area() / static_cast<double>(fluid.particles));
        stepper.densities.push_back(fluid.density);
    }
    state.velocities.assign(state.positions.size(), Vec2{});

    stepper.box = scene.box;
    stepper.gravity = scene.gravity;
    stepper.epsilon = scene.epsilon;
    stepper.dt = scene.dt;
    stepper.restitution = scene.restitution;
    stepper.ot.box = scene.box;
    stepper.ot.free_surface = scene.free_surface();
    stepper.ot.method = scene.solver;
    stepper.ot.backend = scene.diagram;
    stepper.ot.tolerance = scene.tolerance;
    stepper.ot.max_evaluations = scene.max_evaluations;

    settle_relaxed_fluids(scene, simulation);
    if (scene.perturbation_amplitude != 0.0) detail::apply_perturbation(scene, state.positions);
    return simulation;
}

double softness(const SceneDef& scene, std::size_t fluid_index) {
    if (fluid_index >= scene.fluids.size())
        throw Error("softness: fluid index " + std::to_string(fluid_index) + " out of range (the scene has " +
                    std::to_string(scene.fluids.size()) + " fluids)");
    const FluidDef& fluid = scene.fluids[fluid_index];
    const double cell_size = std::sqrt(fluid.area() / static_cast<double>(fluid.particles));
    return scene.epsilon * scene.epsilon * fluid.density * norm(scene.gravity) / cell_size;
}

}  // namespace otfluid
