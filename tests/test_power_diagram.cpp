// Power diagrams: closed forms on both backends, the two backends against each other on random inputs
// (cell by cell and edge by edge), the free surface against a Monte-Carlo estimate, degenerate inputs,
// bad inputs and determinism across thread counts.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/error.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/threads.hpp"
#include "support.hpp"


using otfluid::Box;
using otfluid::Cell;
using otfluid::DiagramBackend;
using otfluid::DiagramDef;
using otfluid::PowerDiagram;
using otfluid::Vec2;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

constexpr double pi = std::numbers::pi;

using otfluid::test::Random;

PowerDiagram compute(const std::vector<Vec2>& sites, const std::vector<double>& weights, DiagramBackend backend,
                     std::optional<double> air_weight = std::nullopt, Box box = {}) {
    DiagramDef def;
    def.box = box;
    def.backend = backend;
    def.air_weight = air_weight;
    return otfluid::compute_power_diagram(sites, weights, def);
}

using EdgeMap = std::map<std::pair<int, int>, double>;

EdgeMap edge_map(const PowerDiagram& d) {
    EdgeMap map;
    for (const otfluid::SharedEdge& e : d.edges) {
        CHECK(e.i < e.j);
        CHECK(map.count({e.i, e.j}) == 0);  // each pair once
        map[{e.i, e.j}] = e.length;
    }
    return map;
}

// The largest |a − b| over the union of keys, a missing pair counting as 0; `where` names it.
double worst_edge_difference(const EdgeMap& a, const EdgeMap& b, std::pair<int, int>& where) {
    double worst = 0.0;
    auto visit = [&](const EdgeMap& x, const EdgeMap& y) {
        for (const auto& [key, length] : x) {
            const auto other = y.find(key);
            const double diff = std::abs(length - (other == y.end() ? 0.0 : other->second));
            if (diff > worst) {
                worst = diff;
                where = key;
            }
        }
    };
    visit(a, b);
    visit(b, a);
    return worst;
}

// Both backends' diagrams agree cell by cell and edge by edge. Tolerances from the brief: areas and first
// moments to 1e-12 |box| (times the box side for first moments), centroids (cells of area ≥ 1e-9 |box|),
// edge lengths, second moments and arc lengths to 1e-12 in the matching units of the box side.
void check_same_diagram(const PowerDiagram& a, const PowerDiagram& b, const Box& box) {
    REQUIRE(a.cells.size() == b.cells.size());
    const double side = std::max(box.width(), box.height());
    const double area_tol = 1e-12 * box.area();
    struct Worst {
        double value = 0.0;
        std::size_t index = 0;
        void update(double v, std::size_t i) {
            if (v > value) {
                value = v;
                index = i;
            }
        }
    } area, moment, centroid, second, arc;
    for (std::size_t i = 0; i < a.cells.size(); ++i) {
        const Cell& p = a.cells[i];
        const Cell& q = b.cells[i];
        area.update(std::abs(p.area - q.area), i);
        moment.update(std::max(std::abs(p.first_moment.x - q.first_moment.x), std::abs(p.first_moment.y - q.first_moment.y)), i);
        if (p.area >= 1e-9 * box.area() || q.area >= 1e-9 * box.area())
            centroid.update(std::max(std::abs(p.centroid.x - q.centroid.x), std::abs(p.centroid.y - q.centroid.y)), i);
        second.update(std::abs(p.second_moment - q.second_moment), i);
        arc.update(std::abs(p.arc_length - q.arc_length), i);
    }
    INFO("worst area difference at cell " << area.index);
    CHECK(area.value <= area_tol);
    INFO("worst first-moment difference at cell " << moment.index);
    CHECK(moment.value <= area_tol * side);
    INFO("worst centroid difference at cell " << centroid.index);
    CHECK(centroid.value <= 1e-12 * side);
    INFO("worst second-moment difference at cell " << second.index);
    CHECK(second.value <= area_tol * side * side);
    INFO("worst arc-length difference at cell " << arc.index);
    CHECK(arc.value <= 1e-12 * side);
    std::pair<int, int> where{-1, -1};
    const double edge = worst_edge_difference(edge_map(a), edge_map(b), where);
    INFO("worst shared-edge difference at (" << where.first << ", " << where.second << ")");
    CHECK(edge <= 1e-12 * side);
    CHECK_THAT(a.fluid_area(), WithinAbs(b.fluid_area(), area_tol));
}

// Point in cell from the returned boundary alone: on the left of every straight piece (start → next
// start) and, when the cell has arc pieces, in the circle about the site through their starts. `margin`
// > 0 asks for strictly inside by that distance, < 0 allows that much outside.
bool inside_cell(const Cell& cell, Vec2 site, Vec2 x, double margin) {
    const std::size_t n = cell.boundary.size();
    if (n == 0) return false;
    double radius = -1.0;
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 a = cell.boundary[k].start;
        if (cell.boundary[k].neighbour == otfluid::arc_edge) {
            radius = std::max(radius, otfluid::norm(a - site));
            continue;
        }
        const Vec2 b = cell.boundary[(k + 1) % n].start;
        const double length = otfluid::norm(b - a);
        if (length < 1e-14) continue;
        if (otfluid::cross(b - a, x - a) / length < margin) return false;
    }
    return radius < 0.0 || radius - otfluid::norm(x - site) >= margin;
}

struct BoundingBox {
    Vec2 min{INFINITY, INFINITY};
    Vec2 max{-INFINITY, -INFINITY};
};

