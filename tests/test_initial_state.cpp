// The initial states of the core (otfluid/initial_state.hpp), from plain inputs: errors that carry the
// layer and shape indices, the hydrostatic stack planned without building, settled as the scene settles
// it, and the hydrostatic count logic tried on every count from 100 to 5000.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/initial_state.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/scene.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;

namespace {
// The tank's layer as the core takes it: plain inputs, no scene.
HydrostaticDef tank_def(LatticeKind lattice, long particles) {
    HydrostaticDef def;
    def.box = Box{{0.0, 0.0}, {1.0, 1.0}};
    def.epsilon = 0.01;
    def.lattice = lattice;
    def.layers.push_back({Box{{0.0, 0.0}, {1.0, 0.4}}, 1.0, particles, ""});
    return def;
}
}  // namespace

TEST_CASE("initial states in the core: errors carry the layer and the shape, the scene maps them to keys", "[initial_state]") {
    // A lattice count that fills no shape: the second shape of layer 3.
    const std::vector<Shape> region{Shape{Shape::Kind::disk, {0.3, 0.5}, 0.1, {}, {}}, Shape{Shape::Kind::disk, {0.7, 0.5}, 0.1, {}, {}}};
    try {
        check_lattice(region, 12, LatticeKind::square, 3);
        FAIL("no error");
    } catch (const InitialStateError& e) {
        CHECK(e.input == LayoutInput::particles);
        CHECK(e.layer == 3);
        CHECK(e.shape == 0);
        CHECK_THAT(std::string(e.what()), Contains("layer 3 (shape 0): 6 particles (6 of them in shape 0, by area) cut a shell"));
    }
    // A stack whose second layer (index 1 here) does not rest on the first.
    HydrostaticDef def = tank_def(LatticeKind::hexagonal, 1034);
    def.layers.insert(def.layers.begin(), {Box{{0.0, 0.45}, {1.0, 0.6}}, 1.0, 470, ""});
    try {
        (void)plan_hydrostatic_stack(def);
        FAIL("no error");
    } catch (const InitialStateError& e) {
        CHECK(e.input == LayoutInput::region);
        CHECK(e.layer == 0);
        CHECK_THAT(e.reason, Contains("min.y = 0.45 is not the top 0.4 of layer 1"));
    }
    // Planning builds nothing; the stack has its sites, the same as the scene's.
    const HydrostaticStack plan = plan_hydrostatic_stack(tank_def(LatticeKind::hexagonal, 1034));
    CHECK(plan.positions.empty());
    CHECK(plan.columns == 47);
    const SceneDef tank_scene = preset_scene("tank");
    HydrostaticDef tank_inputs = tank_def(LatticeKind::hexagonal, 1034);
    tank_inputs.epsilon = tank_scene.simulation.epsilon;
    const HydrostaticStack stack = hydrostatic_stack(tank_inputs);
    const Simulation tank = make_simulation(tank_scene);
    REQUIRE(stack.positions.size() == 1034);
    CHECK(stack.positions != tank.state.positions);
    // The scene's are settled (eq. (H9)); settling the core's stack gives them bit for bit.
    HydrostaticStack settled = stack;
    (void)settle_hydrostatic_stack(settled, tank_scene.solver);
    CHECK(settled.positions == tank.state.positions);
}

