// Diagrams updated in place (DiagramDef::update_in_place): the CGAL backend's builder keeps the last
// regular triangulation and, when only the weights change, restores regularity by flips instead of
// inserting every point again. Its diagrams must be bitwise those of a fresh build, over sequences of
// weights that are random, clustered, degenerate (cocircular lattices, collinear sites, duplicate
// weights and sites), with a free surface, that hide sites and make them visible again, and that need
// many flips; and a Newton solve must give the same weights with the update on and off. The builder is
// internal (libotfluid/core/src), the one part of the library these tests reach past the public headers.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "../libotfluid/core/src/power_diagram_builder.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/threads.hpp"
#include "support.hpp"

using otfluid::DiagramBuildCounts;
using otfluid::DiagramDef;
using otfluid::PowerDiagram;
using otfluid::Vec2;
using otfluid::detail::PowerDiagramBuilder;
using otfluid::test::Random;

namespace {

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same_bits(Vec2 a, Vec2 b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y); }

// The first difference between two diagrams, bit for bit, or "" when there is none.
std::string first_difference(const PowerDiagram& a, const PowerDiagram& b) {
    std::ostringstream out;
    if (a.cells.size() != b.cells.size()) return "cell counts differ";
    for (std::size_t i = 0; i < a.cells.size(); ++i) {
        const otfluid::Cell& x = a.cells[i];
        const otfluid::Cell& y = b.cells[i];
        bool same = same_bits(x.area, y.area) && same_bits(x.first_moment, y.first_moment) &&
                    same_bits(x.centroid, y.centroid) && same_bits(x.second_moment, y.second_moment) &&
                    same_bits(x.arc_length, y.arc_length) && same_bits(x.arc_normal, y.arc_normal) &&
                    x.boundary.size() == y.boundary.size();
        for (std::size_t k = 0; same && k < x.boundary.size(); ++k)
            same = same_bits(x.boundary[k].start, y.boundary[k].start) && x.boundary[k].neighbour == y.boundary[k].neighbour;
        if (!same) {
            out << "cell " << i << ": area " << x.area << " against " << y.area;
            return out.str();
        }
    }
    if (a.edges.size() != b.edges.size()) {
        out << a.edges.size() << " edges against " << b.edges.size();
        return out.str();
    }
    for (std::size_t k = 0; k < a.edges.size(); ++k)
        if (a.edges[k].i != b.edges[k].i || a.edges[k].j != b.edges[k].j || !same_bits(a.edges[k].length, b.edges[k].length)) {
            out << "edge " << k << ": (" << a.edges[k].i << ", " << a.edges[k].j << ") against (" << b.edges[k].i << ", "
                << b.edges[k].j << ")";
            return out.str();
        }
    if (a.edge_midpoints.size() != b.edge_midpoints.size()) return "edge midpoint counts differ";
    for (std::size_t k = 0; k < a.edge_midpoints.size(); ++k)
        if (!same_bits(a.edge_midpoints[k], b.edge_midpoints[k])) return "edge midpoint " + std::to_string(k) + " differs";
    if (!same_bits(a.box_area, b.box_area)) return "box areas differ";
    return "";
}

// Builds every weight vector of `sequence` with one builder (reset once) and each with a fresh one
// (compute_power_diagram), checks they agree bitwise, and returns how the builder made them.
DiagramBuildCounts check_sequence(const std::vector<Vec2>& sites, const std::vector<std::vector<double>>& sequence,
                                  const DiagramDef& def) {
    PowerDiagramBuilder builder;
    builder.reset(sites, def);
    PowerDiagram updated;
    for (std::size_t k = 0; k < sequence.size(); ++k) {
        builder.build(sequence[k], updated);
        const PowerDiagram fresh = otfluid::compute_power_diagram(sites, sequence[k], def);
        INFO("weights " << k << " of " << sequence.size());
        REQUIRE(first_difference(updated, fresh).empty());
    }
    const DiagramBuildCounts counts = builder.counts();
    CHECK(counts.rebuilds + counts.updates == static_cast<long>(sequence.size()));
    return counts;
}

// `weights` moved by `scale` times the mean cell area 1/n, uniformly at random and independently per site
// (harsher than a Newton step, whose change is smooth across neighbours).
std::vector<double> perturbed(std::vector<double> weights, double scale, std::uint64_t seed) {
    Random random(seed);
    for (double& w : weights) w += scale / static_cast<double>(weights.size()) * random.uniform(-1.0, 1.0);
    return weights;
}

std::vector<double> random_weights(std::size_t n, double low, double high, std::uint64_t seed) {
    Random random(seed);
    std::vector<double> weights(n);
    for (double& w : weights) w = random.uniform(low, high);
    return weights;
}