// Checks the free surface against samples: Σ|C_i| against the Monte-Carlo estimate of the fluid region
// {x : some i minimises |x − y_i|² − w_i and |x − y_i|² ≤ w_i − w_air}, within 4 standard deviations of the
// binomial estimate, and that the returned boundaries put every clear sample in its own cell only.
void check_free_surface_by_sampling(const std::vector<Vec2>& sites, const std::vector<double>& weights,
                                    double air_weight, const PowerDiagram& d, const Box& box, int samples,
                                    std::uint64_t seed) {
    const std::size_t n = sites.size();
    std::vector<double> radius(n);
    for (std::size_t i = 0; i < n; ++i) radius[i] = std::sqrt(std::max(weights[i] - air_weight, 0.0));

    // Cells into buckets by the bounding box of their boundary (and disk when they have an arc).
    const int grid = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(n))));
    std::vector<std::vector<std::size_t>> buckets(static_cast<std::size_t>(grid * grid));
    auto bucket_of = [&](double v, double lo, double width) {
        return std::clamp(static_cast<int>((v - lo) / width * grid), 0, grid - 1);
    };
    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = d.cells[i];
        if (cell.boundary.empty()) continue;
        BoundingBox bb;
        bool has_arc = false;
        for (const otfluid::CellVertex& v : cell.boundary) {
            bb.min = {std::min(bb.min.x, v.start.x), std::min(bb.min.y, v.start.y)};
            bb.max = {std::max(bb.max.x, v.start.x), std::max(bb.max.y, v.start.y)};
            has_arc = has_arc || v.neighbour == otfluid::arc_edge;
        }
        if (has_arc) {
            bb.min = {std::min(bb.min.x, sites[i].x - radius[i]), std::min(bb.min.y, sites[i].y - radius[i])};
            bb.max = {std::max(bb.max.x, sites[i].x + radius[i]), std::max(bb.max.y, sites[i].y + radius[i])};
        }
        for (int gx = bucket_of(bb.min.x, box.min.x, box.width()); gx <= bucket_of(bb.max.x, box.min.x, box.width()); ++gx)
            for (int gy = bucket_of(bb.min.y, box.min.y, box.height()); gy <= bucket_of(bb.max.y, box.min.y, box.height()); ++gy)
                buckets[static_cast<std::size_t>(gx * grid + gy)].push_back(i);
    }

    Random random(seed);
    long fluid = 0;
    long clear = 0, misplaced = 0, doubly = 0, air_in_cell = 0;
    for (int s = 0; s < samples; ++s) {
        const Vec2 x{random.uniform(box.min.x, box.max.x), random.uniform(box.min.y, box.max.y)};
        // The argmin of the power, and the runner-up's power.
        std::size_t best = 0;
        double p_best = INFINITY, p_second = INFINITY;
        for (std::size_t i = 0; i < n; ++i) {
            const double p = otfluid::squared_norm(x - sites[i]) - weights[i];
            if (p < p_best) {
                p_second = p_best;
                p_best = p;
                best = i;
            } else if (p < p_second) {
                p_second = p;
            }
        }
        const double disk_excess = weights[best] - air_weight - otfluid::squared_norm(x - sites[best]);
        if (disk_excess >= 0.0) ++fluid;

        const auto& candidates = buckets[static_cast<std::size_t>(bucket_of(x.x, box.min.x, box.width()) * grid +
                                                                  bucket_of(x.y, box.min.y, box.height()))];
        int strictly_inside = 0;
        bool in_best = false;
        for (std::size_t i : candidates) {
            if (inside_cell(d.cells[i], sites[i], x, 1e-12)) ++strictly_inside;
            if (i == best && inside_cell(d.cells[i], sites[i], x, -1e-12)) in_best = true;
        }
        if (strictly_inside > 1) ++doubly;
        const bool clear_power = p_second - p_best > 1e-9;
        if (clear_power && disk_excess > 1e-9) {
            ++clear;
            if (!in_best) ++misplaced;
        }
        if (disk_excess < -1e-9 && strictly_inside > 0) ++air_in_cell;
    }
    CHECK(doubly == 0);
    CHECK(misplaced == 0);
    CHECK(air_in_cell == 0);
    CHECK(clear > 0);

    const double p = d.fluid_area() / box.area();
    const double estimate = box.area() * static_cast<double>(fluid) / samples;
    const double sigma = box.area() * std::sqrt(std::max(p * (1.0 - p), 0.0) / samples);
    INFO("Σ|C_i| = " << d.fluid_area() << ", Monte-Carlo estimate " << estimate << " from " << samples
                     << " samples, 4σ = " << 4.0 * sigma);
    CHECK(std::abs(d.fluid_area() - estimate) <= 4.0 * sigma + 1e-12);
    CHECK(d.fluid_area() < box.area());  // the air is really there
}

std::string bits_of(const PowerDiagram& d) {
    std::ostringstream text;
    auto put = [&](double v) { text << std::bit_cast<std::uint64_t>(v) << ' '; };
    for (const Cell& c : d.cells) {
        put(c.area);
        put(c.first_moment.x);
        put(c.first_moment.y);
        put(c.centroid.x);
        put(c.centroid.y);
        put(c.second_moment);
        put(c.arc_length);
        for (const otfluid::CellVertex& v : c.boundary) {
            put(v.start.x);
            put(v.start.y);
            text << v.neighbour << ' ';
        }
        text << '\n';
    }
    for (const otfluid::SharedEdge& e : d.edges) {
        text << e.i << ' ' << e.j << ' ';
        put(e.length);
    }
    for (const Vec2 m : d.edge_midpoints) {
        put(m.x);
        put(m.y);
    }
    return text.str();
}

const DiagramBackend both_backends[] = {DiagramBackend::cgal, DiagramBackend::clipper};

}  // namespace

TEST_CASE("one site owns the whole box", "[diagram]") {
    const DiagramBackend backend = GENERATE(DiagramBackend::cgal, DiagramBackend::clipper);
    INFO(otfluid::to_string(backend));
    const Vec2 y{0.3, 0.7};
    const PowerDiagram d = compute({y}, {0.05}, backend);
    REQUIRE(d.cells.size() == 1);
    const Cell& c = d.cells[0];
    CHECK_THAT(c.area, WithinAbs(1.0, 1e-15));
    CHECK_THAT(c.centroid.x, WithinAbs(0.5, 1e-15));
    CHECK_THAT(c.centroid.y, WithinAbs(0.5, 1e-15));
    CHECK_THAT(c.first_moment.x, WithinAbs(0.5, 1e-15));
    // ∫(x − 0.3)² + (y − 0.7)² over the unit square = 2 (0.7³ + 0.3³) / 3.
    CHECK_THAT(c.second_moment, WithinAbs(2.0 * (std::pow(0.7, 3) + std::pow(0.3, 3)) / 3.0, 1e-15));
    CHECK(c.arc_length == 0.0);
    CHECK(d.edges.empty());
    REQUIRE(c.boundary.size() == 4);
    for (const otfluid::CellVertex& v : c.boundary) CHECK(v.neighbour == otfluid::box_edge);
    CHECK_THAT(d.box_area, WithinAbs(1.0, 0.0));
    CHECK_THAT(d.fluid_area(), WithinAbs(1.0, 1e-15));
    CHECK_THAT(d.air_area(), WithinAbs(0.0, 1e-15));

    // Another box, a site outside it.
    const Box box{{-1.0, 2.0}, {3.0, 2.5}};
    const PowerDiagram e = compute({{5.0, -1.0}}, {0.0}, backend, std::nullopt, box);
    CHECK_THAT(e.cells[0].area, WithinAbs(2.0, 1e-14));
    CHECK_THAT(e.cells[0].centroid.x, WithinAbs(1.0, 1e-14));
    CHECK_THAT(e.cells[0].centroid.y, WithinAbs(2.25, 1e-14));
    CHECK_THAT(e.box_area, WithinAbs(2.0, 0.0));
}

