// ParaView output (vtk.hpp): the .vtp document of a diagram read back — its polygons have the cells'
// areas up to the arc sampling, its cell data are the fields given — the particles' point cloud, the binary
// encoding against the ASCII one, and the .pvd that lists the series.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/error.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/cell_outline.hpp"
#include "otfluid/vtk.hpp"
#include "cli_support.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

// The numbers of the <DataArray Name="name"> of a .vtp document (found by hand: std::regex recurses per
// character and overflows the stack on a document of this size).
std::vector<double> data_array(const std::string& document, const std::string& name) {
    const std::size_t tag = document.find("Name=\"" + name + "\"");
    REQUIRE(tag != std::string::npos);
    const std::size_t begin = document.find('>', tag) + 1;
    const std::size_t end = document.find("</DataArray>", begin);
    REQUIRE(end != std::string::npos);
    std::istringstream in(document.substr(begin, end - begin));
    std::vector<double> values;
    for (double v; in >> v;) values.push_back(v);
    return values;
}

// Polygon areas from the document's points and offsets (the shoelace formula).
std::vector<double> polygon_areas(const std::string& document) {
    const std::vector<double> points = data_array(document, "Points");
    const std::vector<double> offsets = data_array(document, "offsets");
    std::vector<double> areas;
    std::size_t begin = 0;
    for (const double end_value : offsets) {
        const auto end = static_cast<std::size_t>(end_value);
        double twice = 0.0;
        for (std::size_t k = begin; k < end; ++k) {
            const std::size_t next = k + 1 < end ? k + 1 : begin;
            twice += points[3 * k] * points[3 * next + 1] - points[3 * next] * points[3 * k + 1];
        }
        areas.push_back(0.5 * twice);
        begin = end;
    }
    return areas;
}

}  // namespace

TEST_CASE("vtk_polydata: one polygon per non-empty cell, with its area and fields", "[vtk]") {
    for (const bool air : {false, true}) {
        INFO((air ? "free surface" : "no air"));
        const std::vector<Vec2> sites = test::random_sites(200, 5);
        std::vector<double> weights(sites.size());
        test::Random random(9);
        for (double& w : weights) w = random.uniform(0.2, 0.6) / 200.0;
        DiagramDef def;
        if (air) def.air_weight = 0.0;
        const PowerDiagram diagram = compute_power_diagram(sites, weights, def);
        std::vector<int> fluid(sites.size());
        std::vector<Vec2> velocity(sites.size());
        std::vector<double> pressure(sites.size());
        for (std::size_t i = 0; i < sites.size(); ++i) {
            fluid[i] = static_cast<int>(i % 3);
            velocity[i] = {0.001 * static_cast<double>(i), -1.0};
            pressure[i] = weights[i] * 50.0;
        }
        const std::string document = vtk_polydata(diagram, sites, {fluid, weights, pressure, velocity, {}});
        CHECK_THAT(document, Contains("<VTKFile type=\"PolyData\""));

        const std::vector<double> particle = data_array(document, "particle");
        const std::vector<double> area = data_array(document, "area");
        const std::vector<double> areas = polygon_areas(document);
        REQUIRE(areas.size() == particle.size());
        std::size_t non_empty = 0;
        for (const Cell& c : diagram.cells) non_empty += c.empty() ? 0 : 1;
        CHECK(particle.size() == non_empty);
        const std::vector<double> fluid_back = data_array(document, "fluid");
        const std::vector<double> velocity_back = data_array(document, "velocity");
        const std::vector<double> weight_back = data_array(document, "weight");
        for (std::size_t p = 0; p < particle.size(); ++p) {
            const auto i = static_cast<std::size_t>(particle[p]);
            CHECK(area[p] == diagram.cells[i].area);
            // A chord of angle θ ≤ outline_max_arc_angle cuts r²(θ − sin θ)/2 ≤ r² θ³/12 off the sector, so an arc
            // of length L loses at most r L θ²/12; cells without arcs are exact to rounding.
            const double r = std::sqrt(weights[i]);
            const double bound = r * diagram.cells[i].arc_length * outline_max_arc_angle * outline_max_arc_angle / 12.0;
            CHECK(std::abs(areas[p] - diagram.cells[i].area) <= bound * 1.0001 + 1e-12 * diagram.cells[i].area);
            CHECK(areas[p] <= diagram.cells[i].area * (1.0 + 1e-12));
            CHECK(fluid_back[p] == fluid[i]);
            CHECK(weight_back[p] == weights[i]);
            CHECK(velocity_back[3 * p] == velocity[i].x);
            CHECK(velocity_back[3 * p + 2] == 0.0);
        }
    }
}