TEST_CASE("hydrostatic count: every count from 100 to 5000 is accepted or refused with a count that is accepted", "[initial_state]") {
    // The count check alone (no solve): the tank on both lattices, and the upper layer of a two-layer stack.
    HydrostaticDef two = tank_def(LatticeKind::hexagonal, 1034);
    two.layers[0].rectangle.max.y = 0.3;
    two.layers[0].particles = 1026;
    two.layers.push_back({Box{{0.0, 0.3}, {1.0, 0.7}}, 2.0, 0, ""});
    struct Case {
        const char* name;
        HydrostaticDef def;
        std::size_t layer;
    };
    const std::vector<Case> cases{{"hexagonal tank", tank_def(LatticeKind::hexagonal, 0), 0},
                                  {"square tank", tank_def(LatticeKind::square, 0), 0},
                                  {"upper layer", two, 1}};
    for (const Case& c : cases) {
        int refused = 0;
        std::set<long> planned;
        for (long n = 100; n <= 5000; ++n) {
            HydrostaticDef def = c.def;
            def.layers[c.layer].particles = n;
            std::string message;
            try {
                (void)check_hydrostatic_counts(def);
            } catch (const InitialStateError& e) {
                // Too soft or too stiff for this count's cells: the message gives the ε that works instead.
                if (e.input == LayoutInput::softness) {
                    CHECK_THAT(e.reason, Contains("make ε"));
                    continue;
                }
                message = e.reason;
            }
            const long nearest = nearest_hydrostatic_count(def, c.layer, n);
            if (message.empty()) {
                if (nearest != n) FAIL(c.name << ": " << n << " is accepted, but the nearest count is " << nearest);
                continue;
            }
            ++refused;
            const auto at = message.find("try ");
            if (at == std::string::npos || nearest == 0) FAIL(c.name << ": " << n << " refused with no count: " << message);
            const long suggested = std::stol(message.substr(at + 4));
            if (suggested != nearest) FAIL(c.name << ": " << n << ": suggests " << suggested << ", nearest " << nearest);
            def.layers[c.layer].particles = suggested;
            try {
                (void)check_hydrostatic_counts(def);
            } catch (const InitialStateError& e) {
                FAIL(c.name << ": " << n << " suggests " << suggested << ", which is refused: " << e.what());
            }
            // The few distinct suggestions also pass the whole plan (a square lattice's top row too).
            if (planned.insert(suggested).second) CHECK_NOTHROW(plan_hydrostatic_stack(def));
        }
        INFO(c.name << ": " << refused << " of 4901 counts refused");
        CHECK(refused > 0);
    }
}


TEST_CASE("hydrostatic inputs out of range are errors, not hangs or NaN", "[initial_state]") {
    HydrostaticDef flat = tank_def(LatticeKind::hexagonal, 1034);
    flat.layers[0].rectangle.max.y = 0.0;  // no height: once a division by zero
    CHECK_THROWS_AS(plan_hydrostatic_stack(flat), InitialStateError);
    CHECK(nearest_hydrostatic_count(flat, 0, 1000) == 0);
    HydrostaticDef empty = tank_def(LatticeKind::hexagonal, 0);
    CHECK_THROWS_WITH(plan_hydrostatic_stack(empty), Contains("at least one particle"));
    CHECK(nearest_hydrostatic_count(empty, 0, 1000) == 966);
    HydrostaticDef soft = tank_def(LatticeKind::hexagonal, 1034);
    soft.epsilon = 0.0;
    CHECK_THROWS_AS(plan_hydrostatic_stack(soft), Error);
}

// ---- the pressurised start (docs/math.md (I1)-(I6), docs/scenes.md "Pressurised start") ------------------

