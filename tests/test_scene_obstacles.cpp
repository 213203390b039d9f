// [[obstacle]] and [[probe]] in scene files: read, written back and read equal, turned into the stepper's
// obstacles, and every bad value refused with its key.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/scene.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;

namespace {

const std::string base = R"(
name = "block"
[box]
min = [0.0, 0.0]
max = [1.0, 1.0]
[[fluid]]
particles = 200
region = [{ shape = "rectangle", min = [0.0, 0.0], max = [0.3, 0.5] }]
[[obstacle]]
shape = "rectangle"
min = [0.6, 0.0]
max = [0.7, 0.2]
[[probe]]
kind = "front"
name = "front"
[[probe]]
kind = "obstacle_force"
name = "block"
obstacle = 0
[[probe]]
kind = "pressure"
name = "p_floor"
point = [0.1, 0.02]
[[probe]]
kind = "height"
name = "h_gate"
station = 0.3
[[probe]]
kind = "wall_force"
name = "left"
wall = "left"
)";

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
    try {
        (void)parse_scene(text, "block.toml", overrides);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("obstacles and probes are read, round-trip through to_toml and reach the stepper", "[scene][obstacles]") {
    const SceneDef scene = parse_scene(base, "block.toml");
    REQUIRE(scene.obstacles.size() == 1);
    CHECK(scene.obstacles[0].kind == Shape::Kind::rectangle);
    CHECK(scene.obstacles[0].rectangle == Box{{0.6, 0.0}, {0.7, 0.2}});
    REQUIRE(scene.probes.size() == 5);
    CHECK(scene.probes[0].direction == Vec2{1.0, 0.0});   // the default
    CHECK(scene.probes[1].kind == ProbeKind::obstacle_force);
    CHECK(scene.probes[4].wall == Wall::left);
    CHECK(scene.free_surface());
    CHECK(scene.domain_area() == 1.0 - 0.1 * 0.2);
    const std::string written = to_toml(scene);
    CHECK_THAT(written, Contains("[[obstacle]]") && Contains("[[probe]]"));
    CHECK(parse_scene(written, "written.toml") == scene);
    const StepperDef def = make_stepper_def(scene);
    REQUIRE(def.obstacles.size() == 1);
    CHECK(def.obstacles[0] == Obstacle::rectangle(Box{{0.6, 0.0}, {0.7, 0.2}}));
    // An override reaches obstacle keys as it reaches region keys.
    const SceneDef moved = parse_scene(base, "block.toml", std::vector<std::string>{"obstacle.0.max=[0.8, 0.3]"});
    CHECK(moved.obstacles[0].rectangle.max == Vec2{0.8, 0.3});
    // A scene without them writes neither table and pays nothing.
    const SceneDef plain = preset_scene("drop");
    CHECK(plain.obstacles.empty());
    CHECK(to_toml(plain).find("obstacle") == std::string::npos);
    CHECK(make_stepper_def(plain).obstacles.empty());
}

TEST_CASE("a run with an obstacle and probes makes a simulation that steps with the particles out of it", "[scene][obstacles]") {
    const SceneDef scene = parse_scene(base, "block.toml", std::vector<std::string>{"simulation.epsilon=0.03"});
    const Simulation simulation = make_simulation(scene);
    StepOptions options;
    options.keep_boundaries = probes_need_boundaries(scene.probes);
    Stepper stepper(simulation.stepper, simulation.state, options);
    REQUIRE(stepper.initial_report().ok());
    for (int k = 0; k < 10; ++k) REQUIRE(stepper.step(options).ok());
    const Obstacle block = obstacle_of(scene.obstacles[0]);
    for (const Vec2 p : stepper.state().positions) CHECK_FALSE(block.contains(p));
    const std::vector<double> values = probe_values(scene.probes, stepper.def(), stepper.state(), stepper.solve());
    CHECK(values.size() == probe_columns(scene.probes).size());
    CHECK(values.size() == 7);   // front, block_x, block_y, p_floor, h_gate, left_x, left_y
}

TEST_CASE("bad obstacles and probes are refused, naming the key", "[scene][obstacles]") {
    CHECK_THAT(error_of(base, {"obstacle.0.min=[0.2, 0.0]"}), Contains("obstacle.0") && Contains("overlaps") &&
                                                                  Contains("fluid.0.region.0"));
    CHECK_THAT(error_of(base, {"obstacle.0.max=[1.2, 0.2]"}), Contains("obstacle.0") && Contains("out of the box"));
    CHECK_THAT(error_of(base, {"obstacle.0.max=[0.5, 0.2]"}), Contains("obstacle.0") && Contains("empty or inverted"));
    CHECK_THAT(error_of(base + "[[obstacle]]\nshape = \"rectangle\"\nmin = [0.65, 0.1]\nmax = [0.9, 0.3]\n"),
               Contains("obstacle.1") && Contains("overlaps the obstacle"));
    CHECK_THAT(error_of(base + "[[obstacle]]\nshape = \"disk\"\ncentre = [0.8, 0.6]\n"), Contains("missing key radius"));
    CHECK_THAT(error_of(base + "[[obstacle]]\nshape = \"disk\"\ncentre = [0.8, 0.6]\nradius = 0.1\nmin = [0, 0]\n"),
               Contains("unknown key obstacle.1.min"));
    CHECK_THAT(error_of(base, {"fluid.0.region.0.max=[1.0, 1.0]"}), Contains("exceeds the box area") && Contains("obstacles"));
    CHECK_THAT(error_of(base, {"probe.1.obstacle=3"}), Contains("probe.1.obstacle") && Contains("no such obstacle"));
    CHECK_THAT(error_of(base, {"probe.2.point=[0.65, 0.1]"}), Contains("probe.2.point") && Contains("inside the obstacle"));
    CHECK_THAT(error_of(base, {"probe.2.point=[1.5, 0.1]"}), Contains("probe.2.point") && Contains("inside the box"));
    CHECK_THAT(error_of(base, {"probe.3.station=2.0"}), Contains("probe.3.station"));
    CHECK_THAT(error_of(base, {"probe.0.direction=[0.0, 0.0]"}), Contains("probe.0.direction") && Contains("[0, 0]"));
    CHECK_THAT(error_of(base, {"probe.3.name=\"front\""}), Contains("probe.3.name") && Contains("column front"));
    CHECK_THAT(error_of(base, {"probe.3.name=\"no spaces\""}), Contains("probe.3.name") && Contains("column name"));
    CHECK_THAT(error_of(base, {"probe.4.wall=\"roof\""}), Contains("probe.4.wall") && Contains("ceiling"));
    CHECK_THAT(error_of(base, {"probe.0.kind=\"speed\""}), Contains("probe.0.kind"));
    CHECK_THAT(error_of(base + "[[probe]]\nkind = \"height\"\nname = \"h2\"\n"), Contains("missing key station"));
    CHECK_THAT(error_of(base + "[[probe]]\nkind = \"height\"\nname = \"h2\"\nstation = 0.5\npoint = [0.1, 0.1]\n"),
               Contains("unknown key probe.5.point"));
    CHECK_THAT(error_of(base, {"fluid.0.layout=\"hydrostatic\""}), Contains("fluid.0.layout") && Contains("[[obstacle]]"));
}

namespace {

const std::string ramp = base + R"(
[[obstacle]]
shape = "polygon"
vertices = [[0.75, 0.0], [1.0, 0.0], [1.0, 0.25]]
)";

}  // namespace