TEST_CASE("two sites: the power bisector moves towards the lighter site", "[diagram]") {
    const DiagramBackend backend = GENERATE(DiagramBackend::cgal, DiagramBackend::clipper);
    INFO(otfluid::to_string(backend));
    // |x − y1|² − w1 = |x − y2|² − w2 with y1 = (.25, .5), y2 = (.75, .5): (x − .25)² − (x − .75)² = x − .5
    // = w1 − w2 = −0.2, so the boundary is the line x = 0.3.
    const PowerDiagram d = compute({{0.25, 0.5}, {0.75, 0.5}}, {0.1, 0.3}, backend);
    REQUIRE(d.cells.size() == 2);
    CHECK_THAT(d.cells[0].area, WithinAbs(0.3, 1e-15));
    CHECK_THAT(d.cells[1].area, WithinAbs(0.7, 1e-15));
    CHECK_THAT(d.cells[0].centroid.x, WithinAbs(0.15, 1e-15));
    CHECK_THAT(d.cells[1].centroid.x, WithinAbs(0.65, 1e-15));
    CHECK_THAT(d.cells[0].centroid.y, WithinAbs(0.5, 1e-15));
    CHECK_THAT(d.cells[1].centroid.y, WithinAbs(0.5, 1e-15));
    // ∫ over [0, .3] x [0, 1] of (x − .25)² + (y − .5)², and over [.3, 1] x [0, 1] about (.75, .5).
    CHECK_THAT(d.cells[0].second_moment, WithinAbs((std::pow(0.05, 3) + std::pow(0.25, 3)) / 3.0 + 0.3 / 12.0, 1e-15));
    CHECK_THAT(d.cells[1].second_moment, WithinAbs((std::pow(0.25, 3) + std::pow(0.45, 3)) / 3.0 + 0.7 / 12.0, 1e-15));
    REQUIRE(d.edges.size() == 1);
    CHECK(d.edges[0].i == 0);
    CHECK(d.edges[0].j == 1);
    CHECK_THAT(d.edges[0].length, WithinAbs(1.0, 1e-15));
    // The shared edge is labelled with the neighbour in each cell's boundary and lies on x = 0.3.
    int labelled = 0;
    for (std::size_t k = 0; k < d.cells[0].boundary.size(); ++k)
        if (d.cells[0].boundary[k].neighbour == 1) {
            ++labelled;
            CHECK_THAT(d.cells[0].boundary[k].start.x, WithinAbs(0.3, 1e-15));
        }
    CHECK(labelled == 1);
}

TEST_CASE("a k x k grid of equal weights gives k² squares", "[diagram]") {
    const DiagramBackend backend = GENERATE(DiagramBackend::cgal, DiagramBackend::clipper);
    const int k = GENERATE(range(2, 11));
    INFO(otfluid::to_string(backend) << ", k = " << k);
    std::vector<Vec2> sites;
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) sites.push_back({(a + 0.5) / k, (b + 0.5) / k});
    const std::vector<double> weights(sites.size(), 0.01);
    const PowerDiagram d = compute(sites, weights, backend);
    const double s = 1.0 / k;
    for (std::size_t i = 0; i < sites.size(); ++i) {
        INFO("cell " << i);
        CHECK_THAT(d.cells[i].area, WithinAbs(s * s, 1e-15));
        CHECK_THAT(d.cells[i].centroid.x, WithinAbs(sites[i].x, 1e-15));
        CHECK_THAT(d.cells[i].centroid.y, WithinAbs(sites[i].y, 1e-15));
        CHECK_THAT(d.cells[i].second_moment, WithinAbs(std::pow(s, 4) / 6.0, 1e-16));  // s⁴/6 about the centre
    }
    CHECK_THAT(d.fluid_area(), WithinAbs(1.0, 1e-13));
    // The 2k(k − 1) grid neighbours share an edge of length 1/k; diagonal neighbours meet at a corner only
    // (CGAL's triangulation of four co-circular sites links one diagonal, clipping by it leaves ~0).
    int grid_edges = 0;
    for (const otfluid::SharedEdge& e : d.edges) {
        const int ai = e.i / k, bi = e.i % k, aj = e.j / k, bj = e.j % k;
        const bool adjacent = std::abs(ai - aj) + std::abs(bi - bj) == 1;
        INFO("edge (" << e.i << ", " << e.j << ")");
        if (adjacent) {
            ++grid_edges;
            CHECK_THAT(e.length, WithinAbs(s, 1e-15));
        } else {
            CHECK_THAT(e.length, WithinAbs(0.0, 1e-15));
        }
    }
    CHECK(grid_edges == 2 * k * (k - 1));
}

