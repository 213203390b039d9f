// otfluid-bench-diagram: one power diagram (compute_power_diagram, keep_boundaries = false) on uniform
// random sites in the unit box, CGAL against the O(N²) clipper baseline, with and without a free surface,
// and the floor under the CGAL backend: CGAL's own range insertion of the same weighted points into a bare
// Regular_triangulation_2 (cgal_insert_only), measured in the same run so that their ratio means something.
//   no air:   weights uniform in [0, ā] (ā = 1/N, the mean cell area), no air weight
//   with air: air_weight = 0, weights uniform in [0.2 ā, 0.6 ā], so every disk (area π w ∈ [0.63 ā, 1.9 ā])
//             is cut by its cell's edges and most cells have both straight edges and arcs
// Wall-clock time (UseRealTime): the per-cell loops run on every OpenMP thread.
// Run: otfluid-bench-diagram --benchmark_out=diagram.csv --benchmark_out_format=csv (docs/benchmarks.md).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <benchmark/benchmark.h>

#include <iterator>
#include <vector>

#include "otfluid/power_diagram.hpp"
#include "support.hpp"

namespace {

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
    using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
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

BENCHMARK_MAIN();
