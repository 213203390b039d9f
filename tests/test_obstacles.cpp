// Obstacles (otfluid/obstacles.hpp): cells clipped to the box minus them against closed forms and
// Monte-Carlo sampling, both backends against each other, the area Jacobian and the site-move derivative
// against finite differences with obstacles (with and without air), solves that tile the domain, the wall
// rule, and the checks of bad obstacles.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "otfluid/error.hpp"
#include "otfluid/obstacles.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/stepper.hpp"
#include "area_jacobian_check.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using otfluid::test::random_sites;

namespace {

constexpr double pi = std::numbers::pi;

// A block on the floor (as a dam break's), a triangle in the air and, without air, a disk.
std::vector<Obstacle> test_obstacles(bool with_disk) {
    std::vector<Obstacle> o{Obstacle::rectangle(Box{{0.3, 0.0}, {0.55, 0.25}}),
                            Obstacle::polygon({{0.6, 0.6}, {0.9, 0.65}, {0.7, 0.85}})};
    if (with_disk) o.push_back(Obstacle::disk({0.25, 0.7}, 0.12));
    return o;
}

DiagramDef def_with(std::vector<Obstacle> obstacles, bool air, DiagramBackend backend) {
    DiagramDef def;
    def.obstacles = std::move(obstacles);
    def.backend = backend;
    def.edge_midpoints = true;
    if (air) def.air_weight = 0.0;
    return def;
}

std::vector<double> random_weights(std::size_t n, std::uint64_t seed, bool air) {
    test::Random random(seed);
    std::vector<double> w(n);
    for (double& x : w) x = random.uniform(air ? 0.15 : 0.0, air ? 0.5 : 1.0) / static_cast<double>(n);
    return w;
}

bool in_any(const std::vector<Obstacle>& obstacles, Vec2 p) {
    return std::any_of(obstacles.begin(), obstacles.end(), [&](const Obstacle& o) { return o.contains(p); });
}

}  // namespace

TEST_CASE("one site owns the box minus a block and a disk: closed-form area, centroid and second moment", "[obstacles]") {
    for (const DiagramBackend backend : {DiagramBackend::cgal, DiagramBackend::clipper}) {
        const Box block{{0.2, 0.0}, {0.5, 0.4}};
        const Vec2 c{0.7, 0.6};
        const double r = 0.2;
        const DiagramDef def = def_with({Obstacle::rectangle(block), Obstacle::disk(c, r)}, false, backend);
        const Vec2 site{0.9, 0.1};
        const PowerDiagram d = compute_power_diagram(std::vector<Vec2>{site}, std::vector<double>{0.0}, def);
        const double area = 1.0 - block.area() - pi * r * r;
        const Vec2 moment = Vec2{0.5, 0.5} - block.area() * Vec2{0.35, 0.2} - (pi * r * r) * c;
        // ∫|x − y|² over the square, the block and the disk about the site (parallel axes).
        const auto square_about = [](const Box& b, Vec2 y) {
            const auto axis = [](double lo, double hi, double p) { return (std::pow(hi - p, 3) - std::pow(lo - p, 3)) / 3.0; };
            return axis(b.min.x, b.max.x, y.x) * b.height() + axis(b.min.y, b.max.y, y.y) * b.width();
        };
        const double disk_second = pi * r * r * r * r / 2.0 + pi * r * r * squared_norm(c - site);
        const double second = square_about(Box{}, site) - square_about(block, site) - disk_second;
        REQUIRE(d.cells.size() == 1);
        CHECK_THAT(d.cells[0].area, WithinAbs(area, 1e-14));
        CHECK_THAT(d.box_area, WithinAbs(area, 1e-15));
        CHECK_THAT(d.cells[0].centroid.x, WithinAbs(moment.x / area, 1e-14));
        CHECK_THAT(d.cells[0].centroid.y, WithinAbs(moment.y / area, 1e-14));
        CHECK_THAT(d.cells[0].second_moment, WithinAbs(second, 1e-14));
    }
}

