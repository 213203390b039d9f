// Interior air (diagnostics.hpp) against closed forms and an independent count: a grid of cells whose disks
// leave their corners to the air (one pocket per interior vertex, of known area), a ring of disks around a
// hole (against a Monte-Carlo estimate), a lone disk, a diagram without air, and both backends. The pressure
// against the spring force it must give (S6), and the foaming threshold (A4) against lattices bisected.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/scene.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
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

namespace {

// The weight at which cell `centre`'s disk just covers its power cell, by bisection on its area (every
// weight equal, so the power cells are the Voronoi cells of the lattice).
double covering_weight(const std::vector<Vec2>& sites, std::size_t centre, const Box& box) {
    DiagramDef bare;
    bare.box = box;
    bare.keep_boundaries = false;
    const double full = compute_power_diagram(sites, std::vector<double>(sites.size(), 0.0), bare).cells[centre].area;
    bare.air_weight = 0.0;
    double lo = 0.0, hi = full;   // a disk of area π·full covers any cell of area `full` whose circumradius² ≤ full
    for (int k = 0; k < 80; ++k) {
        const double mid = 0.5 * (lo + hi);
        const double area = compute_power_diagram(sites, std::vector<double>(sites.size(), mid), bare).cells[centre].area;
        (area < full * (1.0 - 1e-14) ? lo : hi) = mid;
    }
    return hi;
}

// The mean face pressure of cell `centre` at weight w (length-weighted over its straight pieces).
double mean_face_pressure(const std::vector<Vec2>& sites, std::size_t centre, double w, const Box& box, double epsilon) {
    DiagramDef def;
    def.box = box;
    const PowerDiagram diagram = compute_power_diagram(sites, std::vector<double>(sites.size(), w), def);
    const Cell& cell = diagram.cells[centre];
    double force = 0.0, length = 0.0;
    for (std::size_t k = 0; k < cell.boundary.size(); ++k) {
        const Vec2 a = cell.boundary[k].start;
        const Vec2 b = cell.boundary[(k + 1) % cell.boundary.size()].start;
        force += norm(b - a) * face_pressure(sites[centre], w, a, b, epsilon);
        length += norm(b - a);
    }
    return force / length;
}

}  // namespace

TEST_CASE("pressure: p_i = (w_i - w_air)/(2 eps^2), continuous faces, and the faces' force is the spring's (S6)", "[diagnostics]") {
    const double epsilon = 0.05;
    const std::vector<Vec2> sites = test::random_sites(150, 11);
    std::vector<double> weights(sites.size());
    for (std::size_t i = 0; i < sites.size(); ++i) weights[i] = 0.004 + 0.002 * std::sin(7.0 * sites[i].x + 3.0 * sites[i].y);
    const std::vector<double> p = site_pressures(weights, epsilon);
    const std::vector<double> shifted = site_pressures(weights, epsilon, 0.001);
    for (std::size_t i = 0; i < sites.size(); ++i) {
        CHECK(p[i] == 0.5 / (epsilon * epsilon) * weights[i]);   // as the VTK output had it, bit for bit
        CHECK_THAT(p[i] - shifted[i], WithinRel(0.001 / (2.0 * epsilon * epsilon), 1e-12));
    }
    // On a free-surface diagram: p is the same from both sides of a shared edge, and −Σ p̄ ℓ n over a cell's
    // straight pieces (p = 0 on its arcs) is |C_i|(c_i − x_i)/ε², exactly, since p_ε is quadratic.
    const PowerDiagram diagram = free_surface_diagram(sites, weights);
    int checked = 0;
    for (std::size_t i = 0; i < sites.size(); ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        Vec2 force;
        for (std::size_t k = 0; k < cell.boundary.size(); ++k) {
            const CellVertex& v = cell.boundary[k];
            const Vec2 a = v.start;
            const Vec2 b = cell.boundary[(k + 1) % cell.boundary.size()].start;
            if (v.neighbour == arc_edge) continue;
            const double mean = face_pressure(sites[i], weights[i], a, b, epsilon);
            if (v.neighbour >= 0) {
                const auto j = static_cast<std::size_t>(v.neighbour);
                CHECK_THAT(face_pressure(sites[j], weights[j], a, b, epsilon), WithinAbs(mean, 1e-9 * p[i]));
            }
            const Vec2 outward{b.y - a.y, a.x - b.x};   // ccw boundary: the right normal, times the length
            force -= mean * outward;
        }
        const Vec2 spring = (cell.area / (epsilon * epsilon)) * (cell.centroid - sites[i]);
        CHECK_THAT(force.x, WithinAbs(spring.x, 1e-9 * cell.area * p[i]));
        CHECK_THAT(force.y, WithinAbs(spring.y, 1e-9 * cell.area * p[i]));
        ++checked;
    }
    CHECK(checked > 100);
    CHECK_THROWS_WITH(site_pressures(weights, 0.0), Contains("not positive"));
    CHECK_THROWS_AS(face_pressure(sites[0], 1.0, sites[0], sites[1], -1.0), Error);
}