TEST_CASE("free surface: a single site's disk", "[diagram]") {
    const DiagramBackend backend = GENERATE(DiagramBackend::cgal, DiagramBackend::clipper);
    INFO(otfluid::to_string(backend));
    SECTION("well inside the box: the whole disk") {
        const Vec2 y{0.45, 0.6};
        const double w = 0.05, air = 0.01;
        const double r = std::sqrt(w - air);  // 0.2
        const PowerDiagram d = compute({y}, {w}, backend, air);
        const Cell& c = d.cells[0];
        CHECK_THAT(c.area, WithinAbs(pi * r * r, 1e-15));
        CHECK_THAT(c.centroid.x, WithinAbs(y.x, 1e-15));
        CHECK_THAT(c.centroid.y, WithinAbs(y.y, 1e-15));
        CHECK_THAT(c.second_moment, WithinAbs(pi * std::pow(r, 4) / 2.0, 1e-15));
        CHECK_THAT(c.arc_length, WithinAbs(2.0 * pi * r, 1e-15));
        REQUIRE(c.boundary.size() == 1);
        CHECK(c.boundary[0].neighbour == otfluid::arc_edge);
        CHECK_THAT(d.air_area(), WithinAbs(1.0 - pi * r * r, 1e-15));
    }
    SECTION("cut by the box edge x = 0 at distance h = 0.1 from the site") {
        const Vec2 y{0.1, 0.5};
        const double r = std::sqrt(0.04);
        const double h = 0.1;
        const PowerDiagram d = compute({y}, {0.04}, backend, 0.0);
        const double segment = r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h);  // the part beyond x = 0
        CHECK_THAT(d.cells[0].area, WithinAbs(pi * r * r - segment, 1e-15));
        CHECK_THAT(d.cells[0].arc_length, WithinAbs(2.0 * pi * r - 2.0 * r * std::acos(h / r), 1e-14));
        CHECK_THAT(d.cells[0].centroid.y, WithinAbs(0.5, 1e-15));
        CHECK(d.cells[0].centroid.x > y.x);
    }
    SECTION("a weight at or below the air weight: an empty cell") {
        const PowerDiagram d = compute({{0.5, 0.5}, {0.2, 0.2}}, {0.01, 0.05}, backend, 0.01);
        CHECK(d.cells[0].area == 0.0);
        CHECK(d.cells[0].empty());
        CHECK(d.cells[0].boundary.empty());
        CHECK(d.cells[0].centroid == Vec2{0.5, 0.5});  // the site itself when empty
        CHECK(d.cells[1].area > 0.0);
    }
    SECTION("two overlapping disks split by their bisector") {
        // Sites (.4, .5), (.6, .5), equal weights, r = 0.2: each cell is its disk minus the segment beyond
        // x = 0.5 (distance 0.1), and the shared edge is that chord, 2 sqrt(r² − 0.1²).
        const double r = std::sqrt(0.04);
        const PowerDiagram d = compute({{0.4, 0.5}, {0.6, 0.5}}, {0.04, 0.04}, backend, 0.0);
        const double segment = r * r * std::acos(0.1 / r) - 0.1 * std::sqrt(r * r - 0.01);
        for (const Cell& c : d.cells) {
            CHECK_THAT(c.area, WithinAbs(pi * r * r - segment, 1e-15));
            CHECK_THAT(c.arc_length, WithinAbs(2.0 * pi * r - 2.0 * r * std::acos(0.1 / r), 1e-14));
        }
        REQUIRE(d.edges.size() == 1);
        CHECK_THAT(d.edges[0].length, WithinAbs(2.0 * std::sqrt(r * r - 0.01), 1e-15));
    }
}

TEST_CASE("random inputs: both backends agree without air", "[diagram]") {
    const int n = GENERATE(10, 100, 1000, 2000);
    INFO("N = " << n);
    Random random(1000 + static_cast<std::uint64_t>(n));
    std::vector<Vec2> sites(static_cast<std::size_t>(n));
    std::vector<double> weights(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        sites[static_cast<std::size_t>(i)] = {random.uniform(0.0, 1.0), random.uniform(0.0, 1.0)};
        weights[static_cast<std::size_t>(i)] = random.uniform(0.0, 1.0 / n);  // mean cell area 1/N
    }
    const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal);
    const PowerDiagram clipper = compute(sites, weights, DiagramBackend::clipper);
    check_same_diagram(cgal, clipper, Box{});
    CHECK_THAT(cgal.fluid_area(), WithinAbs(1.0, 1e-12));
    CHECK_THAT(clipper.fluid_area(), WithinAbs(1.0, 1e-12));
    for (const Cell& c : cgal.cells) CHECK(c.arc_length == 0.0);
    // Each shared edge is in both cells' boundaries, labelled with the other site.
    for (const otfluid::SharedEdge& e : cgal.edges) {
        if (e.length < 1e-12) continue;
        auto labelled = [](const Cell& c, int j) {
            return std::any_of(c.boundary.begin(), c.boundary.end(), [j](const otfluid::CellVertex& v) { return v.neighbour == j; });
        };
        CHECK(labelled(cgal.cells[static_cast<std::size_t>(e.i)], e.j));
        CHECK(labelled(cgal.cells[static_cast<std::size_t>(e.j)], e.i));
    }
}

TEST_CASE("random inputs: both backends agree with air and the free surface matches sampling", "[diagram]") {
    const int n = GENERATE(10, 100, 1000, 2000);
    INFO("N = " << n);
    Random random(2000 + static_cast<std::uint64_t>(n));
    std::vector<Vec2> sites(static_cast<std::size_t>(n));
    std::vector<double> weights(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        sites[static_cast<std::size_t>(i)] = {random.uniform(0.0, 1.0), random.uniform(0.0, 1.0)};
        weights[static_cast<std::size_t>(i)] = random.uniform(0.0, 1.0 / n);
    }
    // Disk radii² = w_i + 0.3/N in [0.3, 1.3] / N: comparable to the cells, so most cells are cut.
    const double air = -0.3 / n;
    const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal, air);
    const PowerDiagram clipper = compute(sites, weights, DiagramBackend::clipper, air);
    check_same_diagram(cgal, clipper, Box{});
    int cut = 0;
    for (const Cell& c : cgal.cells) cut += c.arc_length > 0.0 ? 1 : 0;
    CHECK(cut >= n / 4);
    check_free_surface_by_sampling(sites, weights, air, cgal, Box{}, 100000, 77);
}

TEST_CASE("random inputs in an offset non-square box", "[diagram]") {
    const Box box{{-3.0, 10.0}, {-1.0, 11.5}};  // area 3
    const int n = 200;
    Random random(3);
    std::vector<Vec2> sites(n);
    std::vector<double> weights(n);
    for (int i = 0; i < n; ++i) {
        sites[static_cast<std::size_t>(i)] = {random.uniform(box.min.x, box.max.x), random.uniform(box.min.y, box.max.y)};
        weights[static_cast<std::size_t>(i)] = random.uniform(0.0, box.area() / n);
    }
    const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal, std::nullopt, box);
    const PowerDiagram clipper = compute(sites, weights, DiagramBackend::clipper, std::nullopt, box);
    check_same_diagram(cgal, clipper, box);
    CHECK_THAT(cgal.fluid_area(), WithinAbs(box.area(), 1e-12 * box.area()));
    const double air = -0.3 * box.area() / n;
    const PowerDiagram cgal_air = compute(sites, weights, DiagramBackend::cgal, air, box);
    check_same_diagram(cgal_air, compute(sites, weights, DiagramBackend::clipper, air, box), box);
    check_free_surface_by_sampling(sites, weights, air, cgal_air, box, 50000, 78);
}

