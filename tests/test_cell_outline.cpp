// Cell outlines for polygon outputs (otfluid/cell_outline.hpp): cells cut by obstacles come out as convex
// pieces that tile the cell minus the obstacles, checked against the areas the core's own obstacle clipping
// computes (two independent cuts), and the CSV table of the polygons.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>
#include <catch2/catch.hpp>

#include "otfluid/cell_outline.hpp"
#include "otfluid/error.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;

namespace {

double area_of(const std::vector<Vec2>& polygon) {
    double twice = 0.0;
    for (std::size_t k = 0; k < polygon.size(); ++k) twice += cross(polygon[k], polygon[(k + 1) % polygon.size()]);
    return 0.5 * twice;
}

bool convex_counter_clockwise(const std::vector<Vec2>& polygon) {
    const std::size_t n = polygon.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 a = polygon[k], b = polygon[(k + 1) % n], c = polygon[(k + 2) % n];
        if (cross(b - a, c - b) < -1e-15) return false;
    }
    return true;
}

}  // namespace

TEST_CASE("cell outlines cut by obstacles tile the cells the core cut, without overlapping the obstacles",
          "[cell_outline]") {
    constexpr double theta = outline_max_arc_angle;
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 300;
            const std::vector<Vec2> sites = test::random_sites(n, 71);
            test::Random random(72);
            std::vector<double> weights(n);
            for (double& w : weights) w = random.uniform(air ? 0.15 : 0.0, air ? 0.5 : 1.0) / static_cast<double>(n);
            std::vector<Obstacle> obstacles{Obstacle::rectangle(Box{{0.3, 0.0}, {0.55, 0.25}}),
                                            Obstacle::polygon({{0.6, 0.6}, {0.9, 0.65}, {0.7, 0.85}})};
            const double disk_radius = 0.12;
            if (!air) obstacles.push_back(Obstacle::disk({0.25, 0.7}, disk_radius));   // disks: only without air
            DiagramDef def;
            def.obstacles = obstacles;
            if (air) def.air_weight = 0.0;
            const PowerDiagram diagram = compute_power_diagram(sites, weights, def);

            int cut = 0;
            double disk_excess = 0.0;   // what the disk's inscribed polygon leaves of it, over all cells
            for (std::size_t i = 0; i < n; ++i) {
                const Cell& cell = diagram.cells[i];
                const std::vector<std::vector<Vec2>> pieces = outline_outside_obstacles(cell_outline(cell, sites[i]), obstacles);
                if (cell.empty()) {
                    CHECK(pieces.empty());
                    continue;
                }
                cut += pieces.size() != 1 || std::abs(area_of(pieces[0]) - area_of(cell_outline(cell, sites[i]))) > 0.0;
                double area = 0.0;
                for (const std::vector<Vec2>& piece : pieces) {
                    CHECK(convex_counter_clockwise(piece));
                    area += area_of(piece);
                    for (const Vec2 p : piece)
                        for (const Obstacle& o : obstacles) {
                            // Vertices lie outside or on an obstacle (a disk's: on its inscribed polygon).
                            const double depth = o.kind == Obstacle::Kind::disk ? o.radius * (1.0 - std::cos(theta / 2.0)) : 0.0;
                            CHECK_FALSE(o.contains(p, depth + 1e-12));
                        }
                }
                // Arcs lose at most r L θ²/12 to their chords (one-sided); the disk obstacle's chords leave
                // a little of it outside the cut (one-sided the other way, counted over all cells below).
                const double r = std::sqrt(weights[i]);
                const double chords = air ? r * cell.arc_length * theta * theta / 12.0 : 0.0;
                const double excess = area - cell.area;
                if (air) {
                    CHECK(excess <= 1e-12);
                    CHECK(excess >= -chords * 1.0001 - 1e-12);
                } else {
                    CHECK(excess >= -1e-12);
                    disk_excess += excess;
                }
            }
            CHECK(cut > 10);   // the obstacles do cut cells: the check above is not vacuous
            // The sides of a regular polygon of angle θ inscribed in the disk cut R²(θ − sin θ)/2 each.
            const double segments = disk_radius * disk_radius * (theta - std::sin(theta)) / 2.0 * (2.0 * std::numbers::pi / theta);
            CHECK(disk_excess <= segments * 1.0001 + 1e-12);
            if (!air) CHECK(disk_excess >= 0.5 * segments);
        }
    }
}

TEST_CASE("cell_polygons_csv: one row per vertex, pieces by particle, and the polygons' areas", "[cell_outline]") {
    const std::size_t n = 50;
    const std::vector<Vec2> sites = test::random_sites(n, 3);
    const std::vector<double> weights(n, 0.4 / static_cast<double>(n));
    DiagramDef def;
    def.air_weight = 0.0;
    const PowerDiagram diagram = compute_power_diagram(sites, weights, def);
    std::istringstream in(cell_polygons_csv(diagram, sites));
    std::string line;
    std::getline(in, line);
    CHECK(line == "particle,piece,x,y");
    std::vector<std::vector<Vec2>> polygons(n);
    while (std::getline(in, line)) {
        long particle = 0, piece = 0;
        double x = 0.0, y = 0.0;
        REQUIRE(std::sscanf(line.c_str(), "%ld,%ld,%lf,%lf", &particle, &piece, &x, &y) == 4);
        REQUIRE(particle >= 0);
        REQUIRE(particle < static_cast<long>(n));
        CHECK(piece == 0);   // no obstacles: one piece per cell
        polygons[static_cast<std::size_t>(particle)].push_back({x, y});
    }
    for (std::size_t i = 0; i < n; ++i) {
        const double bound = std::sqrt(weights[i]) * diagram.cells[i].arc_length * outline_max_arc_angle *
                             outline_max_arc_angle / 12.0;
        CHECK(std::abs(area_of(polygons[i]) - diagram.cells[i].area) <= bound * 1.0001 + 1e-9 * diagram.cells[i].area);
    }
    DiagramDef no_boundaries = def;
    no_boundaries.keep_boundaries = false;
    CHECK_THROWS_WITH(cell_polygons_csv(compute_power_diagram(sites, weights, no_boundaries), sites),
                      Contains("keep_boundaries"));
}
