// The scene layer: TOML parsing and its error messages, overrides, to_toml round trips, the presets,
// the layouts (relaxed points inside their shapes, the hydrostatic lattice really at rest) and determinism.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/stepper.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// A small valid scene; tests splice one bad line into it.
std::string scene_text(const std::string& simulation_extra = "", const std::string& fluid_extra = "") {
    return "name = \"t\"\n"                                          // line 1
           "[box]\n"                                                 // 2
           "min = [0.0, 0.0]\n"                                      // 3
           "max = [1.0, 1.0]\n"                                      // 4
           "[simulation]\n"                                          // 5
           "epsilon = 0.01\n" +                                      // 6
           simulation_extra +                                        // 7 when given
           "\n[[fluid]]\n"
           "particles = 50\n" +
           fluid_extra +
           "\nregion = [{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.2 }]\n";
}

std::string error_of(const std::string& text, std::vector<std::string> overrides = {}) {
    try {
        (void)parse_scene(text, "bad.toml", overrides);
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

std::string two_fluids(const std::string& first_region, const std::string& second_region) {
    return "[[fluid]]\nname = \"water\"\nparticles = 20\nregion = [" + first_region +
           "]\n[[fluid]]\nname = \"oil\"\nparticles = 20\nregion = [" + second_region + "]\n";
}

void check_same(const SceneDef& a, const SceneDef& b) {
    CHECK(a.name == b.name);
    CHECK(a.box == b.box);
    CHECK(a.simulation == b.simulation);
    CHECK(a.solver == b.solver);
    CHECK(a.initial == b.initial);
    CHECK(a.output == b.output);
    REQUIRE(a.fluids.size() == b.fluids.size());
    for (std::size_t f = 0; f < a.fluids.size(); ++f) {
        CHECK(a.fluids[f].name == b.fluids[f].name);
        CHECK(a.fluids[f].density == b.fluids[f].density);
        CHECK(a.fluids[f].particles == b.fluids[f].particles);
        CHECK(a.fluids[f].layout == b.fluids[f].layout);
        CHECK(a.fluids[f].region == b.fluids[f].region);
    }
    CHECK(a == b);
}

}  // namespace

TEST_CASE("presets: drop first, each parses and makes a simulation of the right size", "[scene]") {
    const std::vector<std::string> names = preset_names();
    REQUIRE(names.size() == 8);
    CHECK(names[0] == "drop");
    for (const char* expected : {"course", "dam-break", "two-drops", "tank", "rayleigh-taylor", "sloshing", "droplets"})
        CHECK(std::find(names.begin(), names.end(), expected) != names.end());

    for (const std::string& name : names) {
        INFO("preset " << name);
        const SceneDef scene = preset_scene(name);
        CHECK(scene.name == name);
        const Simulation sim = make_simulation(scene);
        const std::size_t n = static_cast<std::size_t>(scene.particle_count());
        REQUIRE(sim.state.positions.size() == n);
        REQUIRE(sim.state.velocities.size() == n);
        REQUIRE(sim.stepper.target_areas.size() == n);
        // Relaxed fluids are settled on their OT cells, whose last weights are the warm start of step 0, and a
        // hydrostatic stack in the scene's own box gives its weights; dam-break's column settles behind a gate,
        // whose weights are not the scene's.
        CHECK(sim.state.weights.empty() == (name == "dam-break"));
        if (!sim.state.weights.empty()) CHECK(sim.state.weights.size() == n);
        // At rest, but droplets' two drops, which drift into each other at 0.5.
        for (const Vec2 v : sim.state.velocities)
            CHECK((name == "droplets" ? std::abs(v.x) == 0.5 && v.y == 0.0 : v == Vec2{}));
        for (const Vec2 p : sim.state.positions) CHECK(scene.box.contains(p));
        double total = 0.0;
        for (const double a : sim.stepper.target_areas) total += a;
        CHECK_THAT(total, WithinRel(scene.fluid_volume(), 1e-12));
        REQUIRE(sim.state.fluid.size() == n);
        REQUIRE(sim.stepper.densities.size() == scene.fluids.size());
        {
            std::size_t i = 0;
            for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
                CHECK(sim.stepper.densities[f] == scene.fluids[f].density);
                const double lambda = scene.fluids[f].area() / scene.fluids[f].particles;
                for (int k = 0; k < scene.fluids[f].particles; ++k, ++i) {
                    CHECK(sim.state.fluid[i] == static_cast<int>(f));
                    CHECK(sim.stepper.target_areas[i] == lambda);
                }
            }
        }
        CHECK(sim.stepper.box == scene.box);
        // [simulation] is the stepper's definition: every one of its fields, max_cfl and the integrator included.
        CHECK(static_cast<const DynamicsDef&>(sim.stepper) == static_cast<const DynamicsDef&>(scene.simulation));
        CHECK(sim.stepper.free_surface == scene.free_surface());
        CHECK(sim.stepper.solver == scene.solver);
        CHECK(sim.setup.warning.empty());
        // course is the one preset outside the measured stable region: its softness (S ≈ 3.7) is the point of it.
        if (name == "course") CHECK_THAT(stability_warning(scene), Contains("S = "));
        else CHECK(stability_warning(scene).empty());
        // Both integrators need ω dt < 2 (docs/math.md, (S7)); the presets keep it below 0.6, half the ω dt = 1
        // up to which the stability maps found every run stable.
        for (const FluidDef& fluid : scene.fluids)
            CHECK(scene.simulation.dt / (scene.simulation.epsilon * std::sqrt(fluid.density)) < 0.6);
    }
}

TEST_CASE("presets: documented softness and air", "[scene]") {
    CHECK_THAT(softness(preset_scene("drop"), 0), WithinAbs(0.101, 0.001));
    CHECK_THAT(softness(preset_scene("course"), 0), WithinAbs(3.73, 0.01));
    CHECK_THAT(softness(preset_scene("dam-break"), 0), WithinAbs(0.099, 0.001));
    CHECK_THAT(softness(preset_scene("two-drops"), 1), WithinAbs(0.103, 0.001));
    CHECK_THAT(softness(preset_scene("tank"), 0), WithinAbs(0.102, 0.001));
    const SceneDef rt = preset_scene("rayleigh-taylor");
    CHECK_THAT(softness(rt, 0), WithinAbs(0.338, 0.001));
    CHECK_THAT(softness(rt, 1), WithinAbs(0.113, 0.001));
    CHECK_FALSE(rt.free_surface());
    CHECK_FALSE(make_simulation(rt).stepper.free_surface);
    CHECK(preset_scene("drop").free_surface());
    CHECK_THROWS_WITH(softness(rt, 2), Contains("out of range"));
    CHECK_THROWS_WITH(preset_text("nope"), Contains("unknown preset \"nope\"") && Contains("drop, "));
}

TEST_CASE("to_toml: shortest numbers, and parse_scene reads every preset back equal", "[scene]") {
    for (const std::string& name : preset_names()) {
        INFO("preset " << name);
        const SceneDef scene = preset_scene(name);
        check_same(parse_scene(to_toml(scene), "round-trip.toml"), scene);
    }

    SceneDef awkward = preset_scene("two-drops");
    awkward.name = "quote \" backslash \\ newline \n tab \t é";
    awkward.simulation.dt = 0.004;
    awkward.simulation.epsilon = 1e-6;
    awkward.simulation.gravity = {0.1 + 0.2, -9.81};
    awkward.solver.tolerance = 1e-6;
    awkward.simulation.restitution = 1.0;
    awkward.simulation.seed = 9223372036854775807ULL;
    awkward.initial.perturbation_amplitude = -0.0;
    awkward.solver.method = OtMethod::lbfgs;
    awkward.solver.backend = DiagramBackend::clipper;
    awkward.solver.linear_solver = NewtonLinearSolver::conjugate_gradient;
    awkward.solver.lbfgs_memory = 7;
    awkward.output.gif = false;
    awkward.output.cell_edges = CellEdges::never;
    awkward.fluids[1].region[0] = Shape{Shape::Kind::rectangle, {}, 0.0, Box{{0.5, 0.1}, {0.9, 0.3}}, {}};
    const std::string text = to_toml(awkward);
    CHECK_THAT(text, Contains("dt = 0.004\n"));
    CHECK_THAT(text, Contains("epsilon = 1e-06\n"));
    CHECK_THAT(text, Contains("restitution = 1.0\n"));
    CHECK_THAT(text, Contains("gravity = [0.30000000000000004, -9.81]\n"));
    CHECK_THAT(text, Contains("perturbation_amplitude = -0.0\n"));
    check_same(parse_scene(text, "awkward.toml"), awkward);
}