TEST_CASE("degenerate inputs: collinear sites", "[diagram]") {
    const int n = GENERATE(2, 3, 50);
    const int direction = GENERATE(0, 1, 2, 3);  // horizontal, vertical, diagonal, anti-diagonal (inexact)
    INFO("N = " << n << ", direction " << direction);
    Random random(static_cast<std::uint64_t>(100 * n + direction));
    std::vector<Vec2> sites;
    std::vector<double> weights;
    for (int i = 0; i < n; ++i) {
        const double t = random.uniform(0.0, 1.0);
        sites.push_back(direction == 0 ? Vec2{t, 0.5} : direction == 1 ? Vec2{0.3, t} : direction == 2 ? Vec2{t, t} : Vec2{t, 1.0 - t});
        weights.push_back(random.uniform(0.0, 0.2 / n));
    }
    for (const bool with_air : {false, true}) {
        INFO((with_air ? "with air" : "without air"));
        const std::optional<double> air = with_air ? std::optional<double>(-0.5 / n) : std::nullopt;
        const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal, air);
        const PowerDiagram clipper = compute(sites, weights, DiagramBackend::clipper, air);
        check_same_diagram(cgal, clipper, Box{});
        if (!with_air) {
            CHECK_THAT(cgal.fluid_area(), WithinAbs(1.0, 1e-12));
            CHECK_THAT(clipper.fluid_area(), WithinAbs(1.0, 1e-12));
        }
    }
    // Equal weights on a horizontal line: vertical strips bounded by the midpoints.
    if (direction == 0) {
        std::vector<double> xs;
        for (const Vec2& s : sites) xs.push_back(s.x);
        std::sort(xs.begin(), xs.end());
        const PowerDiagram d = compute(sites, std::vector<double>(sites.size(), 0.0), DiagramBackend::cgal);
        for (std::size_t i = 0; i < sites.size(); ++i) {
            const auto at = std::lower_bound(xs.begin(), xs.end(), sites[i].x) - xs.begin();
            const double left = at == 0 ? 0.0 : 0.5 * (xs[static_cast<std::size_t>(at) - 1] + sites[i].x);
            const double right = static_cast<std::size_t>(at) + 1 == xs.size() ? 1.0 : 0.5 * (xs[static_cast<std::size_t>(at) + 1] + sites[i].x);
            CHECK_THAT(d.cells[i].area, WithinAbs(right - left, 1e-14));
        }
    }
}

TEST_CASE("degenerate inputs: many collinear sites in any order, some hidden, match the clipper", "[diagram]") {
    // Exactly collinear sites take CGAL's one-dimensional triangulation, which the CGAL backend fills in
    // order along the line (its point location there scans every edge otherwise); the cells must not
    // depend on that order. Sites in random order, weights spread enough to hide some sites. On a
    // horizontal line without air each cell is the strip between its nearest bisectors, computed here
    // from all pairs.
    const int n = 600;
    const int direction = GENERATE(0, 1, 2);  // horizontal, vertical, slope 1/4 (exact in binary)
    INFO("direction " << direction);
    Random random(static_cast<std::uint64_t>(7000 + direction));
    std::vector<Vec2> sites;
    std::vector<double> weights;
    for (int i = 0; i < n; ++i) {
        const double t = random.uniform(0.0, 1.0);
        sites.push_back(direction == 0 ? Vec2{t, 0.5} : direction == 1 ? Vec2{0.3, t} : Vec2{t, 0.25 * t});
        weights.push_back(random.uniform(0.0, 4.0 / (static_cast<double>(n) * n)));
    }
    for (const bool with_air : {false, true}) {
        INFO((with_air ? "with air" : "without air"));
        const std::optional<double> air = with_air ? std::optional<double>(-0.25 / (static_cast<double>(n) * n)) : std::nullopt;
        const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal, air);
        const PowerDiagram clipper = compute(sites, weights, DiagramBackend::clipper, air);
        double worst_area = 0.0;
        for (std::size_t i = 0; i < sites.size(); ++i)
            worst_area = std::max(worst_area, std::abs(cgal.cells[i].area - clipper.cells[i].area));
        CHECK(worst_area <= 1e-12);
        CHECK(edge_map(cgal).size() == edge_map(clipper).size());
        if (with_air) continue;
        CHECK(std::any_of(cgal.cells.begin(), cgal.cells.end(), [](const Cell& c) { return c.area == 0.0; }));  // hidden sites
        CHECK_THAT(cgal.fluid_area(), WithinAbs(1.0, 1e-12));
        if (direction != 0) continue;
        double worst_strip = 0.0, worst_centre = 0.0;
        for (std::size_t i = 0; i < sites.size(); ++i) {
            double left = 0.0, right = 1.0;
            for (std::size_t j = 0; j < sites.size(); ++j) {
                if (j == i) continue;
                const double d = sites[j].x - sites[i].x;
                const double bisector = 0.5 * (sites[i].x + sites[j].x) + (weights[i] - weights[j]) / (2.0 * d);
                if (d > 0.0) right = std::min(right, bisector);
                else left = std::max(left, bisector);
            }
            const double width = std::max(right - left, 0.0);
            worst_strip = std::max(worst_strip, std::abs(cgal.cells[i].area - width));
            if (width > 1e-6) worst_centre = std::max(worst_centre, std::abs(cgal.cells[i].centroid.x - 0.5 * (left + right)));
        }
        CHECK(worst_strip <= 1e-12);
        CHECK(worst_centre <= 1e-9);
    }
}