TEST_CASE("two sites: the shared edge loses its part inside the obstacle, and the midpoint moves off it", "[obstacles]") {
    for (const DiagramBackend backend : {DiagramBackend::cgal, DiagramBackend::clipper}) {
        // Bisector x = 0.5, a block over it from y = 0.2 to 0.5: the edge keeps 0.7 of its length, as two
        // pieces [0, 0.2] and [0.5, 1] whose length-weighted midpoint is (0.2·0.1 + 0.5·0.75)/0.7.
        const DiagramDef def = def_with({Obstacle::rectangle(Box{{0.4, 0.2}, {0.6, 0.5}})}, false, backend);
        const PowerDiagram d = compute_power_diagram(std::vector<Vec2>{{0.25, 0.5}, {0.75, 0.5}}, std::vector<double>{0.0, 0.0}, def);
        REQUIRE(d.edges.size() == 1);
        CHECK_THAT(d.edges[0].length, WithinAbs(0.7, 1e-15));
        REQUIRE(d.edge_midpoints.size() == 1);
        CHECK_THAT(d.edge_midpoints[0].x, WithinAbs(0.5, 1e-15));
        CHECK_THAT(d.edge_midpoints[0].y, WithinAbs((0.2 * 0.1 + 0.5 * 0.75) / 0.7, 1e-14));
        for (const Cell& c : d.cells) CHECK_THAT(c.area, WithinAbs(0.5 - 0.03, 1e-15));
    }
}

TEST_CASE("random inputs with obstacles: both backends agree, and the cells match sampling", "[obstacles]") {
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 300;
            const std::vector<Vec2> sites = random_sites(n, 71);
            const std::vector<double> weights = random_weights(n, 72, air);
            const std::vector<Obstacle> obstacles = test_obstacles(!air);
            const PowerDiagram cgal = compute_power_diagram(sites, weights, def_with(obstacles, air, DiagramBackend::cgal));
            const PowerDiagram clipper = compute_power_diagram(sites, weights, def_with(obstacles, air, DiagramBackend::clipper));
            std::map<std::pair<int, int>, double> edges;
            for (const SharedEdge& e : cgal.edges) edges[{e.i, e.j}] = e.length;
            for (std::size_t i = 0; i < n; ++i) {
                const Cell& p = cgal.cells[i];
                const Cell& q = clipper.cells[i];
                CHECK_THAT(p.area, WithinAbs(q.area, 1e-13));
                CHECK_THAT(p.second_moment, WithinAbs(q.second_moment, 1e-14));
                CHECK_THAT(p.arc_length, WithinAbs(q.arc_length, 1e-12));
                if (p.area > 1e-9) CHECK_THAT(norm(p.centroid - q.centroid), WithinAbs(0.0, 1e-10));
            }
            for (const SharedEdge& e : clipper.edges) {
                const auto it = edges.find({e.i, e.j});
                CHECK_THAT(it == edges.end() ? 0.0 : it->second, WithinAbs(e.length, 1e-12));
            }
            CHECK(clipper.edges.size() == cgal.edges.size());
            REQUIRE(cgal.obstacle_terms.size() == n * obstacles.size());
            REQUIRE(clipper.obstacle_terms.size() == n * obstacles.size());
            for (std::size_t k = 0; k < cgal.obstacle_terms.size(); ++k)
                CHECK_THAT(norm(cgal.obstacle_terms[k] - clipper.obstacle_terms[k]), WithinAbs(0.0, 1e-14));
            CHECK_THAT(cgal.box_area, WithinAbs(domain_area(Box{}, obstacles), 0.0));
            if (!air) CHECK_THAT(cgal.fluid_area(), WithinAbs(cgal.box_area, 1e-12));
            // Monte Carlo: a point outside the obstacles belongs to the site of least power (to the air
            // when that power is above 0): the sampled area of every cell and of the air.
            test::Random random(73);
            const int samples = 200000;
            std::vector<int> hits(n, 0);
            for (int s = 0; s < samples; ++s) {
                const Vec2 x{random.uniform(), random.uniform()};
                if (in_any(obstacles, x)) continue;
                std::size_t best = 0;
                double power = squared_norm(x - sites[0]) - weights[0];
                for (std::size_t i = 1; i < n; ++i) {
                    const double p = squared_norm(x - sites[i]) - weights[i];
                    if (p < power) power = p, best = i;
                }
                if (!air || power <= 0.0) ++hits[best];
            }
            double worst = 0.0;
            for (std::size_t i = 0; i < n; ++i)
                worst = std::max(worst, std::abs(hits[i] / static_cast<double>(samples) - cgal.cells[i].area) /
                                            std::sqrt(std::max(cgal.cells[i].area, 1.0 / n) / samples));
            // Each count is binomial: within 5 standard deviations for all 300 cells.
            CHECK(worst < 5.0);
        }
    }
}