// The weights of a converged solve (equal areas summing to `volume`, a free surface below 1): no site is
// hidden, as in the solves. (Uniformly random weights of the mean cell area's size hide ~10 % of random
// sites, and a triangulation with hidden sites is never updated.)
std::vector<double> solved_weights(const std::vector<Vec2>& sites, double volume) {
    otfluid::OtDef def;
    def.free_surface = volume < 1.0;
    def.solver.tolerance = 1e-8;
    const otfluid::OtResult r = otfluid::solve_ot(sites, std::vector<double>(sites.size(), volume / static_cast<double>(sites.size())), def);
    REQUIRE(r.converged());
    return r.weights;
}

// A start and a Newton-like sequence after it: a smooth change of `amplitude` times the mean cell area (as
// a first Newton step makes), then random ones from a hundredth of it down to 1e-6 of it.
std::vector<std::vector<double>> shrinking_changes(const std::vector<Vec2>& sites, const std::vector<double>& start,
                                                   std::uint64_t seed, double amplitude = 1.0) {
    std::vector<std::vector<double>> sequence{start};
    std::vector<double> smooth = start;
    for (std::size_t i = 0; i < sites.size(); ++i)
        smooth[i] += amplitude * std::sin(5.0 * sites[i].x) * std::cos(4.0 * sites[i].y) / static_cast<double>(sites.size());
    sequence.push_back(smooth);
    for (const double scale : {1e-4, 1e-5, 1e-6, 1e-8}) sequence.push_back(perturbed(sequence.back(), scale, seed++));
    return sequence;
}

std::vector<Vec2> square_lattice(std::size_t k) {
    std::vector<Vec2> sites;
    for (std::size_t a = 0; a < k; ++a)
        for (std::size_t b = 0; b < k; ++b)
            sites.push_back({(static_cast<double>(a) + 0.5) / static_cast<double>(k), (static_cast<double>(b) + 0.5) / static_cast<double>(k)});
    return sites;
}

}  // namespace

TEST_CASE("weight updates give bitwise the diagrams of fresh builds: random and clustered sites", "[diagram][update]") {
    const std::size_t n = 2000;
    for (const bool clustered : {false, true}) {
        DYNAMIC_SECTION((clustered ? "clustered" : "uniform")) {
            const auto sites = clustered ? otfluid::test::gaussian_clusters(n, 5) : otfluid::test::random_sites(n, 4);
            DiagramDef def;
            def.edge_midpoints = true;
            const DiagramBuildCounts counts = check_sequence(sites, shrinking_changes(sites, solved_weights(sites, 1.0), 20), def);
            // The first is built fresh; small changes must be updates, with flips.
            CHECK(counts.rebuilds >= 1);
            CHECK(counts.updates >= 4);
            CHECK(counts.flips > 0);
        }
    }
}

TEST_CASE("weight updates give bitwise the diagrams of fresh builds: a free surface and an obstacle", "[diagram][update]") {
    const std::size_t n = 1500;
    const auto sites = otfluid::test::disk_sites(n, 12);
    DiagramDef def;
    def.air_weight = 0.0;
    def.keep_boundaries = true;
    def.obstacles.push_back(otfluid::Obstacle::rectangle({{0.45, 0.45}, {0.55, 0.52}}));
    const DiagramBuildCounts counts = check_sequence(sites, shrinking_changes(sites, solved_weights(sites, 0.5), 30, 0.05), def);
    CHECK(counts.updates >= 4);
}

TEST_CASE("weight updates on degenerate inputs: cocircular lattices, duplicate weights, collinear and duplicate sites", "[diagram][update]") {
    const std::size_t k = 30;
    const auto lattice = square_lattice(k);
    const std::size_t n = lattice.size();
    const DiagramDef def;
    SECTION("a square lattice: equal weights, then weights f(x) + g(y) that keep every square cocircular") {
        std::vector<std::vector<double>> sequence{std::vector<double>(n, 0.0)};
        for (const double amplitude : {1e-4, 3e-4, -2e-4, 0.0}) {
            std::vector<double> w(n);
            for (std::size_t i = 0; i < n; ++i)
                w[i] = amplitude * (std::sin(9.0 * lattice[i].x) + std::cos(7.0 * lattice[i].y));
            sequence.push_back(w);
        }
        // Then off the degeneracy and back onto it.
        sequence.push_back(perturbed(sequence.back(), 1e-3, 41));
        sequence.push_back(std::vector<double>(n, 0.0));
        const DiagramBuildCounts counts = check_sequence(lattice, sequence, def);
        CHECK(counts.updates >= 4);
    }
    SECTION("a jittered grid whose weights take three values, drawn again each time") {
        const auto sites = otfluid::test::jittered_grid(k, 3);
        std::vector<std::vector<double>> sequence;
        for (std::uint64_t seed : {1, 2, 3, 4}) {
            Random random(seed);
            std::vector<double> w(n);
            for (double& x : w) x = 0.01 * static_cast<double>(static_cast<int>(random.uniform(0.0, 3.0))) / static_cast<double>(n);
            sequence.push_back(w);
        }
        CHECK(check_sequence(sites, sequence, def).updates >= 2);
    }
    SECTION("collinear sites: dimension 1, always a fresh build") {
        std::vector<Vec2> line;
        for (int i = 0; i < 50; ++i) line.push_back({0.1 + 0.015 * i, 0.2 + 0.01 * i});
        const DiagramBuildCounts counts = check_sequence(line, shrinking_changes(line, random_weights(50, 0.0, 1e-3, 5), 50), def);
        CHECK(counts.updates == 0);
    }
    SECTION("a duplicated site: one of the two has no vertex, always a fresh build") {
        auto sites = otfluid::test::random_sites(300, 6);
        sites[17] = sites[200];
        const DiagramBuildCounts counts = check_sequence(sites, shrinking_changes(sites, random_weights(300, 0.0, 1.0 / 300, 7), 60), def);
        CHECK(counts.updates == 0);
    }
}