TEST_CASE("degenerate inputs: sites on the box boundary or corners and outside it", "[diagram]") {
    SECTION("the four corners, equal weights: four quadrants") {
        const std::vector<Vec2> corners{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (const DiagramBackend backend : both_backends) {
            INFO(otfluid::to_string(backend));
            const PowerDiagram d = compute(corners, {0.0, 0.0, 0.0, 0.0}, backend);
            for (std::size_t i = 0; i < 4; ++i) {
                CHECK_THAT(d.cells[i].area, WithinAbs(0.25, 1e-15));
                CHECK_THAT(d.cells[i].centroid.x, WithinAbs(corners[i].x == 0 ? 0.25 : 0.75, 1e-15));
                CHECK_THAT(d.cells[i].centroid.y, WithinAbs(corners[i].y == 0 ? 0.25 : 0.75, 1e-15));
            }
        }
    }
    SECTION("random sites on the boundary") {
        Random random(5);
        std::vector<Vec2> sites;
        std::vector<double> weights;
        for (int i = 0; i < 40; ++i) {
            const double t = random.uniform(0.0, 1.0);
            const int side = i % 4;
            sites.push_back(side == 0 ? Vec2{t, 0.0} : side == 1 ? Vec2{1.0, t} : side == 2 ? Vec2{t, 1.0} : Vec2{0.0, t});
            weights.push_back(random.uniform(0.0, 0.01));
        }
        sites.push_back({0.5, 0.5});
        weights.push_back(0.0);
        const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal);
        check_same_diagram(cgal, compute(sites, weights, DiagramBackend::clipper), Box{});
        CHECK_THAT(cgal.fluid_area(), WithinAbs(1.0, 1e-12));
    }
    SECTION("sites outside the box") {
        Random random(6);
        std::vector<Vec2> sites;
        std::vector<double> weights;
        for (int i = 0; i < 60; ++i) {
            sites.push_back({random.uniform(-1.0, 2.0), random.uniform(-1.0, 2.0)});
            weights.push_back(random.uniform(0.0, 0.05));
        }
        // All of them outside, on a line above the box.
        std::vector<Vec2> above;
        for (int i = 0; i < 10; ++i) above.push_back({random.uniform(-0.5, 1.5), 1.5});
        const std::vector<double> above_weights(above.size(), 0.0);
        for (const std::optional<double> air : {std::optional<double>{}, std::optional<double>{-0.05}}) {
            INFO((air ? "with air" : "without air"));
            const PowerDiagram cgal = compute(sites, weights, DiagramBackend::cgal, air);
            check_same_diagram(cgal, compute(sites, weights, DiagramBackend::clipper, air), Box{});
            const PowerDiagram line = compute(above, above_weights, DiagramBackend::cgal, air);
            check_same_diagram(line, compute(above, above_weights, DiagramBackend::clipper, air), Box{});
            if (!air) {
                CHECK_THAT(cgal.fluid_area(), WithinAbs(1.0, 1e-12));
                CHECK_THAT(line.fluid_area(), WithinAbs(1.0, 1e-12));
            }
        }
        // A site far away owns nothing, without error.
        const PowerDiagram far = compute({{0.5, 0.5}, {50.0, 50.0}}, {0.0, 0.0}, DiagramBackend::cgal);
        CHECK(far.cells[1].area == 0.0);
        CHECK_THAT(far.cells[0].area, WithinAbs(1.0, 1e-15));
    }
}

TEST_CASE("degenerate inputs: N = 1 to 3 and the empty input", "[diagram]") {
    for (const DiagramBackend backend : both_backends) {
        INFO(otfluid::to_string(backend));
        const PowerDiagram empty = compute({}, {}, backend);
        CHECK(empty.cells.empty());
        CHECK(empty.edges.empty());
        CHECK_THAT(empty.box_area, WithinAbs(1.0, 0.0));
        CHECK(empty.fluid_area() == 0.0);
        const PowerDiagram one = compute({{0.9, 0.1}}, {-3.0}, backend);
        CHECK_THAT(one.cells[0].area, WithinAbs(1.0, 1e-15));
        const PowerDiagram two = compute({{0.2, 0.9}, {0.6, 0.1}}, {0.0, 0.05}, backend);
        CHECK_THAT(two.fluid_area(), WithinAbs(1.0, 1e-15));
        const PowerDiagram three = compute({{0.2, 0.9}, {0.6, 0.1}, {0.9, 0.8}}, {0.0, 0.05, 0.02}, backend);
        CHECK_THAT(three.fluid_area(), WithinAbs(1.0, 1e-15));
        CHECK(three.edges.size() == 3);
    }
    check_same_diagram(compute({{0.2, 0.9}, {0.6, 0.1}, {0.9, 0.8}}, {0.0, 0.05, 0.02}, DiagramBackend::cgal),
                       compute({{0.2, 0.9}, {0.6, 0.1}, {0.9, 0.8}}, {0.0, 0.05, 0.02}, DiagramBackend::clipper), Box{});
}

TEST_CASE("degenerate inputs: duplicated sites", "[diagram]") {
    const std::vector<Vec2> sites{{0.3, 0.4}, {0.8, 0.6}, {0.3, 0.4}};
    SECTION("equal weights, CGAL: one of the two owns the cell, the other is empty") {
        const PowerDiagram reference = compute({{0.3, 0.4}, {0.8, 0.6}}, {0.01, 0.0}, DiagramBackend::clipper);
        const PowerDiagram d = compute(sites, {0.01, 0.0, 0.01}, DiagramBackend::cgal);
        const double a0 = d.cells[0].area, a2 = d.cells[2].area;
        CHECK(std::min(a0, a2) == 0.0);
        CHECK_THAT(std::max(a0, a2), WithinAbs(reference.cells[0].area, 1e-15));
        CHECK_THAT(d.cells[1].area, WithinAbs(reference.cells[1].area, 1e-15));
        CHECK_THAT(d.fluid_area(), WithinAbs(1.0, 1e-15));
        // Two equal sites alone: dimension 0 in CGAL.
        const PowerDiagram pair = compute({{0.5, 0.5}, {0.5, 0.5}}, {0.0, 0.0}, DiagramBackend::cgal);
        CHECK_THAT(pair.fluid_area(), WithinAbs(1.0, 1e-15));
        CHECK(std::min(pair.cells[0].area, pair.cells[1].area) == 0.0);
    }
    SECTION("equal weights, clipper: known limitation, both keep the cell") {
        // Known limitation of the clipper: the bisector of two identical weighted sites is the whole plane
        // (power difference ≡ 0), so neither clips the other and both keep the full cell; the areas then
        // sum to 1 + |cell| instead of 1. CGAL hides one of them. Documented in power_diagram_clipper.cpp.
        const PowerDiagram reference = compute({{0.3, 0.4}, {0.8, 0.6}}, {0.01, 0.0}, DiagramBackend::clipper);
        const PowerDiagram d = compute(sites, {0.01, 0.0, 0.01}, DiagramBackend::clipper);
        CHECK_THAT(d.cells[0].area, WithinAbs(reference.cells[0].area, 1e-15));
        CHECK_THAT(d.cells[2].area, WithinAbs(reference.cells[0].area, 1e-15));
        CHECK_THAT(d.fluid_area(), WithinAbs(1.0 + reference.cells[0].area, 1e-15));
    }
    SECTION("unequal weights: the lighter copy is empty on both backends") {
        const PowerDiagram reference = compute({{0.3, 0.4}, {0.8, 0.6}}, {0.02, 0.0}, DiagramBackend::clipper);
        for (const DiagramBackend backend : both_backends) {
            INFO(otfluid::to_string(backend));
            for (const bool heavy_first : {true, false}) {
                const std::vector<double> weights = heavy_first ? std::vector<double>{0.02, 0.0, 0.01}
                                                                : std::vector<double>{0.01, 0.0, 0.02};
                const PowerDiagram d = compute(sites, weights, backend);
                const std::size_t heavy = heavy_first ? 0 : 2, light = heavy_first ? 2 : 0;
                CHECK(d.cells[light].area == 0.0);
                CHECK_THAT(d.cells[heavy].area, WithinAbs(reference.cells[0].area, 1e-15));
                CHECK_THAT(d.fluid_area(), WithinAbs(1.0, 1e-15));
            }
        }
    }
}

