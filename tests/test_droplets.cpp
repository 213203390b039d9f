// Drops with surface tension (docs/math.md (D1)-(D5), docs/scenes.md "Presets"): the pressurised start that
// balances the springs against the surface-tension force, so that a drop with σ > 0 starts at rest, and the
// droplets preset, two drops that merge.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/otfluid.hpp"

using namespace otfluid;

namespace {

// A disk of radius 0.5 with σ = 1 and no gravity, N = 150: h = 0.072, the step of (C9) at c = 0.25.
SceneDef capillary_drop(const std::string& pressure) {
    const double h = std::sqrt(std::numbers::pi * 0.25 / 150.0);
    const double pi3 = std::numbers::pi * std::numbers::pi * std::numbers::pi;
    const double dt = 0.25 * std::sqrt(h * h * h / pi3);
    const std::string text = "name = \"capillary-drop\"\n[box]\nmin = [-1.0, -1.0]\nmax = [1.0, 1.0]\n[simulation]\n"
                             "gravity = [0.0, 0.0]\nepsilon = 0.02\nintegrator = \"verlet\"\n[solver]\ntolerance = 1e-8\n"
                             "[initial]\npressure = \"" + pressure + "\"\n[[fluid]]\nparticles = 150\nsurface_tension = 1.0\n"
                             "region = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 0.5 }]\n";
    SceneDef scene = parse_scene(text, "capillary-drop.toml");
    scene.simulation.dt = dt;
    return scene;
}

struct RestRun {
    double start_surface = 0.0;   // the surface energy at t = 0
    double largest_kinetic = 0.0; // over the run
    double largest_drift = 0.0;   // |E(t) − E(0)| / E(0), E kinetic + springs + surface
};
// `periods` periods 2π ε √ρ of the springs.
RestRun run_at_rest(const SceneDef& scene, double periods) {
    const Simulation simulation = make_simulation(scene);
    REQUIRE(simulation.setup.warning.empty());
    Stepper stepper(simulation.stepper, simulation.state);
    const Energies start = stepper.energies();
    RestRun run;
    run.start_surface = start.surface;
    const long steps = std::lround(periods * 2.0 * std::numbers::pi * scene.simulation.epsilon / scene.simulation.dt);
    for (long k = 0; k < steps; ++k) {
        const StepReport report = stepper.step();
        REQUIRE(report.ok());
        const Energies e = stepper.energies();
        run.largest_kinetic = std::max(run.largest_kinetic, e.kinetic);
        run.largest_drift = std::max(run.largest_drift, std::abs(e.total() / start.total() - 1.0));
    }
    return run;
}

// Whether the cells form one body: every cell reached from cell 0 through shared edges.
bool one_body(const PowerDiagram& diagram) {
    std::vector<int> parent(diagram.cells.size());
    std::iota(parent.begin(), parent.end(), 0);
    const auto root = [&](int i) {
        while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
        return i;
    };
    for (const SharedEdge& e : diagram.edges) parent[static_cast<std::size_t>(root(e.i))] = root(e.j);
    for (std::size_t i = 0; i < parent.size(); ++i)
        if (root(static_cast<int>(i)) != root(0)) return false;
    return true;
}

}  // namespace

TEST_CASE("a drop with surface tension started with initial.pressure flow stays at rest, the layout bursts",
          "[droplets][initial_state]") {
    // (D3): the start balances the springs against the surface force. The drop's surface energy is then
    // near σ 2πR (the scallops of (C8) add a few %), and over a spring period its kinetic energy stays
    // below 10⁻⁴ of it. Started as laid out, the cloud of beads holds several times that surface energy and
    // releases it into the flow (C9): the comparison that fails if the start stops balancing the force.
    const double circle = 2.0 * std::numbers::pi * 0.5;
    const RestRun balanced = run_at_rest(capillary_drop("flow"), 1.0);
    INFO("balanced start: surface " << balanced.start_surface << ", largest kinetic " << balanced.largest_kinetic);
    CHECK(balanced.start_surface > circle);
    CHECK(balanced.start_surface < 1.1 * circle);
    CHECK(balanced.largest_kinetic < 1e-4 * balanced.start_surface);
    CHECK(balanced.largest_drift < 1e-6);
    const RestRun layout = run_at_rest(capillary_drop("none"), 1.0);
    INFO("layout start: surface " << layout.start_surface << ", largest kinetic " << layout.largest_kinetic);
    CHECK(layout.start_surface > 2.0 * circle);
    CHECK(layout.largest_kinetic > 0.1 * circle);
}

TEST_CASE("droplets: the two drops merge into one, their surface shrinks and the energy does not grow", "[droplets][scene]") {
    // The preset at 120 particles (h = 0.051) to t = 0.35: the drops touch at t ≈ 0.1 and merge. The surface
    // energy they release goes into the flow: the total (kinetic + springs + surface) stays within 1 % of its
    // start (0.4 % measured; the first contact's steps, where the touching circles' force is not smooth (C9),
    // are what moves it: 1.6 % at twice the step), and the surface ends well below the two drops' (a merged
    // round drop has 1/√2 of it).
    const SceneDef scene = preset_scene("droplets", std::vector<std::string>{"fluid.0.particles=120", "simulation.end_time=0.35"});
    const Simulation simulation = make_simulation(scene);
    REQUIRE(simulation.setup.warning.empty());
    Stepper stepper(simulation.stepper, simulation.state);
    const Energies start = stepper.energies();
    CHECK_FALSE(one_body(stepper.solve().diagram));
    double largest_gain = 0.0;
    for (long k = 0; k < scene.simulation.steps; ++k) {
        const StepReport report = stepper.step();
        INFO("step " << k << ": " << report.message);
        REQUIRE(report.ok());
        largest_gain = std::max(largest_gain, stepper.energies().total() / start.total() - 1.0);
    }
    const Energies end = stepper.energies();
    INFO("surface " << start.surface << " -> " << end.surface << ", kinetic " << start.kinetic << " -> " << end.kinetic
                    << ", largest gain of the total " << largest_gain);
    CHECK(largest_gain < 0.01);
    CHECK(end.surface < 0.85 * start.surface);
    CHECK(end.kinetic > start.kinetic);   // the released surface energy drives the flow
    CHECK(one_body(stepper.solve().diagram));
}