namespace {
// Monaghan's drop of radius 0.3 (u = A0 (−x, y), A0 = 1, ρ = 1, no gravity) on a lattice, ε from h/ε.
SceneDef pressurised_drop(const std::string& pressure, double h_over_epsilon = 0.3) {
    SceneDef scene = parse_scene("[box]\nmin = [-0.9, -0.9]\nmax = [0.9, 0.9]\n[simulation]\ngravity = [0.0, 0.0]\n"
                                 "[initial]\npressure = \"" + pressure + "\"\n[[fluid]]\nlayout = \"lattice\"\n"
                                 "velocity = [\"-x\", \"y\"]\nparticles = 499\n"
                                 "region = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 0.3 }]\n", "drop.toml");
    scene.simulation.epsilon = std::sqrt(std::numbers::pi * 0.09 / 499.0) / h_over_epsilon;
    return scene;
}
// The springs' acceleration (c − x)/(ε² ρ) at the start against the flow's A0² x, over A0² R: {rms, max
// over the cells at least 2 h inside the surface}.
std::pair<double, double> drop_acceleration_error(const Simulation& simulation) {
    OtDef def;
    def.box = simulation.stepper.box;
    def.free_surface = true;
    OtSolver solver;
    const OtResult ot = solver.solve(simulation.state.positions, simulation.stepper.target_areas, def, simulation.state.weights);
    REQUIRE(ot.converged());
    const double eps2 = simulation.stepper.epsilon * simulation.stepper.epsilon;
    const double h = std::sqrt(simulation.stepper.target_areas[0]);
    double sum = 0.0, interior = 0.0;
    const std::size_t n = simulation.state.positions.size();
    for (std::size_t i = 0; i < n; ++i) {
        const Vec2 x = simulation.state.positions[i];
        const double error = norm((ot.diagram.cells[i].centroid - x) / eps2 - x) / 0.3;
        sum += error * error;
        if (norm(x) < 0.3 - 2.0 * h) interior = std::max(interior, error);
    }
    return {std::sqrt(sum / static_cast<double>(n)), interior};
}
}  // namespace

TEST_CASE("pressurised start: the drop's pressure and acceleration on its diagram against the closed form", "[initial_state]") {
    // p = ρ A0² (R² − r²)/2 and a = A0² x (eq. (I2)): from the pressurised sites, where no air is inside.
    const Simulation simulation = make_simulation(pressurised_drop("flow"));
    CHECK(simulation.setup.warning.empty());
    const std::size_t n = simulation.state.positions.size();
    OtDef def;
    def.box = simulation.stepper.box;
    def.free_surface = true;
    def.keep_boundaries = true;
    OtSolver solver;
    const OtResult ot = solver.solve(simulation.state.positions, simulation.stepper.target_areas, def, simulation.state.weights);
    REQUIRE(ot.converged());
    const std::vector<double> densities(n, 1.0);
    const std::vector<VelocityGradient> gradients(n, VelocityGradient{-1.0, 0.0, 0.0, 1.0});
    CHECK(gradients[0].trace_of_square() == 2.0);
    const FlowPressure flow = flow_pressure(ot.diagram, simulation.state.positions, ot.weights, true, densities, gradients, {});
    // The discrete p = 0 sits on the surface cells' arcs, r_i ≈ 0.56 h from their sites, not on the circle
    // R: with ∂p/∂r = ρ A0² R there, a shift δ of the outline is an error ρ A0² R δ in p, δ a fraction of h
    // (h/R = 0.08 here): within 0.25 ρ A0² R h of the closed form everywhere, and the centre's within 1 %.
    const double h = std::sqrt(simulation.stepper.target_areas[0]);
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Vec2 x = simulation.state.positions[i];
        worst = std::max(worst, std::abs(flow.pressure[i] - 0.5 * (0.09 - dot(x, x))));
    }
    CHECK(worst < 0.25 * 0.3 * h);
    std::size_t centre = 0;
    for (std::size_t i = 0; i < n; ++i)
        if (norm(simulation.state.positions[i]) < norm(simulation.state.positions[centre])) centre = i;
    CHECK(std::abs(flow.pressure[centre] / (0.5 * 0.09) - 1.0) < 0.01);
    // The springs hold that acceleration: the fixed point (I6) against the closed form, h/R = 0.08.
    const auto [rms, interior] = drop_acceleration_error(simulation);
    CHECK(rms < 0.1);
    CHECK(interior < 0.05);
    // Without the pressurised start the springs hold nothing of it (the lattice's cells about their sites).
    const auto [rms_none, interior_none] = drop_acceleration_error(make_simulation(pressurised_drop("none")));
    CHECK(rms_none > 0.5);
    CHECK(interior_none > 0.5);
}