TEST_CASE("foaming threshold (A4): the face pressure at which a lattice cell's disk covers it, hexagonal and square", "[diagnostics]") {
    const double epsilon = 0.03;
    // Hexagonal: rows √3/2 a apart, alternate rows shifted by a/2; the cell nearest the middle is regular.
    const int k = 9;
    const double a = 1.0 / k;
    const double row = a * std::sqrt(3.0) / 2.0;
    Box hex_box{{0.0, 0.0}, {1.0, k * row}};
    std::vector<Vec2> hex;
    for (int r = 0; r < k; ++r)
        for (int c = 0; c < k; ++c) hex.push_back({(c + (r % 2 == 0 ? 0.25 : 0.75)) * a, (r + 0.5) * row});
    const std::size_t hex_centre = static_cast<std::size_t>(4 * k + 4);
    const double hex_area = a * row;   // λ = h²
    const double hex_w = covering_weight(hex, hex_centre, hex_box);
    // The circumradius² of a hexagon of width a. The uncovered corners shrink like (R² − w)², so an area
    // test at 1e-14 finds the weight to about 1e-7.
    CHECK_THAT(hex_w, WithinRel(a * a / 3.0, 1e-6));
    const double hex_threshold = mean_face_pressure(hex, hex_centre, hex_w, hex_box, epsilon);
    CHECK_THAT(hex_threshold, WithinRel(hexagonal_foaming_constant * hex_area / (epsilon * epsilon), 1e-5));

    std::vector<Vec2> square;
    for (int r = 0; r < k; ++r)
        for (int c = 0; c < k; ++c) square.push_back({(c + 0.5) * a, (r + 0.5) * a});
    const double square_w = covering_weight(square, hex_centre, Box{});
    CHECK_THAT(square_w, WithinRel(a * a / 2.0, 1e-6));
    const double square_threshold = mean_face_pressure(square, hex_centre, square_w, Box{}, epsilon);
    CHECK_THAT(square_threshold, WithinRel(square_foaming_constant * a * a / (epsilon * epsilon), 1e-5));
    CHECK_THAT(square_foaming_constant / hexagonal_foaming_constant, WithinRel(1.5 * std::sqrt(3.0), 1e-12));
}

TEST_CASE("foaming regime: the scales' ratios, the skin depth c/S, and its sentence", "[diagnostics]") {
    RegimeScales s;
    s.cell_size = 0.01;
    s.epsilon = 0.005;
    s.density = 2.0;
    s.lightest_density = 0.5;
    s.dt = 0.001;
    s.gravity = 10.0;
    s.height = 0.4;
    s.length = 0.8;
    s.speed = 0.0;
    const FoamingRegime rest = foaming_regime(s);
    const double threshold = hexagonal_foaming_constant * 4.0;   // h²/ε² = 4
    CHECK_THAT(rest.threshold, WithinRel(threshold, 1e-14));
    CHECK_THAT(rest.pressure_scale, WithinRel(8.0, 1e-14));
    CHECK_THAT(rest.threshold_ratio, WithinRel(threshold / 8.0, 1e-14));
    const double softness = s.epsilon * s.epsilon * s.density * s.gravity / s.cell_size;
    CHECK_THAT(rest.skin_cells, WithinRel(hexagonal_foaming_constant / softness, 1e-12));
    CHECK_THAT(rest.h_over_epsilon, WithinRel(2.0, 1e-14));
    CHECK_THAT(rest.omega_dt, WithinRel(0.001 / (0.005 * std::sqrt(0.5)), 1e-14));
    CHECK(rest.epsilon_speed == 0.0);
    CHECK_THAT(rest.meaning(), Contains("skin about") && Contains("foams wherever"));

    s.speed = 3.0;   // ρU² = 18 > ρ|g|H = 8
    const FoamingRegime flow = foaming_regime(s);
    CHECK_THAT(flow.pressure_scale, WithinRel(18.0, 1e-14));
    CHECK_THAT(flow.epsilon_speed, WithinRel(0.005 * std::sqrt(2.0) * 3.0 / 0.8, 1e-14));
    CHECK_THAT(flow.meaning(), !Contains("skin about"));

    s.speed = 0.0;
    s.gravity = 0.0;   // nothing holds a pressure: all of it foams
    const FoamingRegime weightless = foaming_regime(s);
    CHECK(std::isinf(weightless.threshold_ratio));
    CHECK_THAT(weightless.meaning(), Contains("whole fluid is below"));
    s.free_surface = false;
    CHECK_THAT(foaming_regime(s).meaning(), Contains("no air can open"));
}

