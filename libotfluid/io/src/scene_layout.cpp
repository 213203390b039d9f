// The layouts as a scene states them: the checks that need no file and build nothing (lattice counts, the
// hydrostatic stack's plan, the perturbation), the file layout (a CSV file or a state dump, read only when
// the simulation is made), and the core's errors mapped to the scene's keys. The layouts themselves are
// the core's (otfluid/initial_state.hpp).
#include <algorithm>
#include <string>
#include <vector>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/geometry.hpp"
#include "scene_internal.hpp"
#include "scene_schema.hpp"

namespace otfluid::detail {

void check_layouts(const SceneDef& scene, const KeyLocator& where) {
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        if (fluid.layout != Layout::lattice) continue;
        try {
            check_lattice(fluid.region, fluid.particles, fluid.lattice, f);
        } catch (const InitialStateError& e) {
            throw_at_key(e, {}, where, std::to_string(fluid.particles));
        }
    }
    const InitialDef& initial = scene.initial;
    const bool interface = initial.perturbation_amplitude != 0.0 && initial.perturbation_shape == PerturbationShape::interface;
    const bool any_hydrostatic = std::any_of(scene.fluids.begin(), scene.fluids.end(),
                                             [](const FluidDef& f) { return f.layout == Layout::hydrostatic; });
    if (!any_hydrostatic) {
        if (interface)
            throw Error(where("initial.perturbation_shape") + ": initial.perturbation_shape = " +
                        toml_value(initial.perturbation_shape) +
                        ": the interface perturbation displaces the interface of a stack of two or more hydrostatic "
                        "layers, and this scene has none");
        return;
    }
    const SceneStack stack = scene_stack(scene, where);
    HydrostaticStack plan;
    try {
        plan = plan_hydrostatic_stack(stack.def);
    } catch (const InitialStateError& e) {
        throw_at_key(e, stack.fluids, where);
    }
    if (!interface) return;
    if (plan.layers.size() < 2)
        throw Error(where("initial.perturbation_shape") + ": initial.perturbation_shape = " +
                    toml_value(initial.perturbation_shape) +
                    ": the interface perturbation displaces the interface of a stack of two or more hydrostatic "
                    "layers, and this scene has one");
    try {
        check_interface_perturbation(plan, initial.perturbation_amplitude, initial.perturbation_wavenumber);
    } catch (const InitialStateError& e) {
        throw_at_key(e, stack.fluids, where,
                     e.input == LayoutInput::perturbation_amplitude ? toml_value(initial.perturbation_amplitude)
                                                                    : toml_value(initial.perturbation_wavenumber));
    }
}

namespace {

// The lattice count nearest to n (ties: the smaller) that fills the fluid's shapes, or 0 within ±10⁴.
long nearest_lattice_count(const FluidDef& fluid, long n) {
    const auto fills = [&](long count) {
        if (count < 1 || count > SceneLimits::max_particles) return false;
        const std::vector<int> counts = particles_per_shape(fluid.region, count);
        if (std::find(counts.begin(), counts.end(), 0) != counts.end()) return false;
        try {
            check_lattice(fluid.region, count, fluid.lattice);
        } catch (const InitialStateError&) {
            return false;
        }
        return true;
    };
    for (long d = 0; d <= 10000; ++d) {
        if (fills(n - d)) return n - d;
        if (d > 0 && fills(n + d)) return n + d;
    }
    return 0;
}

}  // namespace

std::vector<std::string> round_particle_counts(SceneDef& scene, const KeyLocator& where) {
    validate_keys(scene, where);
    std::vector<std::string> notes;
    const auto note = [&](std::size_t f, long from, const char* layout) {
        notes.push_back(fluid_key(f) + ".particles: " + std::to_string(from) + " -> " +
                        std::to_string(scene.fluids[f].particles) + " (the nearest count the " + layout +
                        " layout makes)");
    };
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        FluidDef& fluid = scene.fluids[f];
        if (fluid.particles_rounding != CountRounding::nearest || fluid.layout != Layout::lattice) continue;
        const long from = fluid.particles;
        const long nearest = nearest_lattice_count(fluid, from);
        if (nearest == 0 || nearest == from) continue;
        fluid.particles = static_cast<int>(nearest);
        note(f, from, "lattice");
    }
    const bool any = std::any_of(scene.fluids.begin(), scene.fluids.end(), [](const FluidDef& f) {
        return f.layout == Layout::hydrostatic && f.particles_rounding == CountRounding::nearest;
    });
    if (!any) return notes;
    // From the floor up: the columns are the lowest layer's, and each layer rests on the ones below.
    SceneStack stack = scene_stack(scene, where);
    std::vector<std::size_t> order(stack.fluids.size());
    for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return stack.def.layers[a].rectangle.min.y < stack.def.layers[b].rectangle.min.y;
    });
    for (const std::size_t j : order) {
        FluidDef& fluid = scene.fluids[stack.fluids[j]];
        if (fluid.particles_rounding != CountRounding::nearest) continue;
        const long from = fluid.particles;
        const long nearest = nearest_hydrostatic_count(stack.def, j, from);
        if (nearest == 0 || nearest == from || nearest > SceneLimits::max_particles) continue;
        fluid.particles = static_cast<int>(nearest);
        stack.def.layers[j].particles = nearest;
        note(stack.fluids[j], from, "hydrostatic");
    }
    return notes;
}

FileParticles file_layout(const SceneDef& scene, std::size_t fluid_index, const KeyLocator& where) {
    const FluidDef& fluid = scene.fluids[fluid_index];
    const std::string fluid_name = fluid_key(fluid_index);
    const std::string key = fluid_name + ".file";
    const auto fail = [&](const std::string& message) -> void {
        throw Error(where(key) + ": " + key + " = " + quoted_string(fluid.file) + ": " + message);
    };
    CsvTable table;
    try {
        table = read_csv(fluid.file);
    } catch (const Error& e) {
        fail(e.what());
    }
    for (const char* column : {"x", "y"})
        if (table.column_index(column) < 0)
            fail("no column \"" + std::string(column) + "\" (a particle file has columns x, y and optionally vx, vy and "
                 "fluid; a state dump has them all)");
    const bool has_velocity = table.column_index("vx") >= 0;
    if (has_velocity != (table.column_index("vy") >= 0)) fail("a file gives both vx and vy, or neither");
    const int fluid_column = table.column_index("fluid");
    const auto at = [&](const char* column) { return static_cast<std::size_t>(table.column_index(column)); };
    FileParticles particles;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const std::vector<double>& row = table.rows[r];
        if (fluid_column >= 0 && row[static_cast<std::size_t>(fluid_column)] != static_cast<double>(fluid_index)) continue;
        const Vec2 p{row[at("x")], row[at("y")]};
        if (!scene.box.contains(p))
            fail(table.source.string() + ":" + std::to_string(table.line_numbers[r]) + ": the particle at " + vec_text(p) +
                 " lies outside the box " + vec_text(scene.box.min) + "–" + vec_text(scene.box.max));
        particles.positions.push_back(p);
        if (has_velocity) particles.velocities.push_back({row[at("vx")], row[at("vy")]});
    }
    const long rows = static_cast<long>(particles.positions.size());
    if (rows != fluid.particles)
        fail(std::to_string(rows) + " particles" +
             (fluid_column >= 0 ? " (its rows of fluid " + std::to_string(fluid_index) + ")" : std::string()) +
             ", but " + fluid_name + ".particles = " + std::to_string(fluid.particles) + ": set it to " +
             std::to_string(rows));
    return particles;
}

}  // namespace otfluid::detail
