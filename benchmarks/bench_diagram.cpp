// otfluid-bench-diagram: one power diagram (compute_power_diagram, keep_boundaries = false) on uniform
// random sites in the unit box, CGAL against the O(N²) clipper baseline, with and without a free surface,
// and the floor under the CGAL backend: CGAL's own range insertion of the same weighted points into a bare
// Regular_triangulation_2 (cgal_insert_only), measured in the same run so that their ratio means something.
//   no air:   weights uniform in [0, ā] (ā = 1/N, the mean cell area), no air weight
//   with air: air_weight = 0, weights uniform in [0.2 ā, 0.6 ā], so every disk (area π w ∈ [0.63 ā, 1.9 ā])
//             is cut by its cell's edges and most cells have both straight edges and arcs
// The update cases (cgal_update_*): a diagram of the same sites made from the last one's triangulation by
// flips (DiagramDef::update_in_place), going back and forth between two consecutive iterates of a Newton
// cold solve (uniform sites without air, the blob of docs/benchmarks.md with it):
//   first: the start and the first accepted iterate (a first Newton step keeps 94-98 % of the edges)
//   late:  the last two iterates (the last steps keep 99.6-100 %)
// so that every diagram is an update, each timed against a bare insertion of the same points in the same
// iteration: update_over_insert is the triangulation's update (flips included) over that insertion (issue
// 18's goal: ≤ 0.5 in late steps). cgal_rebuild_* is the same with the update off, a fresh insertion each
// time; iterate pairs that hide a site are rebuilt anyway (fallbacks counts them).
// Wall-clock time (UseRealTime): the per-cell loops run on every OpenMP thread.
// Run: otfluid-bench-diagram --benchmark_out=diagram.csv --benchmark_out_format=csv (docs/benchmarks.md).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <iterator>
#include <map>
#include <utility>
#include <vector>

#include "../libotfluid/core/src/power_diagram_builder.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"
#include "support.hpp"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

struct Input {
    std::vector<otfluid::Vec2> sites;
    std::vector<double> weights;
};

Input make_input(std::size_t n, bool air) {
    Input in;
    in.sites = otfluid::test::random_sites(n, 20240601);
    otfluid::test::Random random(77);
    const double mean_area = 1.0 / static_cast<double>(n);
    in.weights.resize(n);
    for (double& w : in.weights) w = air ? random.uniform(0.2, 0.6) * mean_area : random.uniform(0.0, 1.0) * mean_area;
    return in;
}