TEST_CASE("foaming regime of a stepper: scales from the particles, the cut cells measured from its solve", "[diagnostics]") {
    // A 12 × 6 square block at the floor, at rest under gravity: H and L are its extents plus a cell.
    const int columns = 12, rows = 6;
    const double a = 0.04;
    StepperDef def;
    def.free_surface = true;
    def.epsilon = 0.02;
    def.dt = 0.004;
    def.densities = {1.0};
    State state;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < columns; ++c) {
            state.positions.push_back({0.2 + (c + 0.5) * a, (r + 0.5) * a});
            state.velocities.push_back({r == 0 ? 0.5 : 0.0, 0.0});
            state.fluid.push_back(0);
            def.target_areas.push_back(0.9 * a * a);
        }
    const Stepper stepper(def, state);
    const FoamingRegime r = foaming_regime(stepper);
    const double h = std::sqrt(0.9) * a;
    CHECK_THAT(r.threshold, WithinRel(hexagonal_foaming_constant * h * h / (def.epsilon * def.epsilon), 1e-12));
    CHECK_THAT(r.hydrostatic_pressure, WithinRel(9.81 * ((rows - 1) * a + h), 1e-12));
    CHECK_THAT(r.dynamic_pressure, WithinRel(0.25, 1e-12));
    CHECK_THAT(r.epsilon_speed, WithinRel(def.epsilon * 0.5 / ((columns - 1) * a + h), 1e-12));
    CHECK_THAT(r.omega_dt, WithinRel(0.2, 1e-12));
    // The surface cells at least are cut by their disks; the count is the solve's own.
    int cut = 0;
    for (const Cell& cell : stepper.solve().diagram.cells) cut += cell.arc_length > 0.0;
    CHECK(r.cut_fraction == static_cast<double>(cut) / (columns * rows));
    CHECK(r.cut_fraction > 0.0);
}

TEST_CASE("foaming_warning: a layer about one cell deep is below the threshold at rest, a tank is not", "[diagnostics]") {
    // 50 particles in a 1 × 0.02 layer: h = 0.02 = H. At S = 0.025, Δp*/ρ|g|H = c_hex/S · h/H = 1.28.
    const auto layer = [](double depth) {
        const double h = std::sqrt(depth / 50.0);
        const double epsilon = std::sqrt(0.025 * h / 9.81);
        return parse_scene("[simulation]\nepsilon = " + format_double(epsilon) +
                               "\n[[fluid]]\nparticles = 50\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, " +
                               format_double(depth) + "] }]\n",
                           "layer.toml");
    };
    const SceneDef thin = layer(0.02);
    const FoamingRegime regime = foaming_regime(thin);
    CHECK_THAT(regime.threshold_ratio, WithinRel(hexagonal_foaming_constant / 0.025, 1e-9));
    CHECK_THAT(regime.skin_cells, WithinRel(hexagonal_foaming_constant / softness(thin, 0), 1e-9));
    CHECK_THAT(stability_warning(thin), Contains("foams throughout") && Contains("Δp* = "));
    CHECK(foaming_warning(thin) == stability_warning(thin));
    // Four times as deep with the same count: h doubles, H/h = 2, and the ratio halves.
    const SceneDef deep = layer(0.08);
    CHECK_THAT(foaming_regime(deep).threshold_ratio, WithinRel(0.5 * hexagonal_foaming_constant / 0.025, 1e-9));
    CHECK(foaming_warning(deep).empty());
    CHECK(stability_warning(deep).empty());
}