TEST_CASE("parse errors name the file, line and key", "[scene]") {
    CHECK_THAT(error_of("name = \n"), Contains("bad.toml:1:"));
    CHECK_THAT(error_of("[box]\nmin = [0.0, 0.0\n"), Contains("bad.toml:2:"));
    CHECK_THAT(error_of(scene_text("dtt = 0.1")), Contains("bad.toml:7: unknown key simulation.dtt"));
    CHECK_THAT(error_of("colour = 1\n" + scene_text()), Contains("bad.toml:1: unknown key colour"));
    CHECK_THAT(error_of(scene_text("", "viscosity = 2")), Contains("unknown key fluid.0.viscosity"));
    CHECK_THAT(error_of(scene_text() + "[output]\nframe = 3\n"), Contains("unknown key output.frame"));
    CHECK_THAT(error_of(scene_text("dt = \"fast\"")),
               Contains("bad.toml:7: simulation.dt = \"fast\": expected a number, got a string"));
    CHECK_THAT(error_of(scene_text("steps = 2.5")), Contains("bad.toml:7: simulation.steps = 2.5: expected an integer"));
    CHECK_THAT(error_of(scene_text("gravity = [1.0]")), Contains("simulation.gravity"));
    CHECK_THAT(error_of("[simulation]\nepsilon = nan\n" + scene_text().substr(scene_text().find("[[fluid]]"))),
               Contains("bad.toml:2: simulation.epsilon = nan: must be finite"));
    CHECK_THAT(error_of(scene_text("dt = nan")), Contains("bad.toml:7: simulation.dt = nan: must be finite"));
    CHECK_THAT(error_of(scene_text("gravity = [0.0, -inf]")), Contains("bad.toml:7: simulation.gravity"));
    CHECK_THAT(error_of(scene_text("dt = -1")), Contains("bad.toml:7: simulation.dt = -1.0: must be positive"));
    CHECK_THAT(error_of(scene_text("dt = 0.0")), Contains("bad.toml:7: simulation.dt = 0.0: must be positive"));
    CHECK_THAT(error_of("[simulation]\nepsilon = 0.0\n" + scene_text().substr(scene_text().find("[[fluid]]"))),
               Contains("bad.toml:2: simulation.epsilon = 0.0: must be positive"));
    CHECK_THAT(error_of(scene_text("steps = -1")), Contains("simulation.steps = -1: must be at least 0"));
    CHECK_THAT(error_of(scene_text("restitution = 1.5")), Contains("simulation.restitution = 1.5: must lie in [0, 1]"));
    CHECK_THAT(error_of(scene_text("seed = -3")), Contains("simulation.seed = -3: out of range"));
    CHECK_THAT(error_of(scene_text() + "[solver]\ntolerance = 0\n"), Contains("solver.tolerance = 0.0: must be positive"));
    CHECK_THAT(error_of(scene_text() + "[solver]\nmethod = \"simplex\"\n"), Contains("solver.method = \"simplex\""));
    CHECK_THAT(error_of(scene_text() + "[output]\nframe_every = 0\n"), Contains("output.frame_every = 0"));
    CHECK_THAT(error_of(scene_text() + "[output]\nimage_size = 8\n"), Contains("output.image_size = 8"));
    CHECK_THAT(error_of(scene_text() + "[output]\nimage_size = 10000\n"), Contains("output.image_size = 10000: must lie in [16, 8192]"));
    CHECK_THAT(error_of(scene_text() + "[output]\ngif = 1\n"), Contains("output.gif = 1: expected true or false"));
    std::string no_particles = scene_text();
    no_particles.replace(no_particles.find("particles = 50"), 14, "particles = 0");
    CHECK_THAT(error_of(no_particles), Contains("bad.toml:9: fluid.0.particles = 0: must be at least 1"));
    CHECK_THAT(error_of(scene_text("", "density = -2")), Contains("fluid.0.density = -2.0: must be positive"));
    CHECK_THAT(error_of(scene_text("", "layout = \"grid\"")), Contains("fluid.0.layout = \"grid\""));
    CHECK_THAT(error_of("[box]\nmin = [1.0, 0.0]\nmax = [0.0, 1.0]\n" +
                        scene_text().substr(scene_text().find("[[fluid]]"))),
               Contains("bad.toml:1: box = [1.0, 0.0]–[0.0, 1.0]: empty or inverted box"));
    CHECK_THAT(error_of("name = \"x\"\n"), Contains("bad.toml: no [[fluid]]"));
    CHECK_THAT(error_of("[[fluid]]\nparticles = 3\n"), Contains("bad.toml:1: fluid.0: missing key region"));
    CHECK_THAT(error_of("[[fluid]]\nregion = [{ shape = \"disk\", radius = 0.1 }]\n"),
               Contains("bad.toml:2: fluid.0.region.0: missing key centre"));
    CHECK_THAT(error_of("[[fluid]]\nregion = [{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.0 }]\n"),
               Contains("bad.toml:2: fluid.0.region.0.radius = 0.0: must be positive"));
    CHECK_THAT(error_of("[[fluid]]\nregion = [{ shape = \"disk\", centre = [0.5, 0.5], min = [0.0, 0.0] }]\n"),
               Contains("unknown key fluid.0.region.0.min"));
    CHECK_THAT(error_of("[[fluid]]\nregion = [{ shape = \"star\" }]\n"), Contains("fluid.0.region.0.shape = \"star\""));
}

TEST_CASE("regions: outside the box and overlaps are errors naming fluid and shape, touching is fine", "[scene]") {
    const std::string disk_a = "{ shape = \"disk\", centre = [0.3, 0.5], radius = 0.2 }";
    CHECK_THAT(error_of("[[fluid]]\nname = \"water\"\n\nregion = [{ shape = \"disk\", centre = [0.5, 0.9], "
                        "radius = 0.15 }]\n"),
               Contains("bad.toml:4: fluid.0.region.0: the disk (centre [0.5, 0.9], radius 0.15) of fluid \"water\" "
                        "is not inside the box"));
    CHECK_THAT(error_of("[[fluid]]\nregion = [{ shape = \"rectangle\", min = [0.5, -0.1], max = [0.6, 0.2] }]\n"),
               Contains("fluid.0.region.0: the rectangle [0.5, -0.1]–[0.6, 0.2]"));
    // disk–disk, rectangle–rectangle, disk–rectangle, and two shapes of one fluid.
    const std::string disk_disk = error_of(two_fluids(disk_a, "{ shape = \"disk\", centre = [0.69, 0.5], radius = 0.2 }"));
    CHECK_THAT(disk_disk, Contains("bad.toml:8: fluid.1.region.0: the disk") && Contains("of fluid \"oil\" overlaps") &&
                              Contains("of fluid \"water\" (fluid.0.region.0)"));
    CHECK_THAT(error_of(two_fluids("{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.5, 0.5] }",
                                   "{ shape = \"rectangle\", min = [0.4, 0.4], max = [0.6, 0.6] }")),
               Contains("overlaps"));
    CHECK_THAT(error_of(two_fluids("{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.5, 0.5] }",
                                   "{ shape = \"disk\", centre = [0.64, 0.64], radius = 0.2 }")),
               Contains("overlaps"));
    CHECK_THAT(error_of("[[fluid]]\nparticles = 20\nregion = [" + disk_a +
                        ", { shape = \"disk\", centre = [0.6, 0.5], radius = 0.2 }]\n"),
               Contains("fluid.0.region.1") && Contains("overlaps") && Contains("(fluid.0.region.0)"));
    // Touching: disks at distance r1 + r2, a disk tangent to a rectangle's side and near its corner.
    CHECK_NOTHROW(parse_scene(two_fluids(disk_a, "{ shape = \"disk\", centre = [0.7, 0.5], radius = 0.2 }"), "ok"));
    CHECK_NOTHROW(parse_scene(two_fluids("{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.5, 0.5] }",
                                         "{ shape = \"disk\", centre = [0.7, 0.3], radius = 0.2 }"),
                              "ok"));
    CHECK_NOTHROW(parse_scene(two_fluids("{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.5, 0.5] }",
                                         "{ shape = \"disk\", centre = [0.65, 0.7], radius = 0.25 }"),
                              "ok"));
    CHECK_NOTHROW(parse_scene(two_fluids("{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.5, 0.5] }",
                                         "{ shape = \"rectangle\", min = [0.5, 0.0], max = [1.0, 0.5] }"),
                              "ok"));
}

TEST_CASE("limits: hostile scenes are refused while reading, before any layout work, naming key and value", "[scene]") {
    const auto with_region = [](const std::string& region, const std::string& extra = "") {
        return "[[fluid]]\nparticles = 50\n" + extra + "region = [" + region + "]\n";
    };
    const auto with_box = [](const std::string& min, const std::string& max, const std::string& region) {
        return "[box]\nmin = " + min + "\nmax = " + max + "\n[[fluid]]\nparticles = 50\nregion = [" + region + "]\n";
    };
    // Areas that underflow to 0 or overflow to infinity: the particle split by area would cast a NaN quota to
    // int (undefined behaviour, a hang in the audit).
    CHECK_THAT(error_of(with_region("{ shape = \"disk\", centre = [0.5, 0.5], radius = 1e-200 }")),
               Contains("fluid.0.region.0") && Contains("has area 0"));
    CHECK_THAT(error_of(with_box("[0.0, 0.0]", "[1e200, 1e200]", "{ shape = \"disk\", centre = [1.0, 1.0], radius = 1e200 }")),
               Contains("box") && Contains("overflows"));
    CHECK_THAT(error_of(with_region("{ shape = \"rectangle\", min = [0.5, 0.5], max = [0.5, 0.5000000001] }")),
               Contains("empty or inverted rectangle"));
    // A subnormal area is positive, but no cell of it can be laid out or resolved.
    CHECK_THAT(error_of(with_region("{ shape = \"disk\", centre = [0.5, 0.5], radius = 1e-160 }")),
               Contains("fluid.0.particles = 50") && Contains("mean cell side"));
    CHECK_THAT(error_of(with_region("{ shape = \"disk\", centre = [0.5, 0.5], radius = 1e-8 }")),
               Contains("must be at least 1e-06 of the box's size"));
    // Boxes: width overflowing a double (exit 1 in the audit, from the first diagram), corners beyond ±1e50,
    // sides too short to be resolved at the corners' magnitude, an area that underflows.
    CHECK_THAT(error_of(with_box("[-1e308, 0.0]", "[1e308, 1.0]", "{ shape = \"disk\", centre = [0.0, 0.5], radius = 0.2 }")),
               Contains("bad.toml:1: box = [-1e+308, 0.0]–[1e+308, 1.0]: its width, height or area (inf) overflows a double"));
    CHECK_THAT(error_of(with_box("[0.0, 0.0]", "[1e60, 1e60]", "{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.2 }")),
               Contains("its corners must lie within ±1e+50"));
    CHECK_THAT(error_of(with_box("[1e15, 0.0]", "[1.0000000001e15, 1.0]", "{ shape = \"disk\", centre = [1e15, 0.5], radius = 0.01 }")),
               Contains("its sides must be at least 1e-50 long and at least 1e-06 of its largest corner coordinate"));
    CHECK_THAT(error_of(with_box("[0.0, 0.0]", "[1e-200, 1e-200]", "{ shape = \"disk\", centre = [5e-201, 5e-201], radius = 1e-201 }")),
               Contains("its sides must be at least 1e-50 long"));
    // Counts: the particle maximum comes with what the run would need; the documented ranges of the others.
    CHECK_THAT(error_of(with_region("{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.2 }"), {"fluid.0.particles=1000000000"}),
               Contains("--set fluid.0.particles=1000000000: fluid.0.particles = 1000000000: more than the 10000000 "
                        "particles otfluid runs (a run needs about 2.7 kB per particle: about 2700 GB for 1000000000)"));
    CHECK_THAT(error_of(two_fluids("{ shape = \"disk\", centre = [0.3, 0.5], radius = 0.2 }",
                                   "{ shape = \"disk\", centre = [0.7, 0.5], radius = 0.2 }"),
                        {"fluid.0.particles=6000000", "fluid.1.particles=6000000"}),
               Contains("fluid: the fluids have 12000000 particles in all: more than the 10000000"));
    CHECK_THAT(error_of(scene_text() + "[solver]\nlbfgs_memory = 2000000000\n"),
               Contains("solver.lbfgs_memory = 2000000000: must lie in [1, 1000]"));
    CHECK_THAT(error_of(scene_text() + "[initial]\nrelax_iterations = 100000\n"),
               Contains("initial.relax_iterations = 100000: must lie in [0, 1000]"));
    CHECK_THAT(error_of(scene_text("steps = 99999999999999999999")), Contains("bad.toml:7"));
    CHECK_THAT(error_of(scene_text(), {"simulation.steps=99999999999999999999"}), Contains("--set simulation.steps"));
}

