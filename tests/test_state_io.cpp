// State dumps (state_io.hpp): every value reads back bit for bit, a dump with a non-finite value is refused,
// and a malformed dump names the file, line and column.
#include <cmath>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "otfluid/error.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using namespace otfluid::test;

TEST_CASE("state dumps read back bit for bit", "[state_io]") {
    const fs::path folder = scratch_folder("state_io", "round-trip");
    otfluid::StateDump dump;
    Random random(11);
    for (int i = 0; i < 5; ++i) {
        dump.positions.push_back({random.uniform(), random.uniform()});
        dump.velocities.push_back({random.uniform(-1, 1), random.uniform(-1, 1)});
        dump.fluid.push_back(i % 2);
        dump.weights.push_back(random.uniform(-1e-3, 1e-3));
        dump.areas.push_back(random.uniform(0.01, 0.02));
        dump.centroids.push_back({random.uniform(), random.uniform()});
        dump.target_areas.push_back(0.015);
    }
    dump.free_surface = true;
    otfluid::write_state_dump(folder / "s.csv", dump);
    const otfluid::StateDump back = otfluid::read_state_dump(folder / "s.csv");
    CHECK(back.positions == dump.positions);
    CHECK(back.velocities == dump.velocities);
    CHECK(back.fluid == dump.fluid);
    CHECK(back.weights == dump.weights);
    CHECK(back.areas == dump.areas);
    CHECK(back.centroids == dump.centroids);
    CHECK(back.target_areas == dump.target_areas);
    CHECK(back.free_surface);
    const otfluid::State state = otfluid::state_from_dump(back, 2, 7, 0.01);
    CHECK(state.fluid == dump.fluid);
    CHECK(state.weights == dump.weights);
    CHECK(state.step == 7);
    CHECK(state.time == 7 * 0.01);
    CHECK_THROWS_AS(otfluid::state_from_dump(back, 1, 0, 0.01), otfluid::Error);

    dump.weights[2] = std::nan("");
    CHECK_FALSE(dump.complete_and_finite());
    CHECK_THROWS_AS(otfluid::write_state_dump(folder / "t.csv", dump), otfluid::Error);
    CHECK_FALSE(fs::exists(folder / "t.csv"));

    write_text(folder / "bad.csv", "id,fluid,x,y,vx,vy,weight,area,centroid_x,centroid_y,target_area\n"
                                   "0,0,0.5,0.5,0,0,0,0.1,0.5,0.5,0.1\n"
                                   "2,0,0.5,0.5,0,0,0,0.1,0.5,0.5,0.1\n");
    try {
        otfluid::read_state_dump(folder / "bad.csv");
        FAIL("no error");
    } catch (const otfluid::Error& e) {
        CHECK_THAT(e.what(), Contains("bad.csv:3") && Contains("id"));
    }
}


namespace {

// The state and the solve at it, compared bit for bit.
void require_same(const otfluid::Stepper& a, const otfluid::Stepper& b) {
    REQUIRE(a.state().step == b.state().step);
    CHECK(a.state().time == b.state().time);
    CHECK(a.state().positions == b.state().positions);
    CHECK(a.state().velocities == b.state().velocities);
    CHECK(a.state().weights == b.state().weights);
    REQUIRE(a.solve().diagram.cells.size() == b.solve().diagram.cells.size());
    for (std::size_t i = 0; i < a.solve().diagram.cells.size(); ++i) {
        CHECK(a.solve().diagram.cells[i].area == b.solve().diagram.cells[i].area);
        CHECK(a.solve().diagram.cells[i].centroid == b.solve().diagram.cells[i].centroid);
    }
}

}  // namespace

TEST_CASE("a stepper started from a dump continues bit for bit", "[state_io]") {
    const fs::path folder = scratch_folder("state_io", "continue");
    for (const std::string& name : otfluid::preset_names()) {
        for (const char* method : {"newton", "lbfgs"}) {
            DYNAMIC_SECTION(name << " " << method) {
                std::vector<std::string> overrides{std::string("solver.method=") + method};
                const otfluid::SceneDef base = otfluid::preset_scene(name);
                if (name != "tank")
                    for (std::size_t f = 0; f < base.fluids.size(); ++f)
                        overrides.push_back("fluid." + std::to_string(f) + ".particles=" + std::to_string(120 / base.fluids.size()));
                const otfluid::SceneDef scene = otfluid::preset_scene(name, overrides);
                const otfluid::Simulation simulation = otfluid::make_simulation(scene);
                otfluid::Stepper uninterrupted(simulation.stepper, simulation.state);
                for (int k = 0; k < 3; ++k) REQUIRE(uninterrupted.step().ok());
                otfluid::write_state_dump(folder / "dump.csv", otfluid::make_state_dump(uninterrupted));
                const otfluid::StateDump dump = otfluid::read_state_dump(folder / "dump.csv");
                otfluid::Stepper resumed(simulation.stepper,
                                         otfluid::state_from_dump(dump, scene.fluids.size(), 3, scene.simulation.dt));
                require_same(uninterrupted, resumed);
                for (int k = 0; k < 3; ++k) {
                    REQUIRE(uninterrupted.step().ok());
                    REQUIRE(resumed.step().ok());
                    require_same(uninterrupted, resumed);
                }
            }
        }
    }
}