TEST_CASE("weight updates: sites hidden by a change and visible again after the next", "[diagram][update]") {
    const std::size_t n = 1000;
    const double mean_area = 1.0 / static_cast<double>(n);
    const auto sites = otfluid::test::random_sites(n, 9);
    const auto base = solved_weights(sites, 1.0);
    auto hiding = base;
    for (std::size_t i = 0; i < n; i += 97) hiding[i] -= 20.0 * mean_area;
    // Back, then slightly off: the triangulation with hidden sites is not reused, the one after it is.
    const std::vector<std::vector<double>> sequence{base, hiding, base, perturbed(base, 1e-3, 11), hiding, hiding, base};
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            DiagramDef def;
            if (air) def.air_weight = -mean_area;
            const DiagramBuildCounts counts = check_sequence(sites, sequence, def);
            const PowerDiagram hidden = otfluid::compute_power_diagram(sites, hiding, def);
            int empty = 0;
            for (const auto& cell : hidden.cells) empty += cell.empty() ? 1 : 0;
            CHECK(empty >= 5);   // the change does hide sites
            CHECK(counts.fallbacks >= 2);
            CHECK(counts.updates >= 1);
        }
    }
}

TEST_CASE("weight updates: large changes, many flips, and the same result on 1 and 2 threads", "[diagram][update]") {
    const std::size_t n = 2000;
    const auto sites = otfluid::test::random_sites(n, 14);
    // Smooth changes of 3, 10 and 30 times the mean cell area: many flips, then sites hidden.
    std::vector<std::vector<double>> sequence{solved_weights(sites, 1.0)};
    for (const double amplitude : {3.0, 10.0, 30.0}) {
        std::vector<double> w = sequence.front();
        for (std::size_t i = 0; i < n; ++i) w[i] += amplitude * std::sin(6.0 * sites[i].x + 1.0) * std::sin(5.0 * sites[i].y) / static_cast<double>(n);
        sequence.push_back(w);
    }
    const int saved = otfluid::thread_count();
    std::vector<PowerDiagram> by_threads;
    DiagramBuildCounts counts[2];
    for (const int threads : {1, 2}) {
        otfluid::set_thread_count(threads);
        counts[threads - 1] = check_sequence(sites, sequence, DiagramDef{});
        PowerDiagramBuilder builder;
        builder.reset(sites, DiagramDef{});
        by_threads.emplace_back();
        for (const auto& w : sequence) builder.build(w, by_threads.back());
    }
    otfluid::set_thread_count(saved);
    CHECK(first_difference(by_threads[0], by_threads[1]).empty());
    CHECK(counts[0].flips == counts[1].flips);
    CHECK(counts[0].flips + counts[0].fallbacks * n > static_cast<long>(n) / 20);  // many flips, or more than an update is worth
}