TEST_CASE("pressurised start: at u = 0 it is the hydrostatic settling of (H9)", "[initial_state]") {
    // The tank's layer filling a closed box, settled by settle_hydrostatic_stack (offsets s ŷ) and by the
    // pressurised start from the same unsettled sites (offsets ε² ρ (a − g), a from the pressure Poisson
    // problem). The hydrostatic p is linear, which (I3)-(I5) solve exactly: a = 0 to round-off, and both
    // iterations solve the same x = c(x) − s ŷ, to their residuals (10⁻⁶ h here, 10⁻⁹ h or a stall there).
    const SceneDef tank_scene = preset_scene("tank");
    HydrostaticDef inputs = tank_def(LatticeKind::hexagonal, 1034);
    inputs.box = Box{{0.0, 0.0}, {1.0, 0.4}};
    inputs.epsilon = tank_scene.simulation.epsilon;
    inputs.gravity = tank_scene.simulation.gravity;
    HydrostaticStack settled = hydrostatic_stack(inputs);
    REQUIRE_FALSE(settled.free_surface);
    const std::vector<Vec2> unsettled = settled.positions;
    (void)settle_hydrostatic_stack(settled, tank_scene.solver);
    std::vector<Vec2> positions = unsettled;
    std::vector<double> weights;
    const std::vector<double> densities(positions.size(), 1.0);
    const std::vector<VelocityGradient> still(positions.size());
    PressurisedStartDef def;
    def.ot.box = settled.box;
    def.ot.free_surface = settled.free_surface;
    def.ot.solver = tank_scene.solver;
    def.epsilon = inputs.epsilon;
    def.gravity = inputs.gravity;
    const PressurisedStart start = pressurised_start(positions, weights, settled.target_areas, densities, still, def);
    REQUIRE(start.settling.warning.empty());
    CHECK(start.settling.residual < 1e-3);
    double rest = 0.0;
    for (const Vec2& a : start.flow.accelerations) rest = std::max(rest, norm(a));
    CHECK(rest < 1e-9 * norm(inputs.gravity));
    // The pressure is hydrostatic: p_i − p_j = ρ|g|(y_j − y_i) (the constant is pinned).
    const double g = norm(inputs.gravity);
    double hydrostatic = 0.0;
    for (std::size_t i = 0; i < positions.size(); ++i)
        hydrostatic = std::max(hydrostatic, std::abs((start.flow.pressure[i] - start.flow.pressure[0]) -
                                                     g * (positions[0].y - positions[i].y)));
    CHECK(hydrostatic < 1e-9 * g * 0.4);
    const double sag = settled.sags[0];
    double largest = 0.0, moved = 0.0;
    for (std::size_t i = 0; i < positions.size(); ++i) {
        largest = std::max(largest, norm(positions[i] - settled.positions[i]));
        moved = std::max(moved, norm(unsettled[i] - settled.positions[i]));
    }
    INFO("largest difference " << largest / sag << " sags; the settling moved the sites up to " << moved / sag);
    CHECK(largest < 0.1 * sag);
    CHECK(moved > 0.5 * sag);   // the comparison means something: settling moves the sites more than that
}