TEST_CASE("with obstacles the area Jacobian and the site-move derivative match finite differences", "[obstacles][ot]") {
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 60;
            const std::vector<Vec2> sites = random_sites(n, 81);
            const std::vector<double> weights = random_weights(n, 82, air);
            const std::vector<Obstacle> obstacles = test_obstacles(!air);
            const DiagramDef d = def_with(obstacles, air, DiagramBackend::cgal);
            const PowerDiagram diagram = compute_power_diagram(sites, weights, d);
            // Cells the obstacles cut are present: their areas fall short of the same cells without them.
            DiagramDef plain = d;
            plain.obstacles.clear();
            const PowerDiagram uncut = compute_power_diagram(sites, weights, plain);
            std::size_t cut = 0;
            for (std::size_t i = 0; i < n; ++i) cut += diagram.cells[i].area < uncut.cells[i].area - 1e-9;
            CHECK(cut >= 8);
            test::check_area_jacobian_by_differences(diagram, sites, weights, air, d);
            test::Random random(83);
            std::vector<Vec2> moves(n);
            for (Vec2& m : moves) m = {random.uniform(-1.0, 1.0), random.uniform(-1.0, 1.0)};
            test::check_area_change_by_differences(diagram, sites, weights, d, moves);
        }
    }
}

TEST_CASE("Newton solves with obstacles tile the box minus them, on both backends", "[obstacles][ot]") {
    for (const bool air : {false, true})
        for (const DiagramBackend backend : {DiagramBackend::cgal, DiagramBackend::clipper}) {
            DYNAMIC_SECTION((air ? "with air, " : "without air, ") << (backend == DiagramBackend::cgal ? "cgal" : "clipper")) {
                const std::vector<Obstacle> obstacles = test_obstacles(!air);
                // Sites outside the obstacles, as the wall rule keeps particles.
                std::vector<Vec2> sites;
                for (const Vec2 p : random_sites(600, 91))
                    if (!in_any(obstacles, p) && sites.size() < 200) sites.push_back(p);
                const std::size_t n = sites.size();
                const double domain = domain_area(Box{}, obstacles);
                const double volume = air ? 0.5 * domain : domain;
                OtDef def;
                def.free_surface = air;
                def.obstacles = obstacles;
                def.solver.backend = backend;
                def.solver.tolerance = 1e-10;
                const OtResult r = solve_ot(sites, std::vector<double>(n, volume / n), def);
                REQUIRE(r.converged());
                for (const Cell& c : r.diagram.cells) CHECK_THAT(c.area, WithinAbs(volume / n, 1e-10 * volume / n));
                CHECK_THAT(r.diagram.air_area(), WithinAbs(domain - volume, 1e-9));
            }
        }
}

TEST_CASE("the obstacle wall rule mirrors across the nearest side off the box, with restitution", "[obstacles]") {
    const Box box;
    const std::vector<Obstacle> obstacles{Obstacle::rectangle(Box{{0.3, 0.0}, {0.5, 0.1}}), Obstacle::disk({0.7, 0.6}, 0.1)};
    SECTION("a particle just inside the block's top comes out above it, never through the floor") {
        Vec2 p{0.31, 0.05}, v{1.0, -2.0};   // nearest the left side (0.01), the floor (0.05) is not a side
        REQUIRE(keep_out_of_obstacles(obstacles, box, 0.5, p, v));
        CHECK_THAT(p.x, WithinAbs(0.29, 1e-15));
        CHECK_THAT(p.y, WithinAbs(0.05, 0.0));
        CHECK_THAT(v.x, WithinAbs(-0.5, 1e-15));
        CHECK_THAT(v.y, WithinAbs(-2.0, 0.0));
        Vec2 q{0.4, 0.08}, u{0.0, -1.0};
        REQUIRE(keep_out_of_obstacles(obstacles, box, 0.25, q, u));
        CHECK_THAT(q.y, WithinAbs(0.12, 1e-15));
        CHECK_THAT(u.y, WithinAbs(0.25, 1e-15));
    }
    SECTION("a disk mirrors radially") {
        Vec2 p{0.7, 0.53}, v{0.3, 1.0};
        REQUIRE(keep_out_of_obstacles(obstacles, box, 1.0, p, v));
        CHECK_THAT(p.y, WithinAbs(0.47, 1e-15));
        CHECK_THAT(v.x, WithinAbs(0.3, 1e-15));
        CHECK_THAT(v.y, WithinAbs(-1.0, 1e-15));
    }
    SECTION("outside every obstacle nothing moves, on the boundary included") {
        Vec2 p{0.3, 0.05}, v{1.0, 1.0};
        REQUIRE(keep_out_of_obstacles(obstacles, box, 0.5, p, v));
        CHECK(p == Vec2{0.3, 0.05});
        CHECK(v == Vec2{1.0, 1.0});
    }
    SECTION("mirrored into the other obstacle: refused") {
        const std::vector<Obstacle> close{Obstacle::rectangle(Box{{0.3, 0.3}, {0.5, 0.5}}),
                                          Obstacle::rectangle(Box{{0.52, 0.3}, {0.7, 0.5}})};
        // 0.025 into the second block, mirrored across its left side to x = 0.495, inside the first.
        Vec2 p{0.545, 0.4}, v{};
        CHECK_FALSE(keep_out_of_obstacles(close, box, 0.5, p, v));
    }
}