TEST_CASE("vtk_polydata cuts the cells an obstacle cuts: the polygons hold the cells' areas and avoid it", "[vtk]") {
    const std::vector<Vec2> sites = test::random_sites(200, 11);
    const std::vector<double> weights(sites.size(), 0.0);
    const std::vector<Obstacle> obstacles{Obstacle::rectangle(Box{{0.3, 0.0}, {0.55, 0.25}}),
                                          Obstacle::polygon({{0.6, 0.6}, {0.9, 0.65}, {0.7, 0.85}})};
    DiagramDef def;
    def.obstacles = obstacles;
    const PowerDiagram diagram = compute_power_diagram(sites, weights, def);
    VtkCellFields fields;
    fields.obstacles = obstacles;
    const std::string document = vtk_polydata(diagram, sites, fields);
    const std::vector<double> particle = data_array(document, "particle");
    const std::vector<double> areas = polygon_areas(document);
    // Without air every piece is exact: per particle, the pieces sum to the core's cut area.
    std::vector<double> total(sites.size(), 0.0);
    for (std::size_t p = 0; p < particle.size(); ++p) total[static_cast<std::size_t>(particle[p])] += areas[p];
    for (std::size_t i = 0; i < sites.size(); ++i) CHECK_THAT(total[i], WithinAbs(diagram.cells[i].area, 1e-13));
    std::vector<int> pieces(sites.size(), 0);
    for (const double p : particle) ++pieces[static_cast<std::size_t>(p)];
    CHECK(std::count_if(pieces.begin(), pieces.end(), [](int k) { return k > 1; }) > 0);   // some cell is split
    const std::vector<double> points = data_array(document, "Points");
    for (std::size_t k = 0; k < points.size(); k += 3)
        for (const Obstacle& o : obstacles) CHECK_FALSE(o.contains({points[k], points[k + 1]}, 1e-12));
}

TEST_CASE("otfluid-run --vtk writes cells cut to the fluid domain around an obstacle", "[vtk][cli]") {
    namespace fs = std::filesystem;
    using namespace otfluid::test::cli;
    const fs::path folder = scratch_folder("vtk-obstacle");
    fs::create_directories(folder);
    test::write_text(folder / "scene.toml", "[simulation]\nsteps = 1\n[[fluid]]\nparticles = 200\n"
                                      "region = [{shape = \"rectangle\", min = [0.0, 0.2], max = [1.0, 0.6]}]\n"
                                      "[[obstacle]]\nshape = \"rectangle\"\nmin = [0.4, 0.0]\nmax = [0.6, 0.2]\n");
    REQUIRE(run_app(folder, "scene.toml --vtk --no-gif --no-frames --out run").code == 0);
    const std::string document = test::read_text(folder / "run" / "vtk" / "cells_00000.vtp");
    const std::vector<double> points = data_array(document, "Points");
    REQUIRE(points.size() > 30);
    const Obstacle block = Obstacle::rectangle(Box{{0.4, 0.0}, {0.6, 0.2}});
    for (std::size_t k = 0; k < points.size(); k += 3) CHECK_FALSE(block.contains({points[k], points[k + 1]}, 1e-12));
}

TEST_CASE("vtk_polydata refuses cells without boundaries and mismatched fields", "[vtk]") {
    const std::vector<Vec2> sites = test::random_sites(10, 3);
    const std::vector<double> weights(10, 0.0);
    DiagramDef no_boundaries;
    no_boundaries.keep_boundaries = false;
    CHECK_THROWS_WITH(vtk_polydata(compute_power_diagram(sites, weights, no_boundaries), sites, {}),
                      Contains("keep_boundaries"));
    const PowerDiagram diagram = compute_power_diagram(sites, weights);
    const std::vector<int> short_fluid(3, 0);
    CHECK_THROWS_WITH(vtk_polydata(diagram, sites, {short_fluid, {}, {}, {}, {}}), Contains("fluid has 3 entries for 10 cells"));
}

TEST_CASE("vtk_collection lists the series in order, escaping file names", "[vtk]") {
    const std::vector<VtkTimeStep> steps{{0.0, "cells_00000.vtp"}, {0.175, "a&b.vtp"}};
    const std::string pvd = vtk_collection(steps);
    CHECK_THAT(pvd, Contains("<VTKFile type=\"Collection\""));
    CHECK_THAT(pvd, Contains("timestep=\"0\" group=\"\" part=\"0\" file=\"cells_00000.vtp\""));
    CHECK_THAT(pvd, Contains("timestep=\"0.175\" group=\"\" part=\"0\" file=\"a&amp;b.vtp\""));
    CHECK(pvd.find("cells_00000") < pvd.find("a&amp;b"));
}