TEST_CASE("degenerate inputs: a light site hidden by heavy neighbours", "[diagram]") {
    for (const DiagramBackend backend : both_backends) {
        INFO(otfluid::to_string(backend));
        // On a line: the bisectors with both neighbours cross before the light site's cell opens
        // (x ≥ 31/60 from the left one, x ≤ 29/60 from the right one); the heavy ones meet at x = 0.5.
        const PowerDiagram line = compute({{0.2, 0.5}, {0.5, 0.5}, {0.8, 0.5}}, {0.1, 0.0, 0.1}, backend);
        CHECK(line.cells[1].area == 0.0);
        CHECK_THAT(line.cells[0].area, WithinAbs(0.5, 1e-15));
        CHECK_THAT(line.cells[2].area, WithinAbs(0.5, 1e-15));
        // In the plane: a light site inside a triangle of heavy ones.
        const PowerDiagram plane = compute({{0.2, 0.2}, {0.8, 0.2}, {0.5, 0.8}, {0.5, 0.4}}, {0.3, 0.3, 0.3, 0.0}, backend);
        CHECK(plane.cells[3].area == 0.0);
        CHECK_THAT(plane.fluid_area(), WithinAbs(1.0, 1e-15));
        for (const otfluid::SharedEdge& e : plane.edges) CHECK(e.j != 3);
    }
    check_same_diagram(compute({{0.2, 0.2}, {0.8, 0.2}, {0.5, 0.8}, {0.5, 0.4}}, {0.3, 0.3, 0.3, 0.0}, DiagramBackend::cgal),
                       compute({{0.2, 0.2}, {0.8, 0.2}, {0.5, 0.8}, {0.5, 0.4}}, {0.3, 0.3, 0.3, 0.0}, DiagramBackend::clipper),
                       Box{});
}

TEST_CASE("bad input: an otfluid::Error naming the index and the value", "[diagram]") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const std::vector<Vec2> good_sites{{0.1, 0.1}, {0.5, 0.5}, {0.9, 0.2}};
    const std::vector<double> good_weights{0.0, 0.0, 0.0};
    const DiagramBackend backend = GENERATE(DiagramBackend::cgal, DiagramBackend::clipper);
    INFO(otfluid::to_string(backend));
    SECTION("non-finite sites") {
        std::vector<Vec2> sites = good_sites;
        sites[2].y = nan;
        REQUIRE_THROWS_AS(compute(sites, good_weights, backend), otfluid::Error);
        REQUIRE_THROWS_WITH(compute(sites, good_weights, backend), Contains("site 2") && Contains("nan"));
        sites[2].y = 0.0;
        sites[1].x = -inf;
        REQUIRE_THROWS_WITH(compute(sites, good_weights, backend), Contains("site 1") && Contains("-inf"));
    }
    SECTION("non-finite weights") {
        std::vector<double> weights = good_weights;
        weights[1] = inf;
        REQUIRE_THROWS_AS(compute(good_sites, weights, backend), otfluid::Error);
        REQUIRE_THROWS_WITH(compute(good_sites, weights, backend), Contains("weight 1") && Contains("inf"));
        weights[1] = 0.0;
        weights[0] = nan;
        REQUIRE_THROWS_WITH(compute(good_sites, weights, backend), Contains("weight 0") && Contains("nan"));
    }
    SECTION("mismatched sizes") {
        REQUIRE_THROWS_AS(compute(good_sites, {0.0, 0.0}, backend), otfluid::Error);
        REQUIRE_THROWS_WITH(compute(good_sites, {0.0, 0.0}, backend), Contains("3 sites") && Contains("2 weights"));
    }
    SECTION("empty, inverted or non-finite boxes") {
        REQUIRE_THROWS_AS(compute(good_sites, good_weights, backend, std::nullopt, Box{{0, 0}, {0, 1}}), otfluid::Error);
        REQUIRE_THROWS_WITH(compute(good_sites, good_weights, backend, std::nullopt, Box{{0, 0}, {0, 1}}),
                            Contains("box") && Contains("(0, 0)–(0, 1)"));
        REQUIRE_THROWS_WITH(compute(good_sites, good_weights, backend, std::nullopt, Box{{2, 0}, {1, 1}}),
                            Contains("(2, 0)–(1, 1)"));
        REQUIRE_THROWS_WITH(compute(good_sites, good_weights, backend, std::nullopt, Box{{0, 0}, {1, nan}}),
                            Contains("box") && Contains("nan"));
        REQUIRE_THROWS_AS(compute({}, {}, backend, std::nullopt, Box{{0, 0}, {-1, 1}}), otfluid::Error);
        // Finite corners whose width overflows: no area could be computed in such a box.
        REQUIRE_THROWS_WITH(compute(good_sites, good_weights, backend, std::nullopt, Box{{-1e308, 0}, {1e308, 1}}),
                            Contains("box") && Contains("not finite"));
    }
    SECTION("non-finite air weight") {
        REQUIRE_THROWS_AS(compute(good_sites, good_weights, backend, nan), otfluid::Error);
        REQUIRE_THROWS_WITH(compute(good_sites, good_weights, backend, inf), Contains("air weight"));
    }
    SECTION("validate_diagram_input checks the same") {
        REQUIRE_NOTHROW(otfluid::validate_diagram_input(good_sites, good_weights, Box{}));
        REQUIRE_THROWS_WITH(otfluid::validate_diagram_input(good_sites, std::vector<double>{0.0, nan, 0.0}, Box{}), Contains("weight 1"));
    }
}

