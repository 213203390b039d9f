// Probes (otfluid/probes.hpp) against closed forms: the hydrostatic tank's pressure at depth, the force on
// its side walls ρ|g|H²/2 and on its floor (the weight), its surface height and front; and the exact
// momentum balance (docs/math.md (O3)): the forces on the walls and the obstacles sum to minus the spring
// forces, Σ|C_i|(c_i − x_i)/ε², on any diagram, with and without air.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "otfluid/error.hpp"
#include "otfluid/probes.hpp"
#include "otfluid/scene.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("probes of the hydrostatic tank: pressure at depth, wall forces, floor weight, height and front", "[probes]") {
    const std::vector<std::string> tight{"solver.tolerance=1e-9"};
    const SceneDef scene = preset_scene("tank", tight);
    const Simulation simulation = make_simulation(scene);
    StepOptions options;
    options.keep_boundaries = true;
    const Stepper stepper(simulation.stepper, simulation.state, options);
    REQUIRE(stepper.initial_report().ok());
    const StepperDef& def = stepper.def();
    const State& state = stepper.state();
    const OtResult& solve = stepper.solve();
    const double rho_g = 9.81;                    // density 1
    const double depth = 0.4;                      // the layer's area over the box width
    const double h = std::sqrt(depth / 1034.0);    // the cell size
    for (const double y : {0.05, 0.15, 0.25, 0.35}) {
        INFO("y = " << y);
        // Within one cell's hydrostatic increment: the point lies somewhere in its cell.
        CHECK_THAT(pressure_at(def, solve, state.positions, {0.5, y}), WithinAbs(rho_g * (depth - y), rho_g * h));
    }
    CHECK(pressure_at(def, solve, state.positions, {0.5, 0.6}) == 0.0);   // the air
    const double side = rho_g * depth * depth / 2.0;
    const Vec2 left = wall_force(def, solve, state.positions, Wall::left);
    const Vec2 right = wall_force(def, solve, state.positions, Wall::right);
    const Vec2 floor = wall_force(def, solve, state.positions, Wall::floor);
    const Vec2 ceiling = wall_force(def, solve, state.positions, Wall::ceiling);
    // The walls' share within the half cell at the surface, where the discrete pressure is not yet linear.
    CHECK_THAT(right.x, WithinRel(side, h / depth));
    CHECK_THAT(left.x, WithinRel(-side, h / depth));
    CHECK_THAT(left.y, WithinAbs(0.0, 1e-12));
    // At a discrete equilibrium the floor carries the weight M|g| (docs/math.md, (V2)); the settled
    // layout is one to its settling tolerance.
    CHECK_THAT(floor.y, WithinRel(-rho_g * depth, 1e-3));
    CHECK(ceiling == Vec2{});
    CHECK_THAT(surface_height(def, state, 0.5), WithinAbs(depth, h / 2.0));
    // At the wall the settled surface sits lower, within a cell.
    CHECK_THAT(surface_height(def, state, 0.0), WithinAbs(depth, h));
    CHECK_THAT(front_position(def, state, {1.0, 0.0}), WithinAbs(1.0, h / 2.0));
    CHECK_THAT(front_position(def, state, {0.0, 2.0}), WithinAbs(depth, h / 2.0));
    // The columns and values the scene's probes give, in order.
    const std::vector<ProbeDef> probes{{ProbeKind::front, "front"}, {ProbeKind::wall_force, "right", {}, 0.5, {}, Wall::right}};
    CHECK(probe_columns(probes) == std::vector<std::string>{"front", "right_x", "right_y"});
    const std::vector<double> values = probe_values(probes, def, state, solve);
    REQUIRE(values.size() == 3);
    CHECK(values[0] == front_position(def, state, {1.0, 0.0}));
    CHECK(values[1] == right.x);
    CHECK(probes_need_boundaries(probes));
    CHECK_FALSE(probes_need_boundaries(std::vector<ProbeDef>{probes[0]}));
}

TEST_CASE("the forces on the walls and obstacles balance the spring forces exactly, with and without air", "[probes][obstacles]") {
    for (const bool with_obstacles : {false, true})
    for (const bool air : {false, true})
        for (const DiagramBackend backend : {DiagramBackend::cgal, DiagramBackend::clipper}) {
            DYNAMIC_SECTION((with_obstacles ? "obstacles, " : "no obstacles, ") << (air ? "with air, " : "without air, ")
                            << (backend == DiagramBackend::cgal ? "cgal" : "clipper")) {
                StepperDef def;
                def.epsilon = 0.03;
                def.free_surface = air;
                // A block on the floor (its floor part is no wet wall), one against the right wall, a
                // triangle in the fluid and, without air, a disk.
                def.obstacles = {Obstacle::rectangle(Box{{0.3, 0.0}, {0.5, 0.2}}),
                                 Obstacle::rectangle(Box{{0.85, 0.4}, {1.0, 0.6}}),
                                 Obstacle::polygon({{0.55, 0.55}, {0.75, 0.6}, {0.6, 0.75}})};
                if (!air) def.obstacles.push_back(Obstacle::disk({0.2, 0.6}, 0.1));
                if (!with_obstacles) def.obstacles.clear();
                const std::size_t n = 300;
                const std::vector<Vec2> sites = test::random_sites(n, 11);
                test::Random random(12);
                OtResult solve;
                for (std::size_t i = 0; i < n; ++i) solve.weights.push_back(random.uniform(air ? 0.2 : 0.0, air ? 0.6 : 1.0) / n);
                DiagramDef d;
                d.backend = backend;
                d.obstacles = def.obstacles;
                if (air) d.air_weight = 0.0;
                solve.diagram = compute_power_diagram(sites, solve.weights, d);
                Vec2 spring;
                for (std::size_t i = 0; i < n; ++i) {
                    const Cell& c = solve.diagram.cells[i];
                    if (!c.empty()) spring += (c.area / (def.epsilon * def.epsilon)) * (c.centroid - sites[i]);
                }
                Vec2 total = spring;
                for (const Wall wall : {Wall::left, Wall::right, Wall::floor, Wall::ceiling})
                    total += wall_force(def, solve, sites, wall);
                Vec2 on_obstacles;
                for (int k = 0; k < static_cast<int>(def.obstacles.size()); ++k) on_obstacles += obstacle_force(def, solve, k);
                total += on_obstacles;
                INFO("spring " << spring.x << ", " << spring.y << "; obstacles " << on_obstacles.x << ", " << on_obstacles.y);
                if (with_obstacles) CHECK(norm(on_obstacles) > 1e-3 * norm(spring));
                CHECK_THAT(norm(total), WithinAbs(0.0, 1e-9 * (1.0 + norm(spring))));
                if (with_obstacles)
                    CHECK_THROWS_WITH(obstacle_force(def, solve, static_cast<int>(def.obstacles.size())), Contains("out of range"));
                // Without boundaries the wall force refuses rather than read zero.
                d.keep_boundaries = false;
                OtResult bare = solve;
                bare.diagram = compute_power_diagram(sites, solve.weights, d);
                CHECK_THROWS_WITH(wall_force(def, bare, sites, Wall::left), Contains("keep_boundaries"));
            }
        }
}