TEST_CASE("weight updates: a reset to the same or moved sites keeps the triangulation, other sites do not", "[diagram][update]") {
    const std::size_t n = 500;
    const auto sites = otfluid::test::random_sites(n, 21);
    const auto weights = solved_weights(sites, 1.0);
    PowerDiagramBuilder builder;
    PowerDiagram out;
    builder.reset(sites, DiagramDef{});
    builder.build(weights, out);
    const std::vector<Vec2> copy = sites;   // the same values in other memory
    builder.reset(copy, DiagramDef{});
    builder.build(perturbed(weights, 1e-3, 23), out);
    CHECK(builder.counts().rebuilds == 1);
    CHECK(builder.counts().updates == 1);
    auto moved = sites;
    moved[3].x += 1e-9;
    builder.reset(moved, DiagramDef{});   // followed, as a time step
    builder.build(weights, out);
    CHECK(builder.counts().rebuilds == 1);
    CHECK(builder.counts().updates == 2);
    CHECK(first_difference(out, otfluid::compute_power_diagram(moved, weights, DiagramDef{})).empty());
    moved.pop_back();                     // one site fewer: inserted afresh
    builder.reset(moved, DiagramDef{});
    builder.build(std::vector<double>(weights.begin(), weights.end() - 1), out);
    CHECK(builder.counts().rebuilds == 2);
    DiagramDef off;
    off.update_in_place = false;
    builder.reset(moved, off);
    builder.build(perturbed(std::vector<double>(weights.begin(), weights.end() - 1), 1e-3, 24), out);
    CHECK(builder.counts().rebuilds == 3);
    CHECK(builder.counts().updates == 2);
}

TEST_CASE("moved sites: the last triangulation follows its sites, taking out and putting back where they fold it", "[diagram][update]") {
    // Time steps: every site moves, then the weights change twice; each diagram bitwise a fresh one. Small
    // moves are followed (updates, a few sites taken out and inserted again); a large one gives up.
    const std::size_t k = 40;
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            auto sites = otfluid::test::jittered_grid(k, 51);
            const std::size_t n = sites.size();
            DiagramDef def;
            if (air) def.air_weight = -0.2 / static_cast<double>(n);
            PowerDiagramBuilder builder;
            PowerDiagram updated;
            std::vector<double> weights(n, 0.0);
            Random random(52);
            long followed = 0;
            for (int step = 0; step < 8; ++step) {
                const double move = (step == 5 ? 0.5 : 0.05) / static_cast<double>(k);   // step 5: far
                for (Vec2& p : sites) p = p + Vec2{move * random.uniform(-1.0, 1.0), move * random.uniform(-1.0, 1.0)};
                for (std::size_t i = 0; i < n; ++i) weights[i] = 0.05 * std::sin(3.0 * sites[i].x + step) / static_cast<double>(n);
                const long before = builder.counts().updates;
                builder.reset(sites, def);
                builder.build(weights, updated);
                followed += builder.counts().updates - before;
                INFO("step " << step);
                REQUIRE(first_difference(updated, otfluid::compute_power_diagram(sites, weights, def)).empty());
                for (double& w : weights) w *= 1.1;   // the next Newton iterate
                builder.build(weights, updated);
                REQUIRE(first_difference(updated, otfluid::compute_power_diagram(sites, weights, def)).empty());
            }
            CHECK(followed >= 5);
            CHECK(builder.counts().reinserted > 0);
            // A site moved next to another, lighter: its faces turn over, it is taken out, and put back
            // hidden; the diagrams after that must not start from a triangulation with a hidden site.
            sites[0] = sites[1] + Vec2{1e-7, 0.0};
            weights[0] = weights[1] - 1e-3 / static_cast<double>(n);
            builder.reset(sites, def);
            builder.build(weights, updated);
            REQUIRE(first_difference(updated, otfluid::compute_power_diagram(sites, weights, def)).empty());
            CHECK(updated.cells[0].empty());
            weights[0] = weights[1] + 1e-3 / static_cast<double>(n);   // and visible again
            builder.build(weights, updated);
            CHECK_FALSE(updated.cells[0].empty());
            REQUIRE(first_difference(updated, otfluid::compute_power_diagram(sites, weights, def)).empty());
        }
    }
}

TEST_CASE("Newton solves give bitwise the same weights and diagrams with the update on and off", "[ot][newton][update]") {
    const std::size_t n = 2000;
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const auto sites = air ? otfluid::test::disk_sites(n, 31) : otfluid::test::random_sites(n, 31);
            const std::vector<double> targets(n, (air ? 0.45 : 1.0) / static_cast<double>(n));
            otfluid::OtDef def;
            def.free_surface = air;
            def.solver.tolerance = 1e-10;
            otfluid::OtSolver on, off;
            otfluid::OtDef def_off = def;
            def_off.update_diagrams = false;
            const otfluid::OtResult a = on.solve(sites, targets, def);
            const otfluid::OtResult b = off.solve(sites, targets, def_off);
            REQUIRE(a.converged());
            CHECK(a.evaluations == b.evaluations);
            CHECK(std::memcmp(a.weights.data(), b.weights.data(), n * sizeof(double)) == 0);
            CHECK(first_difference(a.diagram, b.diagram).empty());
            CHECK(on.diagram_counts().updates >= 3);
            CHECK(off.diagram_counts().updates == 0);
            CHECK(off.diagram_counts().rebuilds == b.evaluations);
        }
    }
}