TEST_CASE("pressurised start: initial.pressure is checked, round-trips and is off by default", "[initial_state]") {
    const SceneDef flow = pressurised_drop("flow");
    CHECK(flow.initial.pressure == InitialPressure::flow);
    CHECK(SceneDef{}.initial.pressure == InitialPressure::none);
    CHECK(parse_scene(to_toml(flow), "again.toml") == flow);
    CHECK_THAT(to_toml(flow), Contains("pressure = \"flow\""));
    const auto fails_with = [](const std::string& text, const std::string& message) {
        try {
            (void)make_simulation(parse_scene(text, "bad.toml"));
            FAIL("no error");
        } catch (const Error& e) {
            CHECK_THAT(std::string(e.what()), Contains(message));
        }
    };
    const std::string drop = "[box]\nmin = [-0.9, -0.9]\nmax = [0.9, 0.9]\n[simulation]\ngravity = [0.0, 0.0]\n";
    const std::string fluid = "[[fluid]]\nlayout = \"lattice\"\nparticles = 499\n"
                              "region = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 0.3 }]\n";
    fails_with(drop + "[initial]\npressure = \"flows\"\n" + fluid, "initial.pressure");
    // A field that changes volume has no pressure that keeps it incompressible: refused, naming the key.
    fails_with(drop + "[initial]\npressure = \"flow\"\n" + fluid + "velocity = [\"x\", \"y\"]\n",
               "fluid.0.velocity = [\"x\", \"y\"]: initial.pressure = \"flow\" needs a divergence-free velocity");
    // With obstacles only a fluid at rest (I7): a velocity is refused, naming both keys.
    fails_with(drop + "[initial]\npressure = \"flow\"\n" + fluid + "velocity = [\"-y\", \"x\"]\n" +
                   "[[obstacle]]\nshape = \"rectangle\"\nmin = [0.5, 0.5]\nmax = [0.6, 0.6]\n",
               "initial.pressure = \"flow\": with [[obstacle]] the pressurised start holds a fluid at rest only, and "
               "fluid.0.velocity is set");
    // Off, the key changes nothing: the same state bit for bit as a scene without it.
    const Simulation none = make_simulation(pressurised_drop("none"));
    SceneDef plain = pressurised_drop("none");
    plain.initial = InitialDef{};
    const Simulation without = make_simulation(plain);
    CHECK(none.state.positions == without.state.positions);
    CHECK(none.state.weights == without.state.weights);
}

TEST_CASE("pressurised start: water at rest around a submerged block starts in its hydrostatic pressure", "[initial_state]") {
    // Water 0.5 deep in the unit box around a block held under it (the Archimedes case, (V7)), relaxed. At
    // zero pressure (`"none"`) no spring holds the water up and every particle starts falling at g; with
    // `"flow"` the sites are settled to x = c − d, d = −ε²ρg (I7), and the first step barely moves them.
    const auto scene_with = [](const std::string& pressure) {
        const std::string rectangle = "{ shape = \"rectangle\", min = [";
        return parse_scene("name = \"block\"\n[simulation]\nsoftness = 0.1\nrestitution = 0.0\n[initial]\npressure = \"" +
                               pressure + "\"\nrelax_iterations = 30\n[[fluid]]\nparticles = 300\nregion = [" + rectangle +
                               "0.0, 0.0], max = [1.0, 0.2] }, " + rectangle + "0.0, 0.2], max = [0.4, 0.3] }, " + rectangle +
                               "0.6, 0.2], max = [1.0, 0.3] }, " + rectangle + "0.0, 0.3], max = [1.0, 0.5] }]\n" +
                               "[[obstacle]]\nshape = \"rectangle\"\nmin = [0.4, 0.2]\nmax = [0.6, 0.3]\n",
                           "block.toml");
    };
    const auto mean_speed_after_a_step = [](const SceneDef& scene) {
        Simulation simulation = make_simulation(scene);
        Stepper stepper(simulation.stepper, simulation.state);
        REQUIRE(stepper.step().ok());
        double sum = 0.0;
        for (const Vec2 v : stepper.state().velocities) sum += norm(v);
        const double fall = norm(scene.simulation.gravity) * scene.simulation.dt;
        return sum / static_cast<double>(stepper.state().velocities.size()) / fall;
    };
    const SceneDef flow = scene_with("flow");
    CHECK_THAT(to_toml(flow), Contains("pressure = \"flow\""));
    const double at_rest = mean_speed_after_a_step(flow);
    const double falling = mean_speed_after_a_step(scene_with("none"));
    INFO("mean speed after one step over g dt: " << at_rest << " settled, " << falling << " at zero pressure");
    CHECK(falling > 0.5);
    CHECK(at_rest < 0.05);
}