void bench_diagram(benchmark::State& state, otfluid::DiagramBackend backend, bool air) {
    const auto n = static_cast<std::size_t>(state.range(0));
    const Input in = make_input(n, air);
    otfluid::DiagramDef def;
    def.backend = backend;
    def.keep_boundaries = false;
    if (air) def.air_weight = 0.0;
    std::size_t edges = 0;
    for (auto _ : state) {
        otfluid::PowerDiagram d = otfluid::compute_power_diagram(in.sites, in.weights, def);
        edges = d.edges.size();
        benchmark::DoNotOptimize(d.cells.data());
        benchmark::ClobberMemory();
    }
    state.counters["N"] = static_cast<double>(n);
    state.counters["edges"] = static_cast<double>(edges);
    state.counters["sites_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

// The bare insertion: the points built once outside the loop, then CGAL's range insert (which sorts them
// spatially and inserts them with hints) into an empty triangulation with no vertex or face info. The
// triangulation, not the air, is what it measures: the air weights only make the same points as cgal_air.
void bench_insert_only(benchmark::State& state, bool air) {
    using WeightedPoint = Kernel::Weighted_point_2;
    const auto n = static_cast<std::size_t>(state.range(0));
    const Input in = make_input(n, air);
    std::vector<WeightedPoint> points;
    points.reserve(n);
    for (std::size_t i = 0; i < n; ++i) points.emplace_back(Kernel::Point_2(in.sites[i].x, in.sites[i].y), in.weights[i]);
    std::size_t edges = 0;
    {
        CGAL::Regular_triangulation_2<Kernel> triangulation(points.begin(), points.end());
        edges = static_cast<std::size_t>(std::distance(triangulation.finite_edges_begin(), triangulation.finite_edges_end()));
    }
    for (auto _ : state) {
        CGAL::Regular_triangulation_2<Kernel> triangulation;
        triangulation.insert(points.begin(), points.end());
        benchmark::DoNotOptimize(triangulation.number_of_vertices());
    }
    // The same counters as the diagrams (the CSV reporter needs one set): here the triangulation's edges.
    state.counters["N"] = static_cast<double>(n);
    state.counters["edges"] = static_cast<double>(edges);
    state.counters["sites_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

double elapsed_ms(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The accepted iterates of a Newton cold solve to 1e-6 of the uniform problem (no air) or the blob (air) of
// docs/benchmarks.md: a solve stopped after k diagrams returns its last accepted iterate, so k = 1, 2, …
// lists them all, the start first. Computed once per problem (the solves cost seconds at 10⁵).
struct Iterates {
    std::vector<otfluid::Vec2> sites;
    std::vector<std::vector<double>> weights;
};

const Iterates& newton_iterates(std::size_t n, bool air) {
    static std::map<std::pair<std::size_t, bool>, Iterates> cache;
    Iterates& it = cache[{n, air}];
    if (!it.weights.empty()) return it;
    it.sites = air ? otfluid::test::disk_sites(n, 1000 + n) : otfluid::test::random_sites(n, 20240601);
    otfluid::OtDef def;
    def.free_surface = air;
    def.solver.tolerance = 1e-6;
    const std::vector<double> targets(n, (air ? 0.5 : 1.0) / static_cast<double>(n));
    otfluid::OtSolver solver;
    const int evaluations = solver.solve(it.sites, targets, def).evaluations;
    for (int k = 1; k <= evaluations; ++k) {
        def.solver.max_evaluations = k;
        std::vector<double> w = solver.solve(it.sites, targets, def).weights;
        if (it.weights.empty() || w != it.weights.back()) it.weights.push_back(std::move(w));
    }
    return it;
}

// Back and forth between Newton iterates `step` and `step` + 1 (step < 0: counted from the last).
void bench_update(benchmark::State& state, bool air, int step, bool update) {
    const auto n = static_cast<std::size_t>(state.range(0));
    const Iterates& it = newton_iterates(n, air);
    const std::size_t first = step >= 0 ? static_cast<std::size_t>(step) : it.weights.size() - 1 + static_cast<std::size_t>(step);
    const std::vector<double>* weights[2] = {&it.weights.at(first), &it.weights.at(first + 1)};
    std::vector<Kernel::Weighted_point_2> points[2];
    for (int side = 0; side < 2; ++side)
        for (std::size_t i = 0; i < n; ++i)
            points[side].emplace_back(Kernel::Point_2(it.sites[i].x, it.sites[i].y), (*weights[side])[i]);
    otfluid::DiagramDef def;
    def.keep_boundaries = false;
    def.update_in_place = update;
    if (air) def.air_weight = 0.0;
    otfluid::detail::PowerDiagramBuilder builder;
    builder.reset(it.sites, def);
    otfluid::PowerDiagram d;
    builder.build(*weights[0], d);
    const otfluid::DiagramBuildCounts before = builder.counts();
    double insert_ms = 0.0, triangulation_ms = 0.0;
    int side = 0;
    for (auto _ : state) {
        side = 1 - side;
        const double already = builder.counts().triangulation_ms;
        const auto start = std::chrono::steady_clock::now();
        builder.build(*weights[side], d);
        state.SetIterationTime(elapsed_ms(start) / 1000.0);
        triangulation_ms += builder.counts().triangulation_ms - already;
        benchmark::DoNotOptimize(d.cells.data());
        const auto insertion = std::chrono::steady_clock::now();
        CGAL::Regular_triangulation_2<Kernel> bare;
        bare.insert(points[side].begin(), points[side].end());
        benchmark::DoNotOptimize(bare.number_of_vertices());
        insert_ms += elapsed_ms(insertion);
    }
    const otfluid::DiagramBuildCounts after = builder.counts();
    const auto iterations = static_cast<double>(state.iterations());
    const long updates = after.updates - before.updates;
    state.counters["N"] = static_cast<double>(n);
    state.counters["edges"] = static_cast<double>(d.edges.size());
    state.counters["sites_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["step"] = static_cast<double>(first);
    state.counters["triangulation_ms"] = triangulation_ms / iterations;
    state.counters["insert_ms"] = insert_ms / iterations;
    state.counters["update_over_insert"] = triangulation_ms / insert_ms;
    state.counters["updates"] = static_cast<double>(updates) / iterations;
    state.counters["fallbacks"] = static_cast<double>(after.fallbacks - before.fallbacks) / iterations;
    state.counters["flips_per_update"] = updates > 0 ? static_cast<double>(after.flips - before.flips) / static_cast<double>(updates) : 0.0;
}

void clipper_sizes(benchmark::internal::Benchmark* b) {
    for (int n : {100, 300, 1000, 2000}) b->Arg(n);
}
void cgal_sizes(benchmark::internal::Benchmark* b) {
    for (int n : {100, 300, 1000, 2000, 10000, 100000, 1000000}) b->Arg(n);
}

}  // namespace

BENCHMARK_CAPTURE(bench_diagram, cgal_no_air, otfluid::DiagramBackend::cgal, false)
    ->Apply(cgal_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_diagram, clipper_no_air, otfluid::DiagramBackend::clipper, false)
    ->Apply(clipper_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_diagram, cgal_air, otfluid::DiagramBackend::cgal, true)
    ->Apply(cgal_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_diagram, clipper_air, otfluid::DiagramBackend::clipper, true)
    ->Apply(clipper_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(bench_insert_only, cgal_insert_only_no_air, false)
    ->Apply(cgal_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_insert_only, cgal_insert_only_air, true)
    ->Apply(cgal_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);

void update_sizes(benchmark::internal::Benchmark* b) {
    for (int n : {10000, 100000}) b->Arg(n);
}
BENCHMARK_CAPTURE(bench_update, cgal_update_first_no_air, false, 0, true)->Apply(update_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_update, cgal_update_late_no_air, false, -1, true)->Apply(update_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_update, cgal_rebuild_late_no_air, false, -1, false)->Apply(update_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_update, cgal_update_first_air, true, 0, true)->Apply(update_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_update, cgal_update_late_air, true, -1, true)->Apply(update_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bench_update, cgal_rebuild_late_air, true, -1, false)->Apply(update_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
