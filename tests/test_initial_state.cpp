// The initial states of the core (otfluid/initial_state.hpp), from plain inputs: errors that carry the
// layer and shape indices, the hydrostatic stack planned without building, settled as the scene settles
// it, and the hydrostatic count logic tried on every count from 100 to 5000.
#include <catch2/catch.hpp>

#include <set>
#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/initial_state.hpp"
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
