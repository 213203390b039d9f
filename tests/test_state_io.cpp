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
        dump.state.positions.push_back({random.uniform(), random.uniform()});
        dump.state.velocities.push_back({random.uniform(-1, 1), random.uniform(-1, 1)});
        dump.state.fluid.push_back(i % 2);
        dump.state.weights.push_back(random.uniform(-1e-3, 1e-3));
        dump.state.previous_weights.push_back(random.uniform(-1e-3, 1e-3));
        dump.areas.push_back(random.uniform(0.01, 0.02));
        dump.centroids.push_back({random.uniform(), random.uniform()});
        dump.target_areas.push_back(0.015);
    }
    dump.state.step = 7;
    dump.state.time = 7 * 0.01;
    dump.free_surface = true;
    otfluid::write_state_dump(folder / "s.csv", dump);
    CHECK(read_text(folder / "s.csv").rfind("# free_surface=true\n# step=7\n# time=0.07\nid,fluid,x,y,vx,vy,weight,previous_weight,area,", 0) == 0);
    const otfluid::StateDump back = otfluid::read_state_dump(folder / "s.csv");
    CHECK(otfluid::parse_state_dump(read_text(folder / "s.csv"), "memory").state.positions == dump.state.positions);
    CHECK(back.state.positions == dump.state.positions);
    CHECK(back.state.velocities == dump.state.velocities);
    CHECK(back.state.fluid == dump.state.fluid);
    CHECK(back.state.weights == dump.state.weights);
    CHECK(back.state.previous_weights == dump.state.previous_weights);
    CHECK(back.state.step == 7);
    CHECK(back.state.time == 7 * 0.01);
    CHECK(back.areas == dump.areas);
    CHECK(back.centroids == dump.centroids);
    CHECK(back.target_areas == dump.target_areas);
    CHECK(back.free_surface);
    const otfluid::State state = otfluid::state_from_dump(back, 2);
    CHECK(state.fluid == dump.state.fluid);
    CHECK(state.weights == dump.state.weights);
    CHECK(state.step == 7);
    CHECK(state.time == 7 * 0.01);
    CHECK_THROWS_AS(otfluid::state_from_dump(back, 1), otfluid::Error);

    dump.state.weights[2] = std::nan("");
    CHECK_FALSE(dump.complete_and_finite());
    CHECK_THROWS_AS(otfluid::write_state_dump(folder / "t.csv", dump), otfluid::Error);
    CHECK_FALSE(fs::exists(folder / "t.csv"));
    dump.state.weights[2] = 0.0;
    dump.state.time = std::nan("");
    CHECK_FALSE(dump.complete_and_finite());
    dump.state.time = 0.07;
    dump.state.velocities.pop_back();
    CHECK_FALSE(dump.complete_and_finite());
}

TEST_CASE("a malformed state dump names the file, the line and what is wrong", "[state_io]") {
    const fs::path folder = scratch_folder("state_io", "malformed");
    const std::string header = "id,fluid,x,y,vx,vy,weight,previous_weight,area,centroid_x,centroid_y,target_area\n";
    const std::string row0 = "0,0,0.5,0.5,0,0,0,0,0.1,0.5,0.5,0.1\n";
    struct Case {
        std::string text;
        std::vector<std::string> message;
    };
    const std::vector<Case> cases = {
        {"# step=1\n# time=0.1\n" + header + row0 + "2,0,0.5,0.5,0,0,0,0,0.1,0.5,0.5,0.1\n", {"bad.csv:5", "id"}},
        {"# step=1\n# time=0.1\n" + header + "0,-1,0.5,0.5,0,0,0,0,0.1,0.5,0.5,0.1\n", {"bad.csv:4", "fluid", "-1"}},
        {"# step=1\n# time=0.1\n" + header + "0,0.5,0.5,0.5,0,0,0,0,0.1,0.5,0.5,0.1\n", {"bad.csv:4", "fluid", "not an integer"}},
        {"# step=1\n# time=0.1\n" + header + "0,0,0.5,0.5,0,0,0,0,0.1,0.5,0.5,0\n", {"target_area", "positive"}},
        {"# step=1\n# time=0.1\n" + header + "0,0,0.5,0.5,0,0,0,0,-0.1,0.5,0.5,0.1\n", {"area", "negative"}},
        {"# time=0.1\n" + header + row0, {"bad.csv", "# step="}},
        {"# step=1\n" + header + row0, {"bad.csv", "# time="}},
        {"# step=-1\n# time=0.1\n" + header + row0, {"step", "-1", "non-negative integer"}},
        {"# step=1\n# time=nan\n" + header + row0, {"time", "nan", "finite"}},
        {"# step=1\n# time=0.1\n# free_surface=yes\n" + header + row0, {"free_surface", "yes"}},
        {"# step=1\n# time=0.1\nid,fluid,x,y,vx,vy,area,centroid_x,centroid_y,target_area\n", {"no column \"weight\""}},
        {"# step=1\n# time=0.1\nid,fluid,x,y,vx,vy,weight,area,centroid_x,centroid_y,target_area\n", {"no column \"previous_weight\""}},
        {"# step=1\n# time=0.1\n" + header, {"no particles"}},
    };
    for (const Case& c : cases) {
        INFO(c.text);
        write_text(folder / "bad.csv", c.text);
        try {
            (void)otfluid::read_state_dump(folder / "bad.csv");
            FAIL("no error");
        } catch (const otfluid::Error& e) {
            for (const std::string& part : c.message) CHECK_THAT(e.what(), Contains(part));
        }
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
                CHECK(dump.state.step == 3);
                otfluid::Stepper resumed(simulation.stepper, otfluid::state_from_dump(dump, scene.fluids.size()));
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