TEST_CASE("limits: nesting deeper than the parser's stack allows is refused before parsing, naming the line", "[scene]") {
    // 10⁵ dotted parts crashed toml++ (SIGSEGV, a recursion per level); every nesting form is counted.
    const auto repeat = [](const std::string& part, int times) {
        std::string text;
        for (int k = 0; k < times; ++k) text += part;
        return text;
    };
    const std::string nested = "tables, arrays and key parts nested";
    CHECK_THAT(error_of("name = \"x\"\na" + repeat(".a", 100000) + " = 1\n"), Contains("bad.toml:2: " + nested + " 100001 deep"));
    CHECK_THAT(error_of("[a" + repeat(".a", 100000) + "]\n"), Contains("bad.toml:1: " + nested + " 100001 deep"));
    CHECK_THAT(error_of("[[a" + repeat(".a", 40) + "]]\n"), Contains("bad.toml:1: " + nested + " 42 deep"));
    CHECK_THAT(error_of("[a" + repeat(".a", 20) + "]\nb" + repeat(".b", 20) + " = 1\n"), Contains("bad.toml:2: " + nested + " 42 deep"));
    CHECK_THAT(error_of("x = " + repeat("[", 3000) + repeat("]", 3000) + "\n"), Contains(nested + " 3001 deep"));
    CHECK_THAT(error_of("x = " + repeat("{ a.b = ", 20) + "1" + repeat(" }", 20) + "\n"), Contains(nested + " 41 deep"));
    // Dots, brackets and braces inside strings and comments are not nesting.
    CHECK_THAT(error_of("name = \"" + repeat("a.[{", 1000) + "\"\n# " + repeat("[{.", 1000) + "\n" + "\"quoted." +
                        repeat(".", 100) + "\" = '''\n" + repeat("[", 100) + "\n'''\n"),
               Contains("unknown key quoted"));
    CHECK_NOTHROW(parse_scene(scene_text(), "ok.toml"));
    // --set: the key's parts and the value's nesting, with the argument shortened in the message.
    const std::string deep_key = "a" + repeat(".a", 60000) + "=1";
    const std::string key_error = error_of(scene_text(), {deep_key});
    CHECK_THAT(key_error, Contains("a key of more than 32 parts") && Contains("(120003 characters)"));
    CHECK(key_error.size() < 300);
    CHECK_THAT(error_of(scene_text(), {"box.min={" + repeat("a.", 40) + "a=1}"}), Contains("--set box.min=") && Contains(nested + " 42 deep"));
    const std::string long_value = error_of(scene_text(), {"box.min=[" + repeat("1,", 50000) + "1]"});
    CHECK_THAT(long_value, Contains("box.min") && Contains("characters)"));
    CHECK(long_value.size() < 600);
}

TEST_CASE("regions may also be written as [[fluid.region]] tables", "[scene]") {
    const SceneDef scene = parse_scene("[[fluid]]\nname = \"a\"\n[[fluid.region]]\nshape = \"disk\"\n"
                                       "centre = [0.25, 0.25]\nradius = 0.1\n[[fluid.region]]\nshape = \"rectangle\"\n"
                                       "min = [0.5, 0.5]\nmax = [0.9, 0.6]\n[[fluid]]\nname = \"b\"\n"
                                       "region = [{ shape = \"disk\", centre = [0.7, 0.2], radius = 0.1 }]\n",
                                       "tables.toml");
    REQUIRE(scene.fluids.size() == 2);
    REQUIRE(scene.fluids[0].region.size() == 2);
    CHECK(scene.fluids[0].region[1].kind == Shape::Kind::rectangle);
    CHECK(scene.fluids[0].region[1].rectangle == Box{{0.5, 0.5}, {0.9, 0.6}});
    CHECK(scene.fluids[1].region[0].centre == Vec2{0.7, 0.2});
    CHECK_THAT(error_of("[[fluid]]\n[[fluid.region]]\nshape = \"disk\"\ncentre = [0.5, 0.5]\nradius = 0.1\nmin = 1\n"),
               Contains("bad.toml:6: unknown key fluid.0.region.0.min"));
}

TEST_CASE("fluid volume: filling the box means no air", "[scene]") {
    const SceneDef full = parse_scene(
        "[[fluid]]\nparticles = 30\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.3] },"
        " { shape = \"rectangle\", min = [0.0, 0.3], max = [1.0, 1.0] }]\n",
        "full.toml");
    CHECK_FALSE(full.free_surface());
    const Simulation sim = make_simulation(full);
    CHECK_FALSE(sim.stepper.free_surface);
    CHECK(sim.state.positions.size() == 30);
    CHECK(parse_scene(scene_text(), "air.toml").free_surface());
}