TEST_CASE("a stepper with a block keeps every particle out of it and the solves converge", "[obstacles][stepper]") {
    StepperDef def;
    def.obstacles = {Obstacle::rectangle(Box{{0.45, 0.0}, {0.6, 0.2}})};
    def.free_surface = true;
    def.epsilon = 0.02;
    def.dt = 0.004;
    // A column falling onto the block.
    State state;
    for (const Vec2 p : random_sites(400, 5, Box{{0.35, 0.3}, {0.7, 0.6}})) state.positions.push_back(p);
    state.velocities.assign(state.positions.size(), Vec2{});
    def.target_areas.assign(state.positions.size(), 0.35 * 0.3 / static_cast<double>(state.positions.size()));
    Stepper stepper(def, state);
    REQUIRE(stepper.initial_report().ok());
    for (int k = 0; k < 60; ++k) {
        const StepReport report = stepper.step();
        REQUIRE(report.ok());
        for (const Vec2 p : stepper.state().positions) CHECK_FALSE(def.obstacles[0].contains(p));
    }
    double fluid = 0.0;
    for (const Cell& c : stepper.solve().diagram.cells) fluid += c.area;
    CHECK_THAT(fluid, WithinAbs(0.35 * 0.3, 1e-6));
    // The fluid reached the block: some particle is within a cell size of its top.
    const bool on_top = std::any_of(stepper.state().positions.begin(), stepper.state().positions.end(),
                                    [](Vec2 p) { return p.x > 0.45 && p.x < 0.6 && p.y < 0.25; });
    CHECK(on_top);
}

TEST_CASE("bad obstacles raise errors naming the obstacle", "[obstacles]") {
    const Box box;
    CHECK_THROWS_WITH(validate_obstacles(std::vector<Obstacle>{Obstacle::polygon({{0.1, 0.1}, {0.1, 0.3}, {0.3, 0.1}})}, box, false),
                      Contains("obstacle 0") && Contains("convex counter-clockwise"));
    CHECK_THROWS_WITH(validate_obstacles(std::vector<Obstacle>{Obstacle::disk({0.95, 0.5}, 0.1)}, box, false),
                      Contains("reaches out of the box"));
    CHECK_THROWS_WITH(validate_obstacles(std::vector<Obstacle>{Obstacle::disk({0.5, 0.5}, 0.1)}, box, true),
                      Contains("no free surface"));
    CHECK_THROWS_WITH(validate_obstacles(std::vector<Obstacle>{Obstacle::disk({0.5, 0.5}, 0.1),
                                                               Obstacle::rectangle(Box{{0.55, 0.4}, {0.8, 0.6}})},
                                         box, false),
                      Contains("obstacle 1 overlaps obstacle 0"));
    CHECK_THROWS_WITH(validate_obstacles(std::vector<Obstacle>{Obstacle::disk({0.5, 0.5}, -0.1)}, box, false),
                      Contains("radius"));
    // Touching each other and the box is fine.
    CHECK_NOTHROW(validate_obstacles(std::vector<Obstacle>{Obstacle::rectangle(Box{{0.0, 0.0}, {0.5, 0.2}}),
                                                           Obstacle::rectangle(Box{{0.5, 0.0}, {1.0, 0.1}}),
                                                           Obstacle::disk({0.5, 0.5}, 0.3)},
                                     box, false));
    OtDef def;
    def.obstacles = {Obstacle::rectangle(Box{{0.0, 0.0}, {1.0, 0.5}})};
    CHECK_THROWS_WITH(solve_ot(random_sites(10, 1), std::vector<double>(10, 0.1), def), Contains("box area"));
}