TEST_CASE("polygon obstacles are read, written back equal and reach the stepper as themselves", "[scene][obstacles]") {
    const SceneDef scene = parse_scene(ramp, "ramp.toml", std::vector<std::string>{"simulation.epsilon=0.03"});
    REQUIRE(scene.obstacles.size() == 2);
    REQUIRE(scene.obstacles[1].kind == Shape::Kind::polygon);
    CHECK(scene.obstacles[1].vertices == std::vector<Vec2>{{0.75, 0.0}, {1.0, 0.0}, {1.0, 0.25}});
    CHECK(parse_scene(to_toml(scene), "again.toml") == scene);
    const StepperDef def = make_stepper_def(scene);
    REQUIRE(def.obstacles.size() == 2);
    CHECK(def.obstacles[1] == Obstacle::polygon({{0.75, 0.0}, {1.0, 0.0}, {1.0, 0.25}}));
    CHECK(scene.domain_area() == Approx(1.0 - 0.02 - 0.25 * 0.25 / 2.0).epsilon(1e-15));
    // An override replaces the vertices; the key list names the key.
    const SceneDef moved = parse_scene(ramp, "ramp.toml", std::vector<std::string>{"obstacle.1.vertices=[[0.8, 0.0], [1.0, 0.0], [1.0, 0.2]]"});
    CHECK(moved.obstacles[1].vertices.front() == Vec2{0.8, 0.0});
    bool listed = false;
    for (const SceneKey& key : scene_keys()) listed = listed || key.key == "obstacle.N.vertices";
    CHECK(listed);
}