TEST_CASE("overrides: dotted keys set values and are validated", "[scene]") {
    const std::vector<std::string> overrides{"simulation.dt=0.001", "fluid.0.density = 2", "solver.method=lbfgs",
                                             "initial.relax_iterations=3", "box.max=[2.0, 1.0]",
                                             "fluid.0.region.0.radius=0.1", "name=\"renamed\""};
    const SceneDef scene = preset_scene("drop", overrides);
    CHECK(scene.simulation.dt == 0.001);
    CHECK(scene.fluids[0].density == 2.0);
    CHECK(scene.solver.method == OtMethod::lbfgs);
    CHECK(scene.initial.relax_iterations == 3);
    CHECK(scene.box.max == Vec2{2.0, 1.0});
    CHECK(scene.fluids[0].region[0].radius == 0.1);
    CHECK(scene.name == "renamed");
    CHECK(scene.simulation.epsilon == preset_scene("drop").simulation.epsilon);

    const auto error = [](std::string o) {
        try {
            (void)preset_scene("drop", std::vector<std::string>{o});
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    CHECK_THAT(error("simulation.dt=-1"), Contains("--set simulation.dt=-1: simulation.dt = -1.0: must be positive"));
    CHECK_THAT(error("simulation.dtt=1"), Contains("--set simulation.dtt=1: unknown key simulation.dtt"));
    CHECK_THAT(error("simulatio.dt=1"), Contains("--set simulatio.dt=1: unknown key simulatio"));
    CHECK_THAT(error("simulation.dt=\"x\""), Contains("expected a number"));
    CHECK_THAT(error("simulation.dt=1e"), Contains("--set simulation.dt=1e: simulation.dt = \"1e\": expected a number"));
    CHECK_THAT(error("simulation.dt=[1,"), Contains("--set simulation.dt=[1,: [1, is not a TOML value"));
    CHECK_THAT(error("simulation.dt"), Contains("expected dotted.key=value"));
    CHECK_THAT(error("fluid.3.density=1"), Contains("fluid has 1 entries, 3 is not the index of one"));
    CHECK_THAT(error("name.x=1"), Contains("name is a string, not a table"));
    CHECK_THAT(error("fluid.0.region.0.radius=0.9"), Contains("--set fluid.0.region.0.radius=0.9: fluid.0.region.0"));
}

TEST_CASE("load_scene reads a file, validate_scene checks scenes built in code", "[scene]") {
    const std::filesystem::path file = std::filesystem::path(OTFLUID_SOURCE_DIR) / "scenes" / "drop.toml";
    check_same(load_scene(file), preset_scene("drop"));
    CHECK_THROWS_WITH(load_scene("/nonexistent/scene.toml"), Contains("cannot read scene file /nonexistent/scene.toml: no such file"));
    const std::vector<std::string> set{"simulation.steps=7"};
    CHECK(load_scene(file, set).simulation.steps == 7);

    SceneDef scene = preset_scene("drop");
    scene.simulation.dt = -1.0;
    CHECK_THROWS_WITH(validate_scene(scene), Contains("scene drop: simulation.dt = -1.0: must be positive"));
    CHECK_THROWS_WITH(make_simulation(scene), Contains("simulation.dt"));
    scene = preset_scene("drop");
    scene.fluids.clear();
    CHECK_THROWS_WITH(make_simulation(scene), Contains("at least one [[fluid]]"));
}

TEST_CASE("stability_warning: outside the measured stable region, a warning naming the fluid, ω dt and S", "[scene]") {
    // dt = 0.02: ω dt = 0.02 / 0.0093 = 2.15 in drop, past the region of docs/validation.md.
    const std::string fast = stability_warning(preset_scene("drop", std::vector<std::string>{"simulation.dt=0.02"}));
    CHECK_THAT(fast, Contains("fluid.0 (\"water\"): ω dt = 2.15") && Contains("make dt smaller"));
    // S = ε²ρ|g|/h = 0.1 × 100 = 10: far softer than any run of the maps.
    const std::string soft = stability_warning(preset_scene("drop", std::vector<std::string>{"simulation.epsilon=0.093", "simulation.dt=0.001"}));
    CHECK_THAT(soft, Contains("S = 10.1") && Contains("softness"));
    // ω dt = 0.0075 / 0.0093 = 0.81: inside the region Newton on CGAL was measured stable in, outside the
    // smaller one of L-BFGS and the clipper.
    CHECK(stability_warning(preset_scene("drop", std::vector<std::string>{"simulation.dt=0.0075"})).empty());
    CHECK_THAT(stability_warning(preset_scene("drop", std::vector<std::string>{"simulation.dt=0.0075", "solver.method=lbfgs"})),
               Contains("above ω dt = 0.6"));
    // rayleigh-taylor's light fluid is the one with the larger ω dt: named when dt grows.
    const std::string light = stability_warning(preset_scene("rayleigh-taylor", std::vector<std::string>{"simulation.dt=0.02"}));
    CHECK_THAT(light, Contains("fluid.1 (\"light\")"));
}

TEST_CASE("the integrator and the adaptive step's keys reach the stepper, and bad values name the key", "[scene]") {
    const std::vector<std::string> keys{"simulation.integrator=\"verlet\"", "simulation.adaptive=true",
                                        "simulation.max_relative_move=0.25", "simulation.max_cfl=0.3"};
    const SceneDef scene = preset_scene("drop", keys);
    const StepperDef def = make_stepper_def(scene);
    CHECK(def.integrator == Integrator::verlet);
    CHECK(def.adaptive);
    CHECK(def.max_relative_move == 0.25);
    CHECK(def.max_cfl == 0.3);
    CHECK(parse_scene(to_toml(scene), "again") == scene);
    CHECK_THROWS_WITH(preset_scene("drop", std::vector<std::string>{"simulation.integrator=\"rk4\""}),
                      Contains("simulation.integrator") && Contains("verlet"));
    CHECK_THROWS_WITH(preset_scene("drop", std::vector<std::string>{"simulation.max_relative_move=0"}),
                      Contains("simulation.max_relative_move") && Contains("positive"));
    // With the adaptive step every sub-step keeps ω τ ≤ 0.5, so a large ω dt is no longer outside the maps.
    CHECK_FALSE(stability_warning(preset_scene("drop", std::vector<std::string>{"simulation.dt=0.02"})).empty());
    CHECK(stability_warning(preset_scene("drop", std::vector<std::string>{"simulation.dt=0.02", "simulation.adaptive=true"})).empty());
}

TEST_CASE("simulation.end_time sets the step count, and must be a whole number of steps that steps agrees with", "[scene]") {
    // dt = 0.0025, so 0.3 s is 120 steps (0.3 / 0.0025 is 119.99999999999999 in doubles: within 1e-9).
    const auto drop = [](std::vector<std::string> keys) {
        keys.insert(keys.begin(), "simulation.dt=0.0025");
        return preset_scene("drop", keys);
    };
    const SceneDef timed = drop({"simulation.end_time=0.3"});
    CHECK(timed.simulation.steps == 120);
    CHECK(step_count(timed.simulation) == 120);
    CHECK(parse_scene(to_toml(timed), "again") == timed);
    // The preset's own steps = 200 gives way to the override; an override of steps to an end time in the file.
    const SceneDef longer = parse_scene(to_toml(timed), "again", std::vector<std::string>{"simulation.steps=150"});
    CHECK(longer.simulation.steps == 150);
    CHECK(longer.simulation.end_time == 0.0);
    // Given in the same place they must agree.
    CHECK(drop({"simulation.end_time=0.3", "simulation.steps=120"}) == timed);
    CHECK_THROWS_WITH(drop({"simulation.end_time=0.3", "simulation.steps=100"}),
                      Contains("simulation.steps = 100 disagrees with simulation.end_time = 0.3 s (120 steps"));
    std::string both = to_toml(timed);
    REQUIRE(both.find("\nsteps = 120\n") != std::string::npos);
    both.replace(both.find("\nsteps = 120\n"), 13, "\nsteps = 121\n");
    CHECK_THROWS_WITH(parse_scene(both, "both.toml"), Contains("both.toml:") && Contains("give one of them"));
    CHECK_THROWS_WITH(drop({"simulation.end_time=0.301"}),
                      Contains("simulation.end_time = 0.301 s is not a whole number of steps") && Contains("120.4"));
    CHECK_THROWS_WITH(drop({"simulation.end_time=0.001"}),
                      Contains("not a whole number of steps"));
    // Without end_time the count is steps; a scene built in code is checked too.
    CHECK(step_count(preset_scene("drop").simulation) == preset_scene("drop").simulation.steps);
    SceneDef code = preset_scene("drop");
    code.simulation.end_time = 0.0101;
    CHECK_THROWS_WITH(validate_scene(code), Contains("simulation.end_time") && Contains("whole number of steps"));
}

TEST_CASE("output.frame_interval and dump_interval set frame_every and dump_every by the rule of end_time and steps", "[scene]") {
    // drop: dt = 0.005, frame_every = 2 in the file.
    const auto drop = [](std::vector<std::string> keys) { return preset_scene("drop", keys); };
    const SceneDef timed = drop({"output.frame_interval=0.03", "output.dump_interval=0.1"});
    CHECK(timed.output.frame_every == 6);
    CHECK(timed.output.dump_every == 20);
    CHECK(parse_scene(to_toml(timed), "again") == timed);
    // Halving dt doubles the counts: the intervals in seconds stay.
    const SceneDef finer = drop({"output.frame_interval=0.03", "output.dump_interval=0.1", "simulation.dt=0.0025"});
    CHECK(finer.output.frame_every == 12);
    CHECK(finer.output.dump_every == 40);
    // The later source wins: an override of the count clears the interval in the file.
    const SceneDef counted = parse_scene(to_toml(timed), "again", std::vector<std::string>{"output.frame_every=3"});
    CHECK(counted.output.frame_every == 3);
    CHECK(counted.output.frame_interval == 0.0);
    CHECK(counted.output.dump_every == 20);
    CHECK(counted.output.dump_interval == 0.1);
    // Given in the same place they must agree; an interval that is not a whole number of steps names the ratio.
    CHECK(drop({"output.frame_interval=0.03", "output.frame_every=6"}) == drop({"output.frame_interval=0.03"}));
    CHECK_THROWS_WITH(drop({"output.frame_interval=0.03", "output.frame_every=5"}),
                      Contains("output.frame_every = 5 disagrees with output.frame_interval = 0.03 s (6 steps of dt = 0.005)"));
    CHECK_THROWS_WITH(drop({"output.dump_interval=0.0123"}),
                      Contains("--set output.dump_interval=0.0123") &&
                          Contains("output.dump_interval = 0.0123 s is not a whole number of steps of simulation.dt = 0.005") &&
                          Contains("dump_interval / dt = 2.46"));
    CHECK_THROWS_WITH(drop({"output.frame_interval=0.001"}), Contains("frame_interval / dt = 0.2"));
    CHECK_THROWS_WITH(drop({"output.frame_interval=-1"}), Contains("output.frame_interval") && Contains("negative"));
    CHECK_THROWS_WITH(drop({"output.frame_interval=1e300"}), Contains("more than 2147483647 steps"));
    // In a file, the message names the line.
    std::string file = to_toml(timed);
    REQUIRE(file.find("\nframe_every = 6\n") != std::string::npos);
    file.replace(file.find("\nframe_every = 6\n"), 16, "\nframe_every = 7\n");
    CHECK_THROWS_WITH(parse_scene(file, "both.toml"), Contains("both.toml:") && Contains("give one of them"));
    // A scene built in code gives both, in agreement.
    SceneDef code = preset_scene("drop");
    code.output.frame_interval = 0.03;
    CHECK_THROWS_WITH(validate_scene(code), Contains("output.frame_every = 2") && Contains("6 steps"));
    code.output.frame_every = 6;
    CHECK_NOTHROW(validate_scene(code));
    code.output.dump_interval = 0.0101;
    CHECK_THROWS_WITH(validate_scene(code), Contains("output.dump_interval") && Contains("whole number of steps"));
}

TEST_CASE("simulation.gravity takes expressions in t: read, checked, written back, and the stepper's body force", "[scene][gravity]") {
    const std::string shaken = "gravity = [\"0.5 * sin(4 * t)\", -9.81]\n";
    const SceneDef scene = parse_scene(scene_text(shaken), "shaken.toml");
    CHECK(scene.simulation.gravity_expressions == GravityExpressions{"0.5 * sin(4 * t)", "-9.81"});
    // The vector is the value at t = 0, which the layouts, the softness and the energies use.
    CHECK(scene.simulation.gravity == Vec2{0.0, -9.81});
    CHECK(gravity_at(scene.simulation, 0.3) == Vec2{0.5 * std::sin(4 * 0.3), -9.81});
    CHECK(parse_scene(to_toml(scene), "again") == scene);
    CHECK_THAT(to_toml(scene), Contains("gravity = [\"0.5 * sin(4 * t)\", \"-9.81\"]"));
    // The stepper adds g(t) − g(0) to every particle.
    const StepperDef def = make_stepper_def(scene);
    REQUIRE(def.body_force);
    std::vector<Vec2> a(3, Vec2{1.0, 2.0});
    const std::vector<Vec2> x(3);
    def.body_force(0.3, x, a);
    for (const Vec2 ai : a) {
        CHECK_THAT(ai.x, WithinAbs(1.0 + 0.5 * std::sin(1.2), 1e-15));
        CHECK(ai.y == 2.0);
    }
    // Constant gravity, as numbers or as expressions without t: no body force, nothing to pay.
    CHECK_FALSE(make_stepper_def(preset_scene("drop")).body_force);
    const SceneDef still = parse_scene(scene_text("gravity = [\"0\", \"-2 * 4.905\"]\n"), "still.toml");
    CHECK(still.simulation.gravity == Vec2{0.0, -9.81});
    CHECK_FALSE(make_stepper_def(still).body_force);
    CHECK(parse_scene(to_toml(still), "again") == still);
    // The softness uses g(0): a gravity that starts vertical and tilts later.
    CHECK(softness(parse_scene(scene_text("gravity = [\"3 * t\", \"-9.81\"]\n"), "tilt.toml"), 0) ==
          softness(parse_scene(scene_text(), "plain.toml"), 0));
    // Refused, naming the file line, the key and the component.
    CHECK_THAT(error_of(scene_text("gravity = [\"0.5 * x\", -9.81]\n")),
               Contains("bad.toml:7: simulation.gravity") && Contains("its x component \"0.5 * x\" names x") &&
                   Contains("in t only"));
    CHECK_THAT(error_of(scene_text("gravity = [0.0, \"-9.81 + y\"]\n")), Contains("its y component") && Contains("names y"));
    CHECK_THAT(error_of(scene_text("gravity = [\"sin(\", -9.81]\n")), Contains("simulation.gravity") && Contains("sin("));
    CHECK_THAT(error_of(scene_text("gravity = [\"1 / t\", -9.81]\n")), Contains("simulation.gravity") && Contains("not finite"));
    CHECK_THAT(error_of(scene_text("gravity = [\"t, 1\", -9.81]\n")), Contains("is a list of 2 values"));
    CHECK_THAT(error_of(scene_text("gravity = [true, -9.81]\n")), Contains("simulation.gravity") && Contains("a boolean"));
    CHECK_THAT(error_of(scene_text(), {"simulation.gravity=[\"sin(t)\", \"\"]"}),
               Contains("--set simulation.gravity") && Contains("its y component is empty"));
    // An initial velocity stays in x and y.
    CHECK_THAT(error_of(scene_text("", "velocity = [\"t\", 0.0]\n")), Contains("velocity") && Contains("names t"));
    // A scene built in code gives the vector with its expressions.
    SceneDef code = preset_scene("tank");
    code.simulation.gravity_expressions = {"0.5 * sin(4 * t)", "-9.0"};
    CHECK_THROWS_WITH(validate_scene(code), Contains("simulation.gravity") && Contains("gravity_at(simulation, 0)"));
    code.simulation.gravity = gravity_at(code.simulation, 0.0);
    CHECK(code.simulation.gravity == Vec2{0.0, -9.0});
    CHECK_NOTHROW(validate_scene(code));
}

TEST_CASE("a shaken scene steps as the stepper with the same body force written by hand", "[scene][gravity]") {
    // One particle in a free-surface box: its cell is a disk about it, so only gravity moves it.
    const std::string text = "[simulation]\ndt = 0.01\nintegrator = \"verlet\"\ngravity = [\"2 * cos(5 * t)\", -9.81]\n"
                             "[solver]\ntolerance = 1e-12\n[[fluid]]\nparticles = 1\n"
                             "region = [{ shape = \"disk\", centre = [0.5, 0.8], radius = 0.01 }]\n";
    const SceneDef scene = parse_scene(text, "one.toml");
    const Simulation simulation = make_simulation(scene);
    StepperDef by_hand = simulation.stepper;
    by_hand.body_force = [](double t, std::span<const Vec2>, std::span<Vec2> a) {
        for (Vec2& ai : a) ai.x += 2.0 * std::cos(5.0 * t) - 2.0;   // the change from g(0) = (2, −9.81)
    };
    Stepper shaken(simulation.stepper, simulation.state);
    Stepper reference(by_hand, simulation.state);
    for (int k = 0; k < 20; ++k) {
        REQUIRE(shaken.step().ok());
        REQUIRE(reference.step().ok());
    }
    CHECK_THAT(shaken.state().positions[0].x, WithinAbs(reference.state().positions[0].x, 1e-14));
    CHECK_THAT(shaken.state().velocities[0].x, WithinAbs(reference.state().velocities[0].x, 1e-13));
    // It moved: x − x0 ≈ 2 (1 − cos 5t) / 25 at t = 0.2.
    CHECK_THAT(shaken.state().positions[0].x - 0.5, WithinAbs(2.0 * (1.0 - std::cos(1.0)) / 25.0, 1e-4));
}

TEST_CASE("layouts are deterministic from the seed", "[scene]") {
    const SceneDef scene = preset_scene("two-drops");
    const Simulation a = make_simulation(scene);
    const Simulation b = make_simulation(scene);
    CHECK(a.state.positions == b.state.positions);  // bit for bit
    const std::vector<std::string> seed{"simulation.seed=2"};
    const Simulation c = make_simulation(preset_scene("two-drops", seed));
    REQUIRE(c.state.positions.size() == a.state.positions.size());
    std::size_t same = 0;
    for (std::size_t i = 0; i < a.state.positions.size(); ++i) same += a.state.positions[i] == c.state.positions[i];
    CHECK(same == 0);
}

namespace {
bool within(const Shape& shape, Vec2 p, double margin) {
    if (shape.kind == Shape::Kind::disk) return norm(p - shape.centre) <= shape.radius + margin;
    return p.x >= shape.rectangle.min.x - margin && p.x <= shape.rectangle.max.x + margin &&
           p.y >= shape.rectangle.min.y - margin && p.y <= shape.rectangle.max.y + margin;
}
}  // namespace

TEST_CASE("relaxed layout: the fluid starts at rest on its OT cells", "[scene]") {
    // Every relaxed particle sits at (nearly) the centroid of its cell: no spring force at t = 0, so a
    // drop falls as one body instead of dispersing (it did, before the layout settled on OT cells).
    // dam-break's block rests on the floor and settles to its sag below the centroids instead (below).
    for (const char* name : {"drop", "two-drops"}) {
        INFO("preset " << name);
        const SceneDef scene = preset_scene(name);
        const Simulation sim = make_simulation(scene);
        const OtResult ot = solve_ot(sim.state.positions, sim.stepper.target_areas, ot_def(sim.stepper), sim.state.weights);
        REQUIRE(ot.converged());
        const double h = std::sqrt(sim.stepper.target_areas[0]);
        double largest = 0.0, mean = 0.0;
        for (std::size_t i = 0; i < sim.state.positions.size(); ++i) {
            const double offset = norm(ot.diagram.cells[i].centroid - sim.state.positions[i]);
            largest = std::max(largest, offset);
            mean += offset;
        }
        mean /= static_cast<double>(sim.state.positions.size());
        INFO("mean offset " << mean / h << " h, largest " << largest / h << " h");
        CHECK(mean < 0.02 * h);
        CHECK(largest < 0.2 * h);
    }
}

TEST_CASE("relaxed layout: points inside their shapes and evenly spread", "[scene]") {
    for (const char* name : {"drop", "dam-break", "two-drops"}) {
        INFO("preset " << name);
        const SceneDef scene = preset_scene(name);
        const Simulation sim = make_simulation(scene);
        std::size_t i = 0;
        for (const FluidDef& fluid : scene.fluids) {
            const double h = std::sqrt(fluid.area() / fluid.particles);
            const std::size_t first = i;
            // Every point inside its region, even where the settled free surface bulges past it.
            for (int k = 0; k < fluid.particles; ++k, ++i) {
                bool inside = false;
                for (const Shape& shape : fluid.region) inside = inside || within(shape, sim.state.positions[i], 0.0);
                CHECK(inside);
            }
            // Lloyd iterations leave no two points much closer than a cell size (random points would).
            double closest = 1e300;
            for (std::size_t p = first; p < i; ++p)
                for (std::size_t q = first; q < p; ++q)
                    closest = std::min(closest, norm(sim.state.positions[p] - sim.state.positions[q]));
            CHECK(closest > 0.3 * h);
        }
    }
    // Several shapes of one fluid share its particles by area (largest remainder).
    const SceneDef split = parse_scene(
        "[[fluid]]\nparticles = 10\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.5, 0.25] },"
        " { shape = \"rectangle\", min = [0.5, 0.0], max = [1.0, 0.5] }]\n",
        "split.toml");
    const Simulation sim = make_simulation(split);
    int in_first = 0;
    for (const Vec2 p : sim.state.positions) in_first += split.fluids[0].region[0].contains(p) && p.x < 0.5;
    CHECK(in_first == 3);  // quotas 3.33 and 6.67: the larger remainder gets the tenth particle
}

TEST_CASE("perturbation: y += a cos(2πk x/W) sin(πy/H), inside the box", "[scene]") {
    const std::vector<std::string> small = test::small_preset_overrides("rayleigh-taylor", 400);
    std::vector<std::string> flat_overrides = small, sine = small;
    flat_overrides.push_back("initial.perturbation_amplitude=0.0");
    sine.push_back("initial.perturbation_shape=sine");
    const SceneDef flat = preset_scene("rayleigh-taylor", flat_overrides);
    const SceneDef wavy = preset_scene("rayleigh-taylor", sine);
    const Simulation a = make_simulation(flat);
    const Simulation b = make_simulation(wavy);
    REQUIRE(a.state.positions.size() == b.state.positions.size());
    for (std::size_t i = 0; i < a.state.positions.size(); ++i) {
        const Vec2 p = a.state.positions[i];
        const double expected = p.y + 0.02 * std::cos(2.0 * std::numbers::pi * p.x) * std::sin(std::numbers::pi * p.y);
        CHECK(b.state.positions[i].x == p.x);
        CHECK_THAT(b.state.positions[i].y, WithinAbs(expected, 1e-15));
    }
}

namespace {
// The tank as the closed-form square lattice of docs/math.md (H1)-(H4): 50 × 20 squares of side 0.02.
std::vector<std::string> square_tank(std::vector<std::string> more = {}) {
    more.insert(more.begin(), {"fluid.0.lattice=square", "fluid.0.particles=1000"});
    return more;
}

// Kinetic over potential energy after `steps` steps of a scene solved to `tolerance`.
double kinetic_ratio_after(const SceneDef& scene, int steps, double tolerance) {
    const Simulation sim = make_simulation(scene);
    StepperDef def = sim.stepper;
    def.solver.tolerance = tolerance;
    Stepper stepper(def, sim.state);
    for (int k = 0; k < steps; ++k) REQUIRE(stepper.step().ok());
    return stepper.energies().kinetic / stepper.energies().potential;
}
}  // namespace

TEST_CASE("hydrostatic layout: the square tank is the closed-form lattice at rest", "[scene]") {
    const SceneDef scene = preset_scene("tank", square_tank());
    const Simulation sim = make_simulation(scene);
    REQUIRE(sim.state.positions.size() == 1000);
    const double h = 0.02;
    const double s = scene.simulation.epsilon * scene.simulation.epsilon * scene.fluids[0].density * 9.81;
    // Rows below the top: y_k = h/2 − s + k h (eq. (H3)); columns at (j + 1/2) h.
    CHECK_THAT(sim.state.positions[0].x, WithinAbs(0.5 * h, 1e-15));
    CHECK_THAT(sim.state.positions[0].y, WithinAbs(0.5 * h - s, 1e-15));
    CHECK_THAT(sim.state.positions[50 * 18 + 7].y, WithinAbs(0.5 * h - s + 18 * h, 1e-14));

    // A real check of the derivation: the OT solution at these positions has every centroid s above its site.
    OtDef def = ot_def(sim.stepper);
    def.solver.tolerance = 1e-11;
    const OtResult ot = solve_ot(sim.state.positions, sim.stepper.target_areas, def);
    REQUIRE(ot.converged());
    double worst = 0.0;
    for (std::size_t i = 0; i < sim.state.positions.size(); ++i) {
        const Vec2 offset = ot.diagram.cells[i].centroid - sim.state.positions[i];
        worst = std::max(worst, norm(offset - Vec2{0.0, s}));
    }
    CHECK(worst < 1e-6 * h);

    // The square lattice is an equilibrium but an unstable one (docs/scenes.md, "hydrostatic layout"):
    // noise grows e-fold every ~7 steps and saturates near KE = 1e-3 PE after ~230 steps. Solving to
    // 1e-10 leaves only round-off to grow, so the 200 steps stay at KE ~ 4e-6 PE whatever the solver.
    StepperDef tight = sim.stepper;
    tight.solver.tolerance = 1e-10;
    Stepper stepper(tight, sim.state);
    for (int k = 0; k < 200; ++k) REQUIRE(stepper.step().ok());
    const Energies e = stepper.energies();
    CHECK(e.kinetic < 1e-3 * e.potential);
}

TEST_CASE("hydrostatic layout: wrong lattices are errors that say what to change", "[scene]") {
    CHECK_THROWS_WITH(preset_scene("tank", square_tank({"fluid.0.particles=1001"})),
                      Contains("--set fluid.0.particles=1001: fluid.0.particles: 1001 particles are not whole rows of 50 "
                               "columns") &&
                          Contains("try 1000 particles"));
    CHECK_THROWS_WITH(preset_scene("tank", square_tank({"fluid.0.particles=1092"})), Contains("21 rows of 52 square cells"));
    // The count the message suggests makes a tank that runs (docs/cli.md once suggested one that did not).
    for (const int requested : {400, 416, 1001, 1092, 5000}) {
        INFO("requested " << requested);
        std::string message;
        try {
            (void)preset_scene("tank", square_tank({"fluid.0.particles=" + std::to_string(requested)}));
        } catch (const Error& e) {
            message = e.what();
        }
        const auto at = message.find("try ");
        REQUIRE(at != std::string::npos);
        const int suggested = std::stoi(message.substr(at + 4));
        const SceneDef fixed = preset_scene("tank", square_tank({"fluid.0.particles=" + std::to_string(suggested)}));
        CHECK(make_simulation(fixed).state.positions.size() == static_cast<std::size_t>(suggested));
    }
    CHECK_THROWS_WITH(preset_scene("tank", square_tank({"fluid.0.region.0.min=[0.0, 0.1]"})), Contains("rests on its floor"));
    CHECK_THROWS_WITH(preset_scene("tank", square_tank({"simulation.epsilon=0.05"})),
                      Contains("too soft") && Contains("smaller than 0.0319"));
    // Below S = 1/12 the top row's disks leave the bottom corners of their cells to the air (eq. (H4)).
    CHECK_THROWS_WITH(preset_scene("tank", square_tank({"simulation.epsilon=0.0129"})),
                      Contains("too stiff") && Contains("at least 0.01303"));
    CHECK(make_simulation(preset_scene("tank", square_tank({"simulation.epsilon=0.01304"}))).state.positions.size() == 1000);
    const Simulation single =
        make_simulation(preset_scene("tank", square_tank({"fluid.0.particles=50", "fluid.0.region.0.max=[1.0, 0.02]"})));
    CHECK(single.state.positions.size() == 50);

    // The hexagonal lattice: whole rows of round(sqrt(n W / H · √3/2)) columns, about √3/2 of a column high.
    // The nearest count the same check accepts, 966 and 1034 being as near (ties go to the smaller).
    CHECK_THROWS_WITH(preset_scene("tank", std::vector<std::string>{"fluid.0.particles=1000"}),
                      Contains("1000 particles are not whole rows of 47 columns") && Contains("try 966 particles"));
    CHECK(preset_scene("tank", std::vector<std::string>{"fluid.0.particles=966"}).fluids[0].particles == 966);
    // Layers share their columns and their lattice, and rest on one another.
    const std::string two_layers =
        "[simulation]\nepsilon = 0.012\n[[fluid]]\nname = \"bottom\"\ndensity = 2.0\nlayout = \"hydrostatic\"\n"
        "particles = 1000\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.3] }]\n"
        "[[fluid]]\nname = \"top\"\nlayout = \"hydrostatic\"\nparticles = 600\n"
        "region = [{ shape = \"rectangle\", min = [0.0, 0.3], max = [1.0, 0.5] }]\n";
    CHECK_THROWS_WITH(parse_scene(two_layers, "layers.toml"),
                      Contains("layers.toml:7: fluid.0.particles: 1000 particles are not whole rows of 54 columns") &&
                          Contains("try 1026"));
    CHECK_THROWS_WITH(parse_scene(two_layers, "layers.toml", std::vector<std::string>{"fluid.0.particles=1026"}),
                      Contains("fluid.1.particles: 600 particles are not whole rows of the 54 columns hydrostatic "
                               "layers share (those of fluid.0)") &&
                          Contains("try 594 particles"));
    CHECK_THROWS_WITH(parse_scene(two_layers, "layers.toml",
                                  std::vector<std::string>{"fluid.0.particles=1026", "fluid.1.particles=594",
                                                           "fluid.1.region.0.min=[0.0, 0.31]"}),
                      Contains("fluid.1.region.0") && Contains("is not the top 0.3 of fluid.0"));
    CHECK_THROWS_WITH(parse_scene(two_layers, "layers.toml",
                                  std::vector<std::string>{"fluid.0.particles=1026", "fluid.1.particles=594",
                                                           "fluid.1.lattice=square"}),
                      Contains("fluid.1.lattice: hydrostatic layers share their lattice"));
    CHECK(make_simulation(parse_scene(two_layers, "layers.toml",
                                      std::vector<std::string>{"fluid.0.particles=1026", "fluid.1.particles=594"}))
              .setup.warning.empty());
}

TEST_CASE("hydrostatic layout: the hexagonal tank settles to a stable rest", "[scene]") {
    const SceneDef tank = preset_scene("tank");
    const Simulation sim = make_simulation(tank);
    CHECK(sim.setup.warning.empty());
    CHECK(sim.setup.settle_iterations > 0);
    // Every particle its sag below its cell's centroid (eq. (H9)), checked by a solve of its own.
    OtDef def = ot_def(sim.stepper);
    def.solver.tolerance = 1e-11;
    const OtResult ot = solve_ot(sim.state.positions, sim.stepper.target_areas, def, sim.state.weights);
    REQUIRE(ot.converged());
    const double h = std::sqrt(sim.stepper.target_areas[0]);
    const double s = tank.simulation.epsilon * tank.simulation.epsilon * 9.81;
    double worst = 0.0;
    for (std::size_t i = 0; i < sim.state.positions.size(); ++i)
        worst = std::max(worst, norm(ot.diagram.cells[i].centroid - sim.state.positions[i] - Vec2{0.0, s}));
    INFO("worst offset from rest " << worst / h << " h");
    CHECK(worst < 1e-3 * h);
    // Stable: what the settling left and the solver's tolerance stay small over 400 steps, where the
    // square lattice's noise grows e-fold every ~7 steps.
    const double hexagonal = kinetic_ratio_after(tank, 400, 1e-10);
    const double square = kinetic_ratio_after(preset_scene("tank", square_tank()), 400, 1e-10);
    INFO("KE/PE after 400 steps: hexagonal " << hexagonal << ", square " << square);
    CHECK(hexagonal < 1e-5);
    CHECK(square > 100.0 * hexagonal);
}

TEST_CASE("hydrostatic layout: stratified layers, the pressure continuous and hydrostatic across the interface", "[scene]") {
    // Two layers on a square lattice (closed form (H5)-(H7)): heavy below, light above, air on top. The face
    // pressure of a horizontal edge (docs/math.md (V2)) is the same from both sides and is ρ g × the depth.
    const std::string text =
        "[simulation]\nepsilon = 0.014\n[[fluid]]\nname = \"heavy\"\ndensity = 2.0\nlayout = \"hydrostatic\"\n"
        "lattice = \"square\"\nparticles = 600\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.24] }]\n"
        "[[fluid]]\nname = \"light\"\nlayout = \"hydrostatic\"\nlattice = \"square\"\nparticles = 400\n"
        "region = [{ shape = \"rectangle\", min = [0.0, 0.24], max = [1.0, 0.4] }]\n";
    const SceneDef scene = parse_scene(text, "layers.toml");
    const Simulation sim = make_simulation(scene);
    REQUIRE(sim.state.positions.size() == 1000);
    OtDef def = ot_def(sim.stepper, true);
    def.solver.tolerance = 1e-12;
    const OtResult ot = solve_ot(sim.state.positions, sim.stepper.target_areas, def, sim.state.weights);
    REQUIRE(ot.converged());
    const double h = 0.02, eps2 = 0.014 * 0.014, g = 9.81;
    const auto expected = [&](double y) { return y >= 0.24 ? g * (0.4 - y) : g * 0.16 + 2.0 * g * (0.24 - y); };
    double worst = 0.0, worst_jump = 0.0;
    int faces = 0;
    for (const SharedEdge& edge : ot.diagram.edges) {
        const Vec2 a = sim.state.positions[static_cast<std::size_t>(edge.i)];
        const Vec2 b = sim.state.positions[static_cast<std::size_t>(edge.j)];
        if (std::abs(a.x - b.x) > 1e-9 || std::max(a.y, b.y) > 0.37) continue;  // horizontal faces below the top row
        // The face is the lower cell's top edge.
        const std::size_t lower = a.y < b.y ? static_cast<std::size_t>(edge.i) : static_cast<std::size_t>(edge.j);
        const std::size_t upper = lower == static_cast<std::size_t>(edge.i) ? static_cast<std::size_t>(edge.j)
                                                                             : static_cast<std::size_t>(edge.i);
        double top = -1e300;
        for (const CellVertex& v : ot.diagram.cells[lower].boundary) top = std::max(top, v.start.y);
        const auto face_pressure = [&](std::size_t i) {
            const double dy = top - sim.state.positions[i].y;
            return (ot.weights[i] - h * h / 12.0 - dy * dy) / (2.0 * eps2);
        };
        worst_jump = std::max(worst_jump, std::abs(face_pressure(lower) - face_pressure(upper)));
        worst = std::max(worst, std::abs(face_pressure(lower) - expected(top)));
        ++faces;
    }
    const double scale = expected(0.0);
    INFO(faces << " faces: worst jump " << worst_jump / scale << ", worst error " << worst / scale << " of the floor pressure");
    CHECK(faces > 800);
    CHECK(worst_jump < 1e-7 * scale);
    CHECK(worst < 1e-6 * scale);
}

TEST_CASE("hydrostatic layout: a Rayleigh–Taylor stack starts at rest, up to its perturbation", "[scene]") {
    std::vector<std::string> small = test::small_preset_overrides("rayleigh-taylor", 500);
    std::vector<std::string> flat = small;
    flat.push_back("initial.perturbation_amplitude=0.0");
    // At rest without the perturbation: no spring burst, only what the settling left.
    const double rest = kinetic_ratio_after(preset_scene("rayleigh-taylor", flat), 40, 1e-10);
    INFO("KE/PE after 40 steps at rest " << rest);
    CHECK(rest < 1e-6);
    // With it, the motion is linear in the amplitude: half the displacement, a quarter of the energy.
    const auto kinetic_with = [&](const std::string& amplitude) {
        std::vector<std::string> overrides = small;
        overrides.push_back("initial.perturbation_amplitude=" + amplitude);
        return kinetic_ratio_after(preset_scene("rayleigh-taylor", overrides), 40, 1e-10);
    };
    const double full = kinetic_with("0.004");
    const double half = kinetic_with("0.002");
    INFO("KE/PE after 40 steps: a = 0.004: " << full << ", a = 0.002: " << half);
    CHECK(full > 50.0 * rest);
    CHECK_THAT(full / half, WithinRel(4.0, 0.1));

    // The displacement is the eigenmode's: its projection on cos κx is a W/(2κ) (tanh(κH/2) · 2) (eq. (V4)).
    std::vector<std::string> wavy = small;
    wavy.push_back("initial.perturbation_amplitude=0.004");
    const Simulation a = make_simulation(preset_scene("rayleigh-taylor", flat));
    const Simulation b = make_simulation(preset_scene("rayleigh-taylor", wavy));
    const double kappa = 2.0 * std::numbers::pi;
    double projection = 0.0, wall_flux = 0.0;
    for (std::size_t i = 0; i < a.state.positions.size(); ++i) {
        const Vec2 p = a.state.positions[i];
        const Vec2 moved = b.state.positions[i] - p;
        projection += a.stepper.target_areas[i] * moved.y * std::cos(kappa * p.x);
        if (p.x < 0.02 || p.x > 0.98) wall_flux = std::max(wall_flux, std::abs(moved.x));
    }
    const double expected = 0.004 / (2.0 * kappa) * 2.0 * std::tanh(kappa * 0.25);
    CHECK_THAT(projection, WithinRel(expected, 0.03));
    CHECK(wall_flux < 0.004 * kappa * 0.02 * 1.1);
}

TEST_CASE("a column on the floor fills its rectangle at step 0, relaxed or hydrostatic", "[scene]") {
    // dam-break: the column rests behind a gate at x = 0.4, removed at t = 0 (relaxed: settled towards that
    // rest for relax_iterations iterations; hydrostatic: to rest). At the first solve its particles lie in
    // the region, no air opens inside it, and its front is at the gate.
    const std::vector<std::string> hydrostatic{"fluid.0.layout=hydrostatic", "fluid.0.particles=1008"};
    for (const auto& overrides : {std::vector<std::string>{}, hydrostatic}) {
        const SceneDef scene = preset_scene("dam-break", overrides);
        INFO("layout " << to_string(scene.fluids[0].layout));
        const Simulation sim = make_simulation(scene);
        CHECK(sim.setup.warning.empty());
        const Shape& block = scene.fluids[0].region[0];
        for (const Vec2 p : sim.state.positions) CHECK(block.contains(p));
        const Stepper stepper(sim.stepper, sim.state, {.keep_boundaries = true});
        REQUIRE(stepper.initial_report().ok());
        const double h = std::sqrt(sim.stepper.target_areas[0]);
        double front = 0.0;
        for (const Cell& cell : stepper.solve().diagram.cells) {
            bool on_floor = false;
            for (const CellVertex& v : cell.boundary) on_floor = on_floor || v.start.y < 1e-12;
            if (!on_floor) continue;
            for (const CellVertex& v : cell.boundary) front = std::max(front, v.start.x);
        }
        INFO("front at " << front << ", h = " << h);
        CHECK(std::abs(front - 0.4) < 0.25 * h);
        const InteriorAirReport air = interior_air(stepper.solve().diagram, sim.state.positions, stepper.solve().weights);
        INFO(air.air_pockets << " pockets, fluid fraction " << air.fluid_fraction());
        CHECK(air.fluid_fraction() > 0.999);
        CHECK(air.isolated_cells == 0);
    }
}

TEST_CASE("initial velocity: constants and expressions in x, y, written back as given", "[scene]") {
    const std::string vortex = "velocity = [\"sin(pi * x) * cos(pi * y)\", \"-cos(pi * x) * sin(pi * y)\"]";
    const SceneDef scene = parse_scene(scene_text("", vortex), "v.toml");
    CHECK(scene.fluids[0].velocity.x == "sin(pi * x) * cos(pi * y)");
    const Simulation sim = make_simulation(scene);
    for (std::size_t i = 0; i < sim.state.positions.size(); ++i) {
        const Vec2 p = sim.state.positions[i];
        const double pi = std::numbers::pi;
        CHECK_THAT(sim.state.velocities[i].x, WithinAbs(std::sin(pi * p.x) * std::cos(pi * p.y), 1e-14));
        CHECK_THAT(sim.state.velocities[i].y, WithinAbs(-std::cos(pi * p.x) * std::sin(pi * p.y), 1e-14));
    }
    // Numbers stay numbers, expressions strings; the scene reads back equal.
    const SceneDef mixed = parse_scene(scene_text("", "velocity = [0.5, \"2 * y\"]"), "v.toml");
    const std::string written = to_toml(mixed);
    CHECK_THAT(written, Contains("velocity = [0.5, \"2 * y\"]"));
    check_same(parse_scene(written, "written.toml"), mixed);
    check_same(parse_scene(to_toml(scene), "written.toml"), scene);
    const Simulation constant = make_simulation(parse_scene(scene_text("", "velocity = [0.0, -1]"), "v.toml"));
    for (const Vec2 v : constant.state.velocities) CHECK(v == Vec2{0.0, -1.0});
    // Overrides take the same TOML.
    const SceneDef drop = preset_scene("drop", std::vector<std::string>{"fluid.0.velocity=[\"-100 * (x - 0.5)\", 0.0]"});
    CHECK(drop.fluids[0].velocity == VelocityDef{"-100 * (x - 0.5)", "0.0"});
}

TEST_CASE("initial velocity: bad expressions name the file, line, key, component and muparser's reason", "[scene]") {
    CHECK_THAT(error_of(scene_text("", "velocity = [\"-100*x\", \"sin(\"]")),
               Contains("bad.toml:10: fluid.0.velocity = [\"-100*x\", \"sin(\"]: its y component \"sin(\": Unexpected "
                        "end of expression at position 5"));
    CHECK_THAT(error_of(scene_text("", "velocity = [\"z + 1\", 0.0]")),
               Contains("its x component \"z + 1\": Unexpected token \"z\" found at position 0"));
    CHECK_THAT(error_of(scene_text("", "velocity = [\" \", 0.0]")), Contains("its x component is empty"));
    CHECK_THAT(error_of(scene_text("", "velocity = [1.0, 2.0, 3.0]")), Contains("bad.toml:10: fluid.0.velocity") &&
                                                                         Contains("expected [x, y], each a number"));
    CHECK_THAT(error_of(scene_text("", "velocity = [true, 0.0]")), Contains("got a boolean"));
    CHECK_THAT(error_of(scene_text("", "velocity = [nan, 0.0]")), Contains("must be finite"));
    CHECK_THAT(error_of(scene_text(), {"fluid.0.velocity=[\"sqrt(\", 0]"}),
               Contains("--set fluid.0.velocity=[\"sqrt(\", 0]: fluid.0.velocity"));
    // Parses, but is not finite at some particle: make_simulation says where.
    const SceneDef bad = parse_scene(scene_text("", "velocity = [\"sqrt(x - 0.5)\", 0.0]"), "v.toml");
    CHECK_THROWS_WITH(make_simulation(bad), Contains("scene t: fluid.0.velocity = [\"sqrt(x - 0.5)\", 0.0]") &&
                                                Contains("must be finite"));
}

TEST_CASE("lattice layout: square and hexagonal lattices filling rectangles and disks", "[scene]") {
    const std::string rectangle = "[[fluid]]\nlayout = \"lattice\"\nlattice = \"square\"\nparticles = 200\n"
                                  "region = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.5] }]\n";
    const Simulation square = make_simulation(parse_scene(rectangle, "l.toml"));
    REQUIRE(square.state.positions.size() == 200);
    // 20 columns of 10 rows, at the middles of their cells, row by row.
    for (int k = 0; k < 10; ++k)
        for (int j = 0; j < 20; ++j)
            CHECK(norm(square.state.positions[static_cast<std::size_t>(20 * k + j)] - Vec2{(j + 0.5) / 20.0, (k + 0.5) / 20.0}) < 1e-15);
    const Simulation hexagonal =
        make_simulation(parse_scene(rectangle, "l.toml", std::vector<std::string>{"fluid.0.lattice=hexagonal",
                                                                                 "fluid.0.particles=170"}));
    REQUIRE(hexagonal.state.positions.size() == 170);
    CHECK_THAT(hexagonal.state.positions[0].x, WithinAbs(0.25 / 17.0, 1e-15));   // rows staggered by half a column
    CHECK_THAT(hexagonal.state.positions[17].x, WithinAbs(0.75 / 17.0, 1e-15));
    CHECK_THAT(error_of(rectangle, {"fluid.0.particles=201"}),
               Contains("fluid.0.particles = 201: 201 particles make no square lattice filling the 1.0 × 0.5 rectangle") &&
                   Contains("try 200"));

    // A disk holds the points of whole shells around its centre: 1, then 5, 9, 13, 21, ... on a square one.
    const std::string disk = "[[fluid]]\nlayout = \"lattice\"\nlattice = \"square\"\nparticles = 5\n"
                             "region = [{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.2 }]\n";
    const Simulation five = make_simulation(parse_scene(disk, "d.toml"));
    CHECK(five.state.positions[0] == Vec2{0.5, 0.5});
    for (std::size_t i = 1; i < 5; ++i) CHECK_THAT(norm(five.state.positions[i] - Vec2{0.5, 0.5}), WithinRel(0.2 / 1.207106781, 1e-9));
    CHECK_THAT(error_of(disk, {"fluid.0.particles=6"}), Contains("6 particles cut a shell") && Contains("try 5 or 9"));
    const Simulation seven =
        make_simulation(parse_scene(disk, "d.toml", std::vector<std::string>{"fluid.0.lattice=hexagonal", "fluid.0.particles=7"}));
    for (std::size_t i = 1; i < 7; ++i) CHECK_THAT(norm(seven.state.positions[i] - Vec2{0.5, 0.5}), WithinRel(0.2 / ((1.0 + std::sqrt(3.0)) / 2.0), 1e-9));
    for (const Vec2 p : seven.state.positions) CHECK(squared_norm(p - Vec2{0.5, 0.5}) < 0.04);
    // Unsettled: the particles stay exactly where the lattice put them, however many steps' solves follow.
    CHECK(seven.state.velocities == std::vector<Vec2>(7, Vec2{}));
}

TEST_CASE("file layout: positions and velocities from a CSV file or a state dump", "[scene]") {
    namespace fs = std::filesystem;
    const fs::path folder = test::scratch_folder("scene", "file-layout");
    test::write_text(folder / "start.csv", "x,y,vx,vy\n0.25,0.5,1.0,-1.0\n0.5,0.5,0.0,0.5\n0.75,0.5,-1.0,0.0\n");
    const std::string text = "[[fluid]]\nlayout = \"file\"\nfile = \"start.csv\"\nparticles = 3\n"
                             "region = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.2] }]\n";
    test::write_text(folder / "scene.toml", text);
    // Relative to the scene file's folder, kept absolute.
    const SceneDef scene = load_scene(folder / "scene.toml");
    CHECK(fs::path(scene.fluids[0].file) == (folder / "start.csv").lexically_normal());
    check_same(parse_scene(to_toml(scene), "written.toml"), scene);
    const Simulation sim = make_simulation(scene);
    CHECK(sim.state.positions == std::vector<Vec2>{{0.25, 0.5}, {0.5, 0.5}, {0.75, 0.5}});
    CHECK(sim.state.velocities == std::vector<Vec2>{{1.0, -1.0}, {0.0, 0.5}, {-1.0, 0.0}});
    CHECK_THAT(sim.stepper.target_areas[0], WithinRel(0.2 / 3.0, 1e-15));
    // A velocity other than the default replaces the file's.
    const Simulation moving = make_simulation(load_scene(folder / "scene.toml", std::vector<std::string>{"fluid.0.velocity=[0.0, \"x\"]"}));
    CHECK(moving.state.velocities[2] == Vec2{0.0, 0.75});

    // A dump of a two-fluid run: each fluid reads its own rows.
    const SceneDef two = preset_scene("two-drops", std::vector<std::string>{"fluid.0.particles=40", "fluid.1.particles=30"});
    const Simulation run = make_simulation(two);
    Stepper stepper(run.stepper, run.state);
    for (int k = 0; k < 3; ++k) REQUIRE(stepper.step().ok());
    write_state_dump(folder / "dump.csv", make_state_dump(stepper));
    const std::string dump = (folder / "dump.csv").string();
    const SceneDef resumed = preset_scene("two-drops", std::vector<std::string>{
        "fluid.0.particles=40", "fluid.1.particles=30", "fluid.0.layout=file", "fluid.1.layout=file",
        "fluid.0.file=" + dump, "fluid.1.file=" + dump});
    const Simulation again = make_simulation(resumed);
    CHECK(again.state.positions == stepper.state().positions);
    CHECK(again.state.velocities == stepper.state().velocities);

    // Checking a scene reads no file (so that --resume needs none): the errors come when the simulation is
    // made, and name the key, the file and what is wrong.
    const auto made = [&](const std::vector<std::string>& overrides) {
        return make_simulation(load_scene(folder / "scene.toml", overrides));
    };
    CHECK_NOTHROW(load_scene(folder / "scene.toml", std::vector<std::string>{"fluid.0.particles=4"}));
    CHECK_THROWS_WITH(made({"fluid.0.particles=4"}),
                      Contains("fluid.0.file = \"") && Contains("3 particles, but fluid.0.particles = 4: set it to 3"));
    test::write_text(folder / "outside.csv", "x,y\n0.5,1.5\n");
    CHECK_THROWS_WITH(made({"fluid.0.file=" + (folder / "outside.csv").string(), "fluid.0.particles=1"}),
                      Contains("outside.csv:2: the particle at [0.5, 1.5] lies outside the box"));
    test::write_text(folder / "half.csv", "x,y,vx\n0.5,0.5,1.0\n");
    CHECK_THROWS_WITH(made({"fluid.0.file=" + (folder / "half.csv").string(), "fluid.0.particles=1"}),
                      Contains("both vx and vy, or neither"));
    test::write_text(folder / "no_y.csv", "x\n0.5\n");
    CHECK_THROWS_WITH(made({"fluid.0.file=" + (folder / "no_y.csv").string(), "fluid.0.particles=1"}),
                      Contains("no column \"y\""));
    CHECK_NOTHROW(load_scene(folder / "scene.toml", std::vector<std::string>{"fluid.0.file=missing.csv"}));
    CHECK_THROWS_WITH(made({"fluid.0.file=missing.csv"}), Contains("scene scene: fluid.0.file = \"") &&
                                                                 Contains("missing.csv") && Contains("no such file"));
    CHECK_THROWS_WITH(load_scene(folder / "scene.toml", std::vector<std::string>{"fluid.0.layout=relaxed"}),
                      Contains("only layout = \"file\" reads a file"));
    CHECK_THROWS_WITH(load_scene(folder / "scene.toml", std::vector<std::string>{"fluid.0.file=\"\""}),
                      Contains("layout = \"file\" needs the file"));
}

TEST_CASE("interface perturbation: a wavenumber the lattice cannot carry or an amplitude that folds it are errors", "[scene]") {
    // Once every position was NaN (sinh overflowed) and the run wrote a folder; at amplitude 5 particles left
    // the box and the first solve failed. Both are refused while reading, naming the key and the bound.
    CHECK_THROWS_WITH(preset_scene("rayleigh-taylor", std::vector<std::string>{"initial.perturbation_wavenumber=1000"}),
                      Contains("initial.perturbation_wavenumber = 1000") && Contains("at most 21"));
    CHECK_THROWS_WITH(preset_scene("rayleigh-taylor", std::vector<std::string>{"initial.perturbation_amplitude=5.0"}),
                      Contains("initial.perturbation_amplitude = 5.0") && Contains("too large"));
    CHECK_THROWS_WITH(preset_scene("rayleigh-taylor", std::vector<std::string>{"initial.perturbation_amplitude=-5.0"}),
                      Contains("too large"));
    // The largest accepted wavenumber and an amplitude just under the bound make finite states inside the box.
    for (const auto& overrides : {std::vector<std::string>{"initial.perturbation_wavenumber=21",
                                                           "initial.perturbation_amplitude=0.003"},
                                  std::vector<std::string>{"initial.perturbation_amplitude=0.075"}}) {
        const SceneDef scene = preset_scene("rayleigh-taylor", overrides);
        const Simulation sim = make_simulation(scene);
        for (const Vec2 p : sim.state.positions) {
            CHECK(std::isfinite(p.x));
            CHECK(scene.box.contains(p));
        }
    }
}

TEST_CASE("particles_rounding = nearest: the count the layout makes, nearest to the one asked for", "[scene]") {
    // Exact (the default) refuses 1200 on the tank with a suggestion; nearest takes that suggestion.
    const std::string suggestion = [] {
        try {
            (void)preset_scene("tank", std::vector<std::string>{"fluid.0.particles=1200"});
        } catch (const Error& e) {
            const std::string message = e.what();
            return message.substr(message.find("try ") + 4, message.find(" particles (the nearest") - message.find("try ") - 4);
        }
        return std::string("no error");
    }();
    const SceneDef tank = preset_scene("tank", std::vector<std::string>{"fluid.0.particles=1200", "fluid.0.particles_rounding=nearest"});
    CHECK(std::to_string(tank.fluids[0].particles) == suggestion);
    CHECK(tank.fluids[0].particles_rounding == CountRounding::nearest);
    // It round-trips, and an accepted count stays as it is.
    check_same(parse_scene(to_toml(tank), "written.toml"), tank);
    CHECK(preset_scene("tank", std::vector<std::string>{"fluid.0.particles_rounding=nearest"}).fluids[0].particles == 1034);
    // A scene built in code: round_particle_counts says what it changed.
    SceneDef built = preset_scene("tank");
    built.fluids[0].particles = 1200;
    CHECK_THROWS_WITH(make_simulation(built), Contains("try " + suggestion));
    built.fluids[0].particles_rounding = CountRounding::nearest;
    const std::vector<std::string> notes = round_particle_counts(built);
    REQUIRE(notes.size() == 1);
    CHECK(notes[0] == "fluid.0.particles: 1200 -> " + suggestion + " (the nearest count the hydrostatic layout makes)");
    CHECK(built == tank);
    // Layers from the floor up: the upper layer's multiple of the rounded lower layer's columns.
    const std::string two_layers =
        "[simulation]\nepsilon = 0.012\n[[fluid]]\nname = \"top\"\nlayout = \"hydrostatic\"\nparticles = 600\n"
        "particles_rounding = \"nearest\"\nregion = [{ shape = \"rectangle\", min = [0.0, 0.3], max = [1.0, 0.5] }]\n"
        "[[fluid]]\nname = \"bottom\"\ndensity = 2.0\nlayout = \"hydrostatic\"\nparticles = 1000\n"
        "particles_rounding = \"nearest\"\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.3] }]\n";
    const SceneDef layers = parse_scene(two_layers, "layers.toml");
    CHECK(layers.fluids[1].particles == 1026);
    CHECK(layers.fluids[0].particles == 594);
    // A lattice disk closes its shells: 6 is 5 on a square lattice; relaxed fluids keep their count.
    const SceneDef disk = parse_scene("[[fluid]]\nlayout = \"lattice\"\nlattice = \"square\"\nparticles = 6\n"
                                      "particles_rounding = \"nearest\"\n"
                                      "region = [{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.2 }]\n",
                                      "d.toml");
    CHECK(disk.fluids[0].particles == 5);
    CHECK(make_simulation(disk).state.positions.size() == 5);
    CHECK(parse_scene(scene_text("", "particles_rounding = \"nearest\""), "r.toml").fluids[0].particles == 50);
    CHECK_THAT(error_of(scene_text("", "particles_rounding = \"about\"")),
               Contains("bad.toml:10: fluid.0.particles_rounding = \"about\": must be exact or nearest"));
}

TEST_CASE("simulation.softness sets epsilon from the softness of fluid 0, so the model stays as N changes", "[scene]") {
    const auto scene_at = [](long particles) {
        return preset_scene("dam-break", std::vector<std::string>{"fluid.0.particles=" + std::to_string(particles),
                                                                  "simulation.softness=0.1"});
    };
    const SceneDef coarse = scene_at(500);
    const SceneDef fine = scene_at(2000);
    // S = ε² ρ |g| / h holds at both counts, and ε falls as h^½ = N^-¼: four times the particles, ε / √2.
    CHECK_THAT(softness(coarse, 0), WithinRel(0.1, 1e-12));
    CHECK_THAT(softness(fine, 0), WithinRel(0.1, 1e-12));
    CHECK_THAT(coarse.simulation.epsilon / fine.simulation.epsilon, WithinRel(std::sqrt(2.0), 1e-12));
    CHECK(coarse.simulation.epsilon == epsilon_for_softness(coarse, 0.1));
    // Written back, the scene reads back the same, ε and softness both in it.
    CHECK(parse_scene(to_toml(fine), "round-trip") == fine);
    // An ε given after the softness wins, and clears it; one given with it (the same level) must agree.
    std::string soft(preset_text("dam-break"));
    soft.replace(soft.find("epsilon = 0.0125"), 16, "softness = 0.1");
    CHECK(parse_scene(soft, "soft.toml").simulation.epsilon == epsilon_for_softness(parse_scene(soft, "soft.toml"), 0.1));
    const SceneDef later = parse_scene(soft, "soft.toml", std::vector<std::string>{"simulation.epsilon=0.02"});
    CHECK(later.simulation.epsilon == 0.02);
    CHECK(later.simulation.softness == 0.0);
    CHECK_THROWS_WITH(preset_scene("dam-break", std::vector<std::string>{"simulation.softness=0.1", "simulation.epsilon=0.02"}),
                      Contains("simulation.epsilon = 0.02 disagrees"));
    std::string text(preset_text("dam-break"));
    text.replace(text.find("epsilon = 0.0125"), 16, "epsilon = 0.0125\nsoftness = 0.1");
    CHECK_THROWS_WITH(parse_scene(text, "both.toml"), Contains("both.toml:13: simulation.epsilon = 0.0125 disagrees with "
                                                                "simulation.softness = 0.1"));
    CHECK_THROWS_WITH(preset_scene("dam-break", std::vector<std::string>{"simulation.softness=0.1", "simulation.gravity=[0, 0]"}),
                      Contains("simulation.softness = 0.1") && Contains("needs gravity"));
    CHECK_THROWS_WITH(preset_scene("dam-break", std::vector<std::string>{"simulation.softness=-1"}),
                      Contains("simulation.softness") && Contains("must not be negative"));
    // A scene built in code is checked, not changed: its ε must be the one its softness gives.
    SceneDef in_code = fine;
    in_code.simulation.epsilon *= 1.5;
    CHECK_THROWS_WITH(validate_scene(in_code), Contains("simulation.epsilon") && Contains("disagrees"));
    in_code.simulation.epsilon = epsilon_for_softness(in_code, in_code.simulation.softness);
    CHECK_NOTHROW(validate_scene(in_code));
}

TEST_CASE("a fluid far softer than the stability maps reach is refused, with the epsilon that fixes it", "[scene]") {
    // density = 1000 at the drop's ε: S = ε² ρ |g| / h ≈ 100, particles that would sink through their cells.
    const std::vector<std::string> dense{"fluid.0.density=1000"};
    CHECK_THROWS_WITH(preset_scene("drop", dense),
                      Contains("--set fluid.0.density=1000: fluid.0.density = 1000") && Contains("softness S") &&
                          Contains("refuses S above 20") && Contains("simulation.softness = 0.1"));
    // The fix the message names is accepted and gives S = 0.1; a scene built in code is checked alike.
    const SceneDef fixed = preset_scene("drop", std::vector<std::string>{"fluid.0.density=1000", "simulation.softness=0.1"});
    CHECK_THAT(softness(fixed, 0), WithinRel(0.1, 1e-12));
    SceneDef in_code = preset_scene("drop");
    in_code.fluids[0].density = 1000.0;
    CHECK_THROWS_WITH(validate_scene(in_code), Contains("fluid.0.density") && Contains("refuses S above 20"));
    // At the limit's edge: S just below 20 passes.
    in_code.fluids[0].density *= 0.99 * SceneLimits::max_softness / softness(in_code, 0);
    CHECK_NOTHROW(validate_scene(in_code));
}