namespace {

// The <DataArray Name="name"> of a document with appended raw data, decoded from its UInt64 byte count and
// bytes (Float64, Int64 or Int32) after the '_' that opens the data.
std::vector<double> appended_array(const std::string& document, const std::string& name) {
    const std::size_t tag = document.find("Name=\"" + name + "\"");
    REQUIRE(tag != std::string::npos);
    const std::size_t open = document.rfind("<DataArray", tag);
    const std::string type = document.substr(document.find("type=\"", open) + 6, 7);
    const std::size_t offset_at = document.find("offset=\"", tag) + 8;
    const std::size_t offset = std::stoul(document.substr(offset_at, document.find('"', offset_at) - offset_at));
    const std::size_t base = document.find('_', document.find("<AppendedData encoding=\"raw\">")) + 1;
    std::uint64_t bytes = 0;
    std::memcpy(&bytes, document.data() + base + offset, sizeof bytes);
    const char* data = document.data() + base + offset + sizeof bytes;
    REQUIRE(base + offset + sizeof bytes + bytes <= document.size());
    std::vector<double> values;
    const auto decode = [&](auto zero) {
        using T = decltype(zero);
        REQUIRE(bytes % sizeof(T) == 0);
        for (std::size_t k = 0; k < bytes / sizeof(T); ++k) {
            T v{};
            std::memcpy(&v, data + k * sizeof(T), sizeof(T));
            values.push_back(static_cast<double>(v));
        }
    };
    if (type == "Float64") decode(0.0);
    else if (type == "Int64\" ") decode(std::int64_t{});
    else decode(std::int32_t{});
    return values;
}

}  // namespace

TEST_CASE("binary VTK files hold the ASCII files' values bit for bit, cells and particles", "[vtk]") {
    const std::vector<Vec2> sites = test::random_sites(150, 11);
    std::vector<double> weights(sites.size());
    test::Random random(4);
    for (double& w : weights) w = random.uniform(0.2, 0.6) / 150.0;
    DiagramDef def;
    def.air_weight = 0.0;
    const PowerDiagram diagram = compute_power_diagram(sites, weights, def);
    std::vector<int> fluid(sites.size());
    std::vector<Vec2> velocity(sites.size());
    std::vector<double> pressure(sites.size());
    for (std::size_t i = 0; i < sites.size(); ++i) {
        fluid[i] = static_cast<int>(i % 2);
        velocity[i] = {random.uniform(-1.0, 1.0), random.uniform(-1.0, 1.0)};
        pressure[i] = weights[i] * 50.0;
    }
    const std::string cells_ascii = vtk_polydata(diagram, sites, {fluid, weights, pressure, velocity, {}});
    const std::string cells_binary = vtk_polydata(diagram, sites, {fluid, weights, pressure, velocity, {}}, VtkEncoding::binary);
    CHECK(cells_binary.size() < cells_ascii.size());
    for (const char* name : {"Points", "connectivity", "offsets", "particle", "area", "fluid", "weight", "pressure", "velocity"}) {
        INFO(name);
        CHECK(appended_array(cells_binary, name) == data_array(cells_ascii, name));
    }

    const VtkPointFields fields{fluid, pressure, velocity};
    const std::string points_ascii = vtk_points(sites, fields, VtkEncoding::ascii);
    const std::string points_binary = vtk_points(sites, fields, VtkEncoding::binary);
    CHECK_THAT(points_ascii, Contains("NumberOfVerts=\"150\""));
    // One vertex per particle, in order, with its own position and fields.
    const std::vector<double> xyz = data_array(points_ascii, "Points");
    const std::vector<double> v = data_array(points_ascii, "velocity");
    const std::vector<double> connectivity = data_array(points_ascii, "connectivity");
    const std::vector<double> offsets = data_array(points_ascii, "offsets");
    REQUIRE(xyz.size() == 3 * sites.size());
    REQUIRE(connectivity.size() == sites.size());
    for (std::size_t i = 0; i < sites.size(); ++i) {
        CHECK(xyz[3 * i] == sites[i].x);
        CHECK(xyz[3 * i + 1] == sites[i].y);
        CHECK(v[3 * i] == velocity[i].x);
        CHECK(v[3 * i + 1] == velocity[i].y);
        CHECK(connectivity[i] == static_cast<double>(i));
        CHECK(offsets[i] == static_cast<double>(i + 1));
    }
    for (const char* name : {"Points", "connectivity", "offsets", "particle", "fluid", "pressure", "velocity"}) {
        INFO(name);
        CHECK(appended_array(points_binary, name) == data_array(points_ascii, name));
    }
    CHECK_THROWS_AS(vtk_points(sites, VtkPointFields{{}, std::span<const double>(pressure).first(3), {}}, VtkEncoding::ascii),
                    Error);
}