TEST_CASE("bad polygons are refused, naming the key and the vertex", "[scene][obstacles]") {
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.75, 0.0], [1.0, 0.0]]"}),
               Contains("obstacle.1.vertices") && Contains("at least 3 vertices"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.75, 0.0], [1.0, 0.25], [1.0, 0.0]]"}),
               Contains("obstacle.1") && Contains("convex counter-clockwise"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.8, 0.0], [1.0, 0.0], [0.9, 0.05], [1.0, 0.2]]"}),
               Contains("obstacle.1") && Contains("convex counter-clockwise"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.75, 0.0], [1.2, 0.0], [1.0, 0.25]]"}),
               Contains("obstacle.1") && Contains("out of the box"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.0, 0.3], [0.5, 0.3], [0.2, 0.6]]"}),
               Contains("obstacle.1") && Contains("overlaps") && Contains("fluid.0.region.0"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.65, 0.1], [0.9, 0.1], [0.8, 0.4]]"}),
               Contains("obstacle.1") && Contains("overlaps the obstacle"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.75, 0.0], 1.0, [1.0, 0.25]]"}),
               Contains("obstacle.1.vertices") && Contains("[x, y]"));
    CHECK_THAT(error_of(ramp, {"obstacle.1.vertices=[[0.75, 0.0], [1.0, nan], [1.0, 0.25]]"}),
               Contains("obstacle.1.vertices") && Contains("finite"));
    CHECK_THAT(error_of(base + "[[obstacle]]\nshape = \"polygon\"\n"), Contains("missing key vertices"));
}

TEST_CASE("a polygon region fills with particles inside it, as a disk or a rectangle does", "[scene][obstacles]") {
    const std::string wedge = R"(
name = "wedge"
[simulation]
epsilon = 0.03
[[fluid]]
particles = 300
region = [{ shape = "polygon", vertices = [[0.0, 0.0], [0.6, 0.0], [0.0, 0.6]] }]
)";
    const SceneDef scene = parse_scene(wedge, "wedge.toml");
    CHECK(scene.fluid_volume() == Approx(0.18).epsilon(1e-15));
    CHECK(parse_scene(to_toml(scene), "again.toml") == scene);
    const Simulation simulation = make_simulation(scene);
    REQUIRE(simulation.state.positions.size() == 300);
    for (const Vec2 p : simulation.state.positions) CHECK(scene.fluids[0].region[0].contains(p));
    CHECK_THAT(error_of(wedge, {"fluid.0.region.0.vertices=[[0.0, 0.0], [0.0, 0.6], [0.6, 0.0]]"}),
               Contains("fluid.0.region.0") && Contains("convex counter-clockwise"));
}

TEST_CASE("with a free surface a disk obstacle is computed as its polygon of equal area", "[scene][obstacles]") {
    const SceneDef scene =
        parse_scene(base + "[[obstacle]]\nshape = \"disk\"\ncentre = [0.8, 0.6]\nradius = 0.1\n", "disk.toml",
                    std::vector<std::string>{"simulation.epsilon=0.03"});
    REQUIRE(scene.free_surface());
    const StepperDef def = make_stepper_def(scene);
    REQUIRE(def.obstacles.size() == 2);
    const Obstacle& disk = def.obstacles[1];
    REQUIRE(disk.kind == Obstacle::Kind::polygon);
    CHECK(disk.vertices.size() == static_cast<std::size_t>(disk_obstacle_sides));
    CHECK_THAT(disk.area(), Catch::Matchers::WithinRel(3.141592653589793 * 0.01, 1e-13));
    CHECK(disk.contains({0.8, 0.6}));
    // Equal area puts the corners ρ = r (2π / (n sin(2π/n)))^½ = 1.0002008 r from the centre, one of them
    // straight above it.
    CHECK(disk.contains({0.8, 0.70001}));
    CHECK_FALSE(disk.contains({0.8, 0.70003}));
    Simulation simulation = make_simulation(scene);
    Stepper stepper(simulation.stepper, simulation.state);
    REQUIRE(stepper.initial_report().ok());
    for (int k = 0; k < 5; ++k) REQUIRE(stepper.step().ok());
    for (const Vec2 p : stepper.state().positions) CHECK_FALSE(disk.contains(p));
}
