// Interior air (diagnostics.hpp) against closed forms and an independent count: a grid of cells whose disks
// leave their corners to the air (one pocket per interior vertex, of known area), a ring of disks around a
// hole (against a Monte-Carlo estimate), a lone disk, a diagram without air, and both backends.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/power_diagram.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinRel;

namespace {

PowerDiagram free_surface_diagram(const std::vector<Vec2>& sites, const std::vector<double>& weights,
                                  DiagramBackend backend = DiagramBackend::cgal) {
    DiagramDef def;
    def.air_weight = 0.0;
    def.backend = backend;
    def.keep_boundaries = true;
    return compute_power_diagram(sites, weights, def);
}

}  // namespace

TEST_CASE("interior air: a k × k grid with corners cut has one pocket per interior vertex", "[diagnostics]") {
    // Square cells of side h whose disks (h/2 < r < h/√2) cut their four corners: the corners meeting at
    // an interior vertex make one pocket, of area 4 × a corner; those on the walls belong to the outside.
    for (const DiagramBackend backend : {DiagramBackend::cgal, DiagramBackend::clipper}) {
        const int k = 8;
        const double h = 1.0 / k;
        const double r = 0.62 * h;
        std::vector<Vec2> sites;
        for (int i = 0; i < k; ++i)
            for (int j = 0; j < k; ++j) sites.push_back({(i + 0.5) * h, (j + 0.5) * h});
        const std::vector<double> weights(sites.size(), r * r);
        const PowerDiagram diagram = free_surface_diagram(sites, weights, backend);
        const InteriorAirReport air = interior_air(diagram, sites, weights);
        const Vec2 square[] = {{-0.5 * h, -0.5 * h}, {0.5 * h, -0.5 * h}, {0.5 * h, 0.5 * h}, {-0.5 * h, 0.5 * h}};
        const double cell = intersect_polygon_disk(square, Vec2{}, r).moments.area;
        const double corner = (h * h - cell) / 4.0;
        CHECK(air.fluid_cells == k * k);
        CHECK(air.surface_cells == k * k);
        CHECK(air.isolated_cells == 0);
        CHECK(air.open_loops == 0);
        CHECK(air.air_pockets == (k - 1) * (k - 1));
        CHECK_THAT(air.interior_air, WithinRel((k - 1) * (k - 1) * 4.0 * corner, 1e-9));
        CHECK_THAT(air.fluid_fraction(), WithinRel(air.fluid_area / (air.fluid_area + air.interior_air), 1e-15));
    }
}

TEST_CASE("interior air: a ring of disks around a hole, against a Monte-Carlo count", "[diagnostics]") {
    // 24 overlapping disks on a circle enclose air; the hole is every air point inside the circle of sites.
    const int n = 24;
    const Vec2 centre{0.5, 0.5};
    const double radius = 0.3;
    const double chord = 2.0 * radius * std::sin(std::numbers::pi / n);
    const double r = 0.8 * chord;
    std::vector<Vec2> sites;
    for (int k = 0; k < n; ++k) {
        const double angle = 2.0 * std::numbers::pi * k / n;
        sites.push_back(centre + radius * Vec2{std::cos(angle), std::sin(angle)});
    }
    const std::vector<double> weights(sites.size(), r * r);
    const InteriorAirReport air = interior_air(free_surface_diagram(sites, weights), sites, weights);
    CHECK(air.air_pockets == 1);
    CHECK(air.isolated_cells == 0);
    test::Random random(7);
    const int samples = 200000;
    int hole = 0;
    for (int s = 0; s < samples; ++s) {
        const Vec2 p{random.uniform(), random.uniform()};
        if (norm(p - centre) >= radius) continue;
        bool covered = false;
        for (const Vec2 site : sites) covered = covered || squared_norm(p - site) <= r * r;
        hole += !covered;
    }
    const double estimate = static_cast<double>(hole) / samples;
    const double sigma = std::sqrt(estimate * (1.0 - estimate) / samples);
    INFO("interior air " << air.interior_air << ", Monte Carlo " << estimate << " ± " << sigma);
    CHECK(std::abs(air.interior_air - estimate) < 4.0 * sigma);
    // Shrinking the disks until neighbours no longer touch opens the ring: no pocket, all lone disks.
    const std::vector<double> small(sites.size(), std::pow(0.45 * chord, 2));
    const InteriorAirReport apart = interior_air(free_surface_diagram(sites, small), sites, small);
    CHECK(apart.air_pockets == 0);
    CHECK(apart.isolated_cells == n);
    CHECK(apart.fluid_fraction() == 1.0);
}

TEST_CASE("interior air: a lone disk, no air, and bad input", "[diagnostics]") {
    const std::vector<Vec2> one{{0.5, 0.5}};
    const std::vector<double> w{0.01};
    const InteriorAirReport disk = interior_air(free_surface_diagram(one, w), one, w);
    CHECK(disk.fluid_cells == 1);
    CHECK(disk.isolated_cells == 1);
    CHECK(disk.air_pockets == 0);
    CHECK(disk.open_loops == 0);
    CHECK_THAT(disk.fluid_area, WithinRel(std::numbers::pi * 0.01, 1e-12));

    // Without air there is no free surface to trace.
    const std::vector<Vec2> sites = test::random_sites(200, 3);
    const std::vector<double> zero(sites.size(), 0.0);
    DiagramDef def;
    def.keep_boundaries = true;
    const InteriorAirReport filled = interior_air(compute_power_diagram(sites, zero, def), sites, zero);
    CHECK(filled.fluid_cells == 200);
    CHECK(filled.surface_cells == 0);
    CHECK(filled.air_pockets == 0);
    CHECK(filled.fluid_fraction() == 1.0);

    CHECK_THROWS_WITH(interior_air(free_surface_diagram(one, w), sites, zero), Contains("1 cells, 200 sites"));
    DiagramDef bare;
    bare.air_weight = 0.0;
    bare.keep_boundaries = false;
    CHECK_THROWS_WITH(interior_air(compute_power_diagram(one, w, bare), one, w), Contains("keep_boundaries"));
}