TEST_CASE("determinism: the diagram is bitwise identical with 1 and 2 threads", "[diagram]") {
    // Large enough for both backends to run their parallel loops (CGAL: from parallel_min_cells = 4096).
    const int saved = otfluid::thread_count();
    for (const DiagramBackend backend : both_backends) {
        const int n = backend == DiagramBackend::cgal ? 6000 : 1500;
        Random random(9);
        std::vector<Vec2> sites(n);
        std::vector<double> weights(n);
        for (int i = 0; i < n; ++i) {
            sites[static_cast<std::size_t>(i)] = {random.uniform(0.0, 1.0), random.uniform(0.0, 1.0)};
            weights[static_cast<std::size_t>(i)] = random.uniform(0.0, 1.0 / n);
        }
        for (const std::optional<double> air : {std::optional<double>{}, std::optional<double>{-0.3 / n}}) {
            INFO(otfluid::to_string(backend) << (air ? ", with air" : ", without air"));
            otfluid::set_thread_count(1);
            const std::string one = bits_of(compute(sites, weights, backend, air));
            otfluid::set_thread_count(2);
            const std::string two = bits_of(compute(sites, weights, backend, air));
            CHECK(one == two);
        }
    }
    otfluid::set_thread_count(saved);
}

TEST_CASE("keep_boundaries = false changes nothing but the boundaries", "[diagram]") {
    Random random(10);
    std::vector<Vec2> sites(300);
    std::vector<double> weights(300);
    for (std::size_t i = 0; i < sites.size(); ++i) {
        sites[i] = {random.uniform(0.0, 1.0), random.uniform(0.0, 1.0)};
        weights[i] = random.uniform(0.0, 1.0 / 300);
    }
    for (const DiagramBackend backend : both_backends) {
        DiagramDef def;
        def.backend = backend;
        def.air_weight = -0.3 / 300;
        const PowerDiagram with = otfluid::compute_power_diagram(sites, weights, def);
        def.keep_boundaries = false;
        const PowerDiagram without = otfluid::compute_power_diagram(sites, weights, def);
        for (const Cell& c : without.cells) CHECK(c.boundary.empty());
        PowerDiagram stripped = with;
        for (Cell& c : stripped.cells) c.boundary.clear();
        CHECK(bits_of(stripped) == bits_of(without));
    }
}

TEST_CASE("edge_midpoints adds the shared edges' midpoints, the same on both backends, and changes nothing else", "[diagram]") {
    const std::vector<Vec2> sites = otfluid::test::random_sites(300, 12);
    Random random(13);
    std::vector<double> weights(sites.size());
    for (double& w : weights) w = random.uniform(0.2, 0.6) / 300;
    for (const bool air : {false, true}) {
        INFO((air ? "air" : "no air"));
        std::vector<PowerDiagram> with_midpoints;
        for (const DiagramBackend backend : both_backends) {
            DiagramDef def;
            def.backend = backend;
            if (air) def.air_weight = 0.0;
            const PowerDiagram plain = otfluid::compute_power_diagram(sites, weights, def);
            CHECK(plain.edge_midpoints.empty());
            def.edge_midpoints = true;
            PowerDiagram with = otfluid::compute_power_diagram(sites, weights, def);
            REQUIRE(with.edge_midpoints.size() == with.edges.size());
            PowerDiagram stripped = with;
            stripped.edge_midpoints.clear();
            CHECK(bits_of(stripped) == bits_of(plain));
            // Each midpoint lies on its pair's power bisector, |m − y_i|² − w_i = |m − y_j|² − w_j.
            for (std::size_t k = 0; k < with.edges.size(); ++k) {
                const otfluid::SharedEdge& e = with.edges[k];
                const Vec2 m = with.edge_midpoints[k];
                const double power_i = otfluid::squared_norm(m - sites[e.i]) - weights[e.i];
                const double power_j = otfluid::squared_norm(m - sites[e.j]) - weights[e.j];
                CHECK_THAT(power_i - power_j, WithinAbs(0.0, 1e-13));
            }
            with_midpoints.push_back(std::move(with));
        }
        REQUIRE(with_midpoints[0].edges.size() == with_midpoints[1].edges.size());
        for (std::size_t k = 0; k < with_midpoints[0].edges.size(); ++k) {
            CHECK_THAT(with_midpoints[0].edge_midpoints[k].x, WithinAbs(with_midpoints[1].edge_midpoints[k].x, 1e-12));
            CHECK_THAT(with_midpoints[0].edge_midpoints[k].y, WithinAbs(with_midpoints[1].edge_midpoints[k].y, 1e-12));
        }
    }
}

TEST_CASE("disks inside the cells of a grid, where clipping leaves near-duplicate corner vertices", "[diagram]") {
    // Regression: co-circular grid sites make CGAL clip by diagonal neighbours whose bisectors pass
    // through the cell's corners, leaving edges of length ~1e-17 whose direction is noise. The test
    // "is the disk's centre inside the polygon" used to read such an edge as "outside" and emptied
    // the cell (12 of 400 cells at equal weights).
    const std::size_t k = 20;
    std::vector<otfluid::Vec2> sites;
    for (std::size_t a = 0; a < k; ++a)
        for (std::size_t b = 0; b < k; ++b) sites.push_back({(a + 0.5) / k, (b + 0.5) / k});
    const double radius = 0.4 / k;  // well inside each 1/k square
    const std::vector<double> weights(sites.size(), radius * radius);
    for (const auto backend : {otfluid::DiagramBackend::cgal, otfluid::DiagramBackend::clipper}) {
        otfluid::DiagramDef def;
        def.backend = backend;
        def.air_weight = 0.0;
        const otfluid::PowerDiagram diagram = otfluid::compute_power_diagram(sites, weights, def);
        for (std::size_t i = 0; i < sites.size(); ++i) {
            INFO("backend " << otfluid::to_string(backend) << ", cell " << i);
            CHECK_THAT(diagram.cells[i].area, Catch::Matchers::WithinRel(3.141592653589793 * radius * radius, 1e-12));
        }
    }
}
