// The OT solvers: the dual and its derivatives against finite differences, convergence of both
// methods with and without a free surface, agreement between backends and between methods, hard
// starts, warm starts and the observed order of Newton's convergence.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "otfluid/error.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/threads.hpp"
#include "area_jacobian_check.hpp"
#include "support.hpp"

using namespace otfluid;
using otfluid::test::clustered_sites;
using otfluid::test::random_sites;

namespace {

std::vector<double> uniform_targets(std::size_t n, double total) { return std::vector<double>(n, total / static_cast<double>(n)); }

// Two families of sites, target areas in ratio 1:4, summing to `total`.
std::vector<double> two_family_targets(std::size_t n, double total) {
    std::vector<double> t(n);
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += t[i] = (i % 2 == 0) ? 1.0 : 4.0;
    for (double& x : t) x *= total / sum;
    return t;
}

OtDef make_def(OtMethod method, bool air, double tolerance, DiagramBackend backend = DiagramBackend::cgal) {
    OtDef def;
    def.solver.method = method;
    def.free_surface = air;
    def.solver.tolerance = tolerance;
    def.solver.backend = backend;
    def.solver.max_evaluations = method == OtMethod::lbfgs ? 20000 : 200;
    return def;
}

bool all_finite(const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
    return d;
}

// Random sites and weights that are no solution, with their diagram: with air, radii around the cell size,
// so that some disks are cut by neighbours, some by the box and some are whole.
struct RandomDiagram {
    std::vector<Vec2> sites;
    std::vector<double> weights;
    DiagramDef def;
    PowerDiagram diagram;
};
RandomDiagram random_diagram(std::size_t n, std::uint64_t seed, bool air) {
    RandomDiagram r;
    r.sites = random_sites(n, seed);
    test::Random random(seed + 1);
    r.weights.resize(n);
    for (double& w : r.weights) w = random.uniform(air ? 0.15 : 0.0, air ? 0.5 : 1.0) / static_cast<double>(n);
    if (air) r.def.air_weight = 0.0;
    r.def.edge_midpoints = true;   // what area_change_of_moves needs
    r.diagram = compute_power_diagram(r.sites, r.weights, r.def);
    return r;
}

}  // namespace

TEST_CASE("the dual's gradient matches central finite differences", "[ot][dual]") {
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 60;
            const auto sites = random_sites(n, 11);
            const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
            test::Random random(12);
            std::vector<double> weights(n);
            // Non-optimal weights: spread up to the mean cell area; with air, disks cut by neighbours.
            for (double& w : weights) w = random.uniform(air ? 0.2 : 0.0, 1.0) / static_cast<double>(n);
            const OtDef def = make_def(OtMethod::newton, air, 1e-6);
            const DualEvaluation at = evaluate_dual(sites, targets, weights, def);
            double largest = 0.0;
            for (double g : at.gradient) largest = std::max(largest, std::abs(g));
            const double h = 1e-6 / static_cast<double>(n);
            for (std::size_t i = 0; i < n; i += 7) {
                auto shifted = weights;
                shifted[i] = weights[i] + h;
                const double up = evaluate_dual(sites, targets, shifted, def).value;
                shifted[i] = weights[i] - h;
                const double down = evaluate_dual(sites, targets, shifted, def).value;
                const double finite_difference = (up - down) / (2.0 * h);
                CHECK_THAT(finite_difference, Catch::Matchers::WithinAbs(at.gradient[i], 1e-6 * largest));
            }
        }
    }
}

TEST_CASE("the dual is concave: it lies below its tangent planes", "[ot][dual]") {
    for (const bool air : {false, true}) {
        const std::size_t n = 80;
        const auto sites = random_sites(n, 21);
        const auto targets = uniform_targets(n, air ? 0.6 : 1.0);
        const OtDef def = make_def(OtMethod::newton, air, 1e-6);
        test::Random random(22);
        for (int pair = 0; pair < 20; ++pair) {
            std::vector<double> a(n), b(n);
            for (std::size_t i = 0; i < n; ++i) {
                a[i] = random.uniform(-1.0, 2.0) / static_cast<double>(n);
                b[i] = random.uniform(-1.0, 2.0) / static_cast<double>(n);
            }
            const DualEvaluation ga = evaluate_dual(sites, targets, a, def);
            const double gb = evaluate_dual(sites, targets, b, def).value;
            double tangent = ga.value;
            for (std::size_t i = 0; i < n; ++i) tangent += ga.gradient[i] * (b[i] - a[i]);
            CHECK(gb <= tangent + 1e-15);
        }
    }
}

TEST_CASE("the area Jacobian matches finite differences of the areas", "[ot][newton]") {
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 50;
            const RandomDiagram input = random_diagram(n, 31, air);
            const auto& [sites, weights, d, diagram] = input;
            // The cases the issue names are present: cells on the box, disks cut by neighbours.
            std::size_t touching_box = 0, arc_and_neighbours = 0;
            for (const Cell& c : diagram.cells) {
                const bool on_box = std::any_of(c.boundary.begin(), c.boundary.end(),
                                                [](const CellVertex& v) { return v.neighbour == box_edge; });
                const bool has_neighbour = std::any_of(c.boundary.begin(), c.boundary.end(),
                                                       [](const CellVertex& v) { return v.neighbour >= 0; });
                touching_box += on_box;
                arc_and_neighbours += c.arc_length > 0.0 && has_neighbour;
            }
            CHECK(touching_box > 0);
            if (air) CHECK(arc_and_neighbours > 0);
            test::check_area_jacobian_by_differences(diagram, sites, weights, air, d, 3);
        }
    }
}

TEST_CASE("the area change of site moves matches finite differences of the areas", "[ot][predictor]") {
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 50;
            const RandomDiagram input = random_diagram(n, 41, air);
            const auto& [sites, weights, d, diagram] = input;
            test::Random random(43);
            std::size_t arcs = 0;
            for (const Cell& c : diagram.cells) arcs += c.arc_length > 0.0;
            if (air) CHECK(arcs > n / 2);
            // One site moved at a time, along x and along y (a column of ∂|C|/∂y), then all sites at once.
            std::vector<std::vector<Vec2>> directions;
            for (std::size_t j = 0; j < n; j += 3)
                for (const Vec2 axis : {Vec2{1.0, 0.0}, Vec2{0.0, 1.0}}) {
                    std::vector<Vec2> moves(n);
                    moves[j] = axis;
                    directions.push_back(moves);
                }
            std::vector<Vec2> all(n);
            for (Vec2& m : all) m = {random.uniform(-1.0, 1.0), random.uniform(-1.0, 1.0)};
            directions.push_back(all);
            for (const std::vector<Vec2>& moves : directions) {
                PowerDiagram without_midpoints = diagram;
                without_midpoints.edge_midpoints.clear();
                CHECK_THROWS_WITH(area_change_of_moves(without_midpoints, sites, moves), Catch::Matchers::Contains("edge midpoints"));
                double total = 0.0;
                for (const double change : test::check_area_change_by_differences(diagram, sites, weights, d, moves))
                    total += change;
                // Without air the cells tile the box whatever the sites do: the changes sum to zero.
                if (!air) CHECK_THAT(total, Catch::Matchers::WithinAbs(0.0, 1e-12));
            }
        }
    }
}

TEST_CASE("the weight predictor's area error is second order in the move, the previous weights' first order",
          "[ot][predictor]") {
    for (const bool air : {false, true}) {
        DYNAMIC_SECTION((air ? "with air" : "without air")) {
            const std::size_t n = 400;
            const auto sites = test::jittered_grid(20, 51);
            const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
            OtDef def = make_def(OtMethod::newton, air, 1e-12);
            def.edge_midpoints = true;   // what the predictor reads from the solve
            OtSolver solver;
            const OtResult solved = solver.solve(sites, targets, def);
            REQUIRE(solved.converged());
            // A smooth shear and squeeze, up to a twentieth of a cell size at scale 1: what a fluid does in a step.
            std::vector<Vec2> field(n);
            const double cell = std::sqrt(1.0 / static_cast<double>(n));
            for (std::size_t i = 0; i < n; ++i)
                field[i] = 0.05 * cell * Vec2{std::sin(3.0 * sites[i].y), std::cos(2.0 * sites[i].x) * sites[i].y};
            DiagramDef d;
            if (air) d.air_weight = 0.0;
            const auto errors_at = [&](double scale) {
                std::vector<Vec2> moved = sites, moves(n);
                for (std::size_t i = 0; i < n; ++i) {
                    moves[i] = scale * field[i];
                    moved[i] += moves[i];
                }
                const WeightPrediction p = solver.predict_weights(solved, sites, moves, targets, def);
                REQUIRE(p.solved);
                const double predicted = max_relative_area_error(compute_power_diagram(moved, p.weights, d), targets, air);
                const double previous = max_relative_area_error(compute_power_diagram(moved, solved.weights, d), targets, air);
                return std::pair{predicted, previous};
            };
            const auto [predicted_1, previous_1] = errors_at(1.0);
            const auto [predicted_2, previous_2] = errors_at(0.5);
            const auto [predicted_4, previous_4] = errors_at(0.25);
            INFO("predicted " << predicted_1 << " " << predicted_2 << " " << predicted_4 << "; previous " << previous_1
                              << " " << previous_2 << " " << previous_4);
            // Halving the move quarters the predicted error and halves the previous weights' error.
            CHECK(predicted_1 / predicted_2 > 3.0);
            CHECK(predicted_2 / predicted_4 > 3.0);
            CHECK(previous_1 / previous_2 > 1.7);
            CHECK(previous_1 / previous_2 < 2.3);
            CHECK(predicted_1 < 0.25 * previous_1);
        }
    }
}

TEST_CASE("L-BFGS converges to 1e-6 on random sites, with and without air, both backends", "[ot][lbfgs]") {
    for (const std::size_t n : {100, 1000, 5000}) {
        for (const bool air : {false, true}) {
            for (const DiagramBackend backend : {DiagramBackend::cgal, DiagramBackend::clipper}) {
                if (backend == DiagramBackend::clipper && n > 1000) continue;
                DYNAMIC_SECTION("N=" << n << (air ? " air " : " no air ") << to_string(backend)) {
                    const auto sites = random_sites(n, 100 + n);
                    const auto targets = uniform_targets(n, air ? 0.55 : 1.0);
                    const OtResult r = solve_ot(sites, targets, make_def(OtMethod::lbfgs, air, 1e-6, backend));
                    INFO(r.reason << " after " << r.evaluations << " evaluations");
                    REQUIRE(r.converged());
                    CHECK(r.max_relative_area_error <= 1e-6);
                    CHECK(max_relative_area_error(r.diagram, targets, air) <= 1e-6);
                    // The result is in the documented gauge.
                    if (!air) {
                        double mean = 0.0;
                        for (double w : r.weights) mean += w;
                        CHECK_THAT(mean / static_cast<double>(n), Catch::Matchers::WithinAbs(0.0, 1e-12 / static_cast<double>(n)));
                    }
                }
            }
        }
    }
}

TEST_CASE("weights found with one backend meet the tolerance when evaluated with the other", "[ot][lbfgs]") {
    const std::size_t n = 400;
    for (const bool air : {false, true}) {
        const auto sites = random_sites(n, 41);
        const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
        for (const auto& [solve_with, check_with] :
             {std::pair{DiagramBackend::cgal, DiagramBackend::clipper}, std::pair{DiagramBackend::clipper, DiagramBackend::cgal}}) {
            const OtResult r = solve_ot(sites, targets, make_def(OtMethod::lbfgs, air, 1e-6, solve_with));
            REQUIRE(r.converged());
            DiagramDef d;
            d.backend = check_with;
            if (air) d.air_weight = 0.0;
            const PowerDiagram other = compute_power_diagram(sites, r.weights, d);
            CHECK(max_relative_area_error(other, targets, air) <= 1e-6);
        }
    }
}

TEST_CASE("non-uniform targets in ratio 1:4, on random sites and on a grid", "[ot][lbfgs][newton]") {
    const std::size_t k = 20;
    std::vector<Vec2> grid_sites;
    for (std::size_t a = 0; a < k; ++a)
        for (std::size_t b = 0; b < k; ++b) grid_sites.push_back({(a + 0.5) / k, (b + 0.5) / k});
    const std::vector<Vec2> random = random_sites(k * k, 51);
    const std::vector<Vec2>& grid = grid_sites;
    for (const std::vector<Vec2>* sites : {&grid, &random}) {
        for (const bool air : {false, true}) {
            const auto targets = two_family_targets(sites->size(), air ? 0.5 : 1.0);
            for (const OtMethod method : {OtMethod::lbfgs, OtMethod::newton}) {
                const double tolerance = method == OtMethod::newton ? 1e-10 : 1e-6;
                const OtResult r = solve_ot(*sites, targets, make_def(method, air, tolerance));
                INFO(to_string(method) << (air ? " air" : " no air") << ": " << r.reason);
                REQUIRE(r.converged());
                CHECK(max_relative_area_error(r.diagram, targets, air) <= tolerance);
            }
        }
    }
}

TEST_CASE("hard starts end in convergence or an honest status, never NaN", "[ot][lbfgs][newton]") {
    const std::size_t n = 500;
    const auto clustered = clustered_sites(n, 61);
    const auto sites = random_sites(n, 62);
    // Many empty cells: half the weights far below their neighbours'.
    std::vector<double> hostile(n, 0.0);
    for (std::size_t i = 0; i < n; i += 2) hostile[i] = -20.0 / static_cast<double>(n);
    for (const OtMethod method : {OtMethod::lbfgs, OtMethod::newton}) {
        for (const bool air : {false, true}) {
            const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
            for (const bool hostile_start : {false, true}) {
                const auto& s = hostile_start ? sites : clustered;
                OtDef def = make_def(method, air, 1e-6);
                def.solver.max_evaluations = method == OtMethod::lbfgs ? 3000 : 100;
                const OtResult r = hostile_start ? solve_ot(s, targets, def, hostile) : solve_ot(s, targets, def);
                INFO(to_string(method) << (air ? " air" : " no air") << (hostile_start ? " empty cells" : " clustered")
                                       << ": " << to_string(r.status) << " " << r.reason);
                CHECK(all_finite(r.weights));
                CHECK(std::isfinite(r.max_relative_area_error));
                if (r.converged()) {
                    CHECK(max_relative_area_error(r.diagram, targets, air) <= 1e-6);
                } else {
                    CHECK_FALSE(r.reason.empty());
                }
                if (hostile_start && method == OtMethod::newton) {
                    CHECK(r.start_had_empty_cells);
                    CHECK(r.converged());
                }
            }
        }
    }
}

TEST_CASE("a warm start after a small move costs fewer evaluations than a cold start", "[ot][lbfgs][newton]") {
    // Well-spread sites, as in a simulation, each moved by 1% of the spacing. The issue hoped for a
    // third of the cold-start evaluations; L-BFGS converges linearly, so its cost follows
    // log(start error / tolerance) and a warm start saves 30-50% (docs/validation.md).
    const std::size_t k = 32;
    for (const OtMethod method : {OtMethod::lbfgs, OtMethod::newton}) {
        for (const bool air : {false, true}) {
            auto sites = test::jittered_grid(k, 70);
            const std::size_t n = sites.size();
            const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
            const OtDef def = make_def(method, air, 1e-6);
            const OtResult cold = solve_ot(sites, targets, def);
            REQUIRE(cold.converged());
            test::Random random(72);
            const double step = 0.01 / static_cast<double>(k);
            for (Vec2& p : sites)
                p = {std::clamp(p.x + random.uniform(-step, step), 0.0, 1.0), std::clamp(p.y + random.uniform(-step, step), 0.0, 1.0)};
            const OtResult recold = solve_ot(sites, targets, def);
            const OtResult warm = solve_ot(sites, targets, def, cold.weights);
            INFO(to_string(method) << (air ? " air" : " no air") << ": cold " << recold.evaluations << ", warm " << warm.evaluations);
            REQUIRE(warm.converged());
            CHECK(warm.evaluations < recold.evaluations);
            CHECK(warm.error_history.front() < 0.1 * recold.error_history.front());
        }
    }
}

TEST_CASE("a solve started from its own result returns it and its diagram bit for bit", "[ot][lbfgs][newton]") {
    // What resuming a run from a state dump relies on: the diagram of a result is built at exactly the
    // reported weights (no gauge shift after it), so a second solve from those weights sees the same
    // diagram, meets the tolerance at its first evaluation and changes nothing. Weights with a large
    // common offset are shifted to mean 0 first (without air), and then stay put.
    for (const OtMethod method : {OtMethod::newton, OtMethod::lbfgs}) {
        for (const bool air : {false, true}) {
            INFO(to_string(method) << (air ? " air" : " no air"));
            const auto sites = random_sites(300, 17);
            const auto targets = uniform_targets(sites.size(), air ? 0.4 : 1.0);
            const OtDef def = make_def(method, air, method == OtMethod::newton ? 1e-9 : 1e-7);
            std::vector<double> offset_start = cold_start_weights(targets, air);
            if (!air)
                for (double& w : offset_start) w += 0.37;
            const OtResult first = solve_ot(sites, targets, def, offset_start);
            INFO(first.reason);
            REQUIRE(first.converged());
            if (!air) {
                double mean = 0.0;
                for (const double w : first.weights) mean += w;
                CHECK(std::abs(mean / static_cast<double>(sites.size())) < 1e-15);
            }
            const OtResult again = solve_ot(sites, targets, def, first.weights);
            REQUIRE(again.converged());
            CHECK(again.evaluations == 1);
            CHECK(again.weights == first.weights);
            REQUIRE(again.diagram.cells.size() == first.diagram.cells.size());
            for (std::size_t i = 0; i < sites.size(); ++i) {
                CHECK(again.diagram.cells[i].area == first.diagram.cells[i].area);
                CHECK(again.diagram.cells[i].centroid == first.diagram.cells[i].centroid);
                CHECK(again.diagram.cells[i].second_moment == first.diagram.cells[i].second_moment);
            }
        }
    }
}

TEST_CASE("L-BFGS replaces a start that hides cells by equal weights at its mean", "[ot][lbfgs]") {
    const std::size_t n = 400;
    const auto sites = random_sites(n, 71);
    const auto targets = uniform_targets(n, 0.5);
    const OtDef def = make_def(OtMethod::lbfgs, true, 1e-5);
    // Every fourth weight far below its neighbours': those cells are hidden at the start.
    std::vector<double> start = cold_start_weights(targets, true);
    for (std::size_t i = 0; i < n; i += 4) start[i] *= 0.01;
    DiagramDef d;
    d.air_weight = 0.0;
    const PowerDiagram at_start = compute_power_diagram(sites, start, d);
    REQUIRE(std::any_of(at_start.cells.begin(), at_start.cells.end(), [](const Cell& c) { return c.empty(); }));
    double mean = 0.0;
    for (double w : start) mean += w / static_cast<double>(n);
    const PowerDiagram equal = compute_power_diagram(sites, std::vector<double>(n, mean), d);
    const OtResult r = solve_ot(sites, targets, def, start);
    REQUIRE(r.converged());
    CHECK(r.start_had_empty_cells);
    // The first point NLopt evaluated is the equal-weights one, and its diagram was built once more.
    REQUIRE_FALSE(r.error_history.empty());
    CHECK(r.error_history.front() == max_relative_area_error(equal, targets, true));
    CHECK(r.evaluations == static_cast<int>(r.error_history.size()) + 1);
}

TEST_CASE("Newton restarts a start that hides many cells from its weights' smooth part and finds the exact solution", "[ot][newton]") {
    // (S9): the targets are the areas of the diagram at a smooth weight field W (affine in the height,
    // as a hydrostatic pressure), so W is the solution (up to the gauge without air). The start is W with
    // every fourth weight lowered by 1.6 spacings squared (those cells are hidden) and the others raised to
    // keep the mean: its quadratic fit is W up to the perturbation's least-squares noise, closer than equal
    // weights at its mean or the cold start, the restarts before (S9). (Measured: max errors 0.020 against
    // 0.79 without air; 0.82 against 1.31 with it, where the small cells at the top feel the noise most.)
    const auto sites = test::jittered_grid(20, 73);
    const std::size_t n = sites.size();
    for (const bool air : {false, true}) {
        INFO((air ? "air" : "no air"));
        std::vector<double> smooth(n);
        for (std::size_t i = 0; i < n; ++i) smooth[i] = (air ? 2e-4 : 0.0) + 0.03 * (1.0 - sites[i].y);
        DiagramDef d;
        d.air_weight = air ? std::optional<double>(0.0) : std::nullopt;
        const PowerDiagram exact = compute_power_diagram(sites, smooth, d);
        std::vector<double> targets(n);
        for (std::size_t i = 0; i < n; ++i) targets[i] = exact.cells[i].area;
        REQUIRE(*std::min_element(targets.begin(), targets.end()) > 0.0);
        std::vector<double> start = smooth;
        for (std::size_t i = 0; i < n; ++i) start[i] += i % 4 == 0 ? -4e-3 : 4e-3 / 3.0;
        const PowerDiagram at_start = compute_power_diagram(sites, start, d);
        REQUIRE(std::count_if(at_start.cells.begin(), at_start.cells.end(), [](const Cell& c) { return c.empty(); }) > 10);
        double mean = 0.0;
        for (const double w : start) mean += w / static_cast<double>(n);
        const double equal_error =
            max_relative_area_error(compute_power_diagram(sites, std::vector<double>(n, mean), d), targets, air);
        const double cold_error =
            max_relative_area_error(compute_power_diagram(sites, cold_start_weights(targets, air), d), targets, air);
        const OtResult r = solve_ot(sites, targets, make_def(OtMethod::newton, air, 1e-10), start);
        INFO(r.reason);
        REQUIRE(r.converged());
        CHECK(r.start_had_empty_cells);
        REQUIRE_FALSE(r.error_history.empty());
        INFO("start error " << r.error_history.front() << ", equal weights " << equal_error << ", cold " << cold_error);
        CHECK(r.error_history.front() < 0.75 * std::min(equal_error, cold_error));
        // The solution is unique (up to a constant without air): the solve lands on W.
        double shift = 0.0;
        if (!air)
            for (std::size_t i = 0; i < n; ++i) shift += (r.weights[i] - smooth[i]) / static_cast<double>(n);
        for (std::size_t i = 0; i < n; ++i) smooth[i] += shift;
        CHECK(max_abs_difference(r.weights, smooth) < 1e-9);
        // Asked to start from the smooth part (what the stepper does after large moves), the solve skips the
        // diagram at the hiding start and is otherwise the same solve (without air up to the rounding of the
        // gauge, which the plain solve applies before fitting).
        OtDef smooth_def = make_def(OtMethod::newton, air, 1e-10);
        smooth_def.smooth_start = true;
        const OtResult s = solve_ot(sites, targets, smooth_def, start);
        REQUIRE(s.converged());
        CHECK_FALSE(s.start_had_empty_cells);
        CHECK(s.evaluations + 1 == r.evaluations);
        CHECK(max_abs_difference(s.weights, r.weights) < 1e-12);
    }
}

TEST_CASE("Newton reaches 1e-10 from a cold start with order of convergence at least 1.5", "[ot][newton]") {
    for (const std::size_t n : {1000, 10000}) {
        for (const bool clustered : {false, true}) {
            for (const bool air : {false, true}) {
                DYNAMIC_SECTION("N=" << n << (clustered ? " clustered" : " random") << (air ? " air" : " no air")) {
                    const auto sites = clustered ? test::gaussian_clusters(n, 80 + n) : random_sites(n, 81 + n);
                    const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
                    const OtResult r = solve_ot(sites, targets, make_def(OtMethod::newton, air, 1e-10));
                    INFO(r.reason);
                    REQUIRE(r.converged());
                    CHECK(max_relative_area_error(r.diagram, targets, air) <= 1e-10);
                    // Order over the last three errors of undamped steps that stay clear of the rounding
                    // floor, ~N·1e-16 (measured at N = 10⁴: one step from 2.9e-7 lands on 1.7e-12 where e²
                    // predicts 2e-14), so the last error counted is ≥ N·1e-15. The last such triple, not
                    // every one below 0.1: the max norm first falls unevenly (0.037 → 5.3e-4 → 1.1e-6,
                    // order 1.45, then 2.3e-12, order 2.1, at N = 1000 on random sites with air).
                    const auto& e = r.error_history;
                    const double floor = 1e-15 * static_cast<double>(n);
                    std::size_t last = 0;
                    for (std::size_t k = 2; k < e.size(); ++k)
                        if (r.step_sizes[k - 1] == 1.0 && r.step_sizes[k - 2] == 1.0 && e[k] >= floor && e[k - 2] < 1.0) last = k;
                    REQUIRE(last >= 2);
                    const double order = std::log(e[last] / e[last - 1]) / std::log(e[last - 1] / e[last - 2]);
                    INFO("errors " << e[last - 2] << " " << e[last - 1] << " " << e[last]);
                    CHECK(order >= 1.5);
                }
            }
        }
    }
}

TEST_CASE("Newton at 1e-10 and L-BFGS at 1e-7 find the same weights", "[ot][newton][lbfgs]") {
    const std::size_t n = 1000;
    for (const bool air : {false, true}) {
        const auto sites = random_sites(n, 91);
        const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
        const OtResult newton = solve_ot(sites, targets, make_def(OtMethod::newton, air, 1e-10));
        const OtResult lbfgs = solve_ot(sites, targets, make_def(OtMethod::lbfgs, air, 1e-7));
        REQUIRE(newton.converged());
        REQUIRE(lbfgs.converged());
        // One Newton correction at the L-BFGS weights: a Newton solve allowed its start and one step.
        OtDef one_step = make_def(OtMethod::newton, air, 1e-300);
        one_step.solver.max_evaluations = 2;
        const OtResult corrected = solve_ot(sites, targets, one_step, lbfgs.weights);
        REQUIRE(corrected.newton_steps == 1);
        REQUIRE(corrected.step_sizes.at(0) == 1.0);
        const double correction = max_abs_difference(corrected.weights, lbfgs.weights);
        CHECK(correction > 0.0);
        CHECK(max_abs_difference(newton.weights, lbfgs.weights) <= 10.0 * correction);
    }
}

TEST_CASE("bad solver input raises an error naming the value", "[ot]") {
    const auto sites = random_sites(10, 1);
    const auto targets = uniform_targets(10, 1.0);
    const OtDef def;
    using Catch::Matchers::Contains;
    REQUIRE_THROWS_WITH(solve_ot({}, {}, def), Contains("no sites"));
    REQUIRE_THROWS_WITH(solve_ot(sites, uniform_targets(9, 1.0), def), Contains("9 target areas"));
    auto bad = targets;
    bad[3] = 0.0;
    REQUIRE_THROWS_WITH(solve_ot(sites, bad, def), Contains("target area 3"));
    bad[3] = std::nan("");
    REQUIRE_THROWS_WITH(solve_ot(sites, bad, def), Contains("target area 3"));
    REQUIRE_THROWS_WITH(solve_ot(sites, uniform_targets(10, 0.9), def), Contains("the target areas sum to 0.8999"));
    OtDef air = def;
    air.free_surface = true;
    REQUIRE_THROWS_WITH(solve_ot(sites, uniform_targets(10, 1.5), air), Contains("below the box area"));
    REQUIRE_THROWS_WITH(solve_ot(sites, uniform_targets(10, 1.0), air), Contains("below the box area"));
    auto nan_sites = sites;
    nan_sites[4].y = std::numeric_limits<double>::infinity();
    REQUIRE_THROWS_WITH(solve_ot(nan_sites, targets, def), Contains("site 4"));
    std::vector<double> weights(10, 0.0);
    weights[7] = std::nan("");
    REQUIRE_THROWS_WITH(solve_ot(sites, targets, def, weights), Contains("weight 7"));
    REQUIRE_THROWS_WITH(solve_ot(sites, targets, def, std::vector<double>(3, 0.0)), Contains("3 initial weights"));
    // Within 1e-9 relative the targets are rescaled rather than refused.
    const OtResult r = solve_ot(sites, uniform_targets(10, 1.0 + 5e-10), def);
    CHECK(r.converged());
}

TEST_CASE("duplicate sites give a failed status, not an exception or NaN", "[ot][newton]") {
    auto sites = random_sites(50, 3);
    sites[10] = sites[20];
    const auto targets = uniform_targets(50, 1.0);
    const OtResult r = solve_ot(sites, targets, OtDef{});
    CHECK_FALSE(r.converged());
    CHECK_THAT(r.reason, Catch::Matchers::Contains("empty"));
    CHECK(all_finite(r.weights));
}

TEST_CASE("Newton on collinear sites: both backends converge to the same weights", "[ot][newton]") {
    // Strips of the box (or of the disks' union with air), the CGAL backend through its one-dimensional
    // triangulation, the clipper through all N - 1 bisectors of each cell.
    const std::size_t n = 800;
    test::Random random(91);
    std::vector<Vec2> sites;
    for (std::size_t i = 0; i < n; ++i) sites.push_back({random.uniform(0.0, 1.0), 0.5});
    for (const bool air : {false, true}) {
        INFO((air ? "with air" : "without air"));
        const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
        const OtResult cgal = solve_ot(sites, targets, make_def(OtMethod::newton, air, 1e-9, DiagramBackend::cgal));
        const OtResult clipper = solve_ot(sites, targets, make_def(OtMethod::newton, air, 1e-9, DiagramBackend::clipper));
        REQUIRE(cgal.converged());
        REQUIRE(clipper.converged());
        double worst = 0.0;
        for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, std::abs(cgal.weights[i] - clipper.weights[i]));
        CHECK(worst <= 1e-9 / static_cast<double>(n));   // weights are O(1/N²): a relative 1e-9·N
    }
}

TEST_CASE("every Newton linear solver reaches 1e-10 on random and clustered sites, with and without air", "[ot][newton]") {
    static_assert(resolved(NewtonLinearSolver::automatic, automatic_cholmod_from - 1) == NewtonLinearSolver::cholesky);
    static_assert(resolved(NewtonLinearSolver::automatic, automatic_cholmod_from) ==
                  (build_has_cholmod ? NewtonLinearSolver::cholmod : NewtonLinearSolver::cholesky));
    for (const NewtonLinearSolver solver : {NewtonLinearSolver::automatic, NewtonLinearSolver::cholmod, NewtonLinearSolver::boomeramg,
                                            NewtonLinearSolver::cholesky, NewtonLinearSolver::conjugate_gradient}) {
        if (!built_in(solver)) continue;   // the next test checks that it is refused
        for (const std::size_t n : {1000, 10000}) {
            for (const bool clustered : {false, true}) {
                for (const bool air : {false, true}) {
                    DYNAMIC_SECTION(to_string(solver) << " N=" << n << (clustered ? " clustered" : " random")
                                                      << (air ? " air" : " no air")) {
                        const auto sites = clustered ? test::gaussian_clusters(n, 80 + n) : random_sites(n, 81 + n);
                        const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
                        OtDef def = make_def(OtMethod::newton, air, 1e-10);
                        def.solver.linear_solver = solver;
                        const OtResult r = solve_ot(sites, targets, def);
                        INFO(r.reason << " after " << r.evaluations << " evaluations");
                        REQUIRE(r.converged());
                        CHECK(max_relative_area_error(r.diagram, targets, air) <= 1e-10);
                    }
                }
            }
        }
    }
}

TEST_CASE("a linear solver the build lacks is refused with the option it needs, and auto runs without it", "[ot][newton]") {
    const std::size_t n = 300;
    const auto sites = random_sites(n, 83);
    const auto targets = uniform_targets(n, 1.0);
    for (const NewtonLinearSolver solver : {NewtonLinearSolver::cholmod, NewtonLinearSolver::boomeramg}) {
        INFO(to_string(solver));
        OtDef def = make_def(OtMethod::newton, false, 1e-10);
        def.solver.linear_solver = solver;
        if (built_in(solver)) {
            CHECK(not_built_in_reason(solver).empty());
            CHECK(solve_ot(sites, targets, def).converged());
        } else {
            CHECK_THROWS_WITH(solve_ot(sites, targets, def),
                              Catch::Matchers::Contains("linear_solver \"" + std::string(to_string(solver)) + "\"") &&
                                  Catch::Matchers::Contains(solver == NewtonLinearSolver::cholmod ? "OTFLUID_WITH_CHOLMOD=OFF"
                                                                                                  : "OTFLUID_WITH_HYPRE=OFF"));
        }
    }
    // `auto` above the crossover: CHOLMOD where built in, else LDLT; either converges.
    CHECK(built_in(resolved(NewtonLinearSolver::automatic, automatic_cholmod_from)));
}

#if OTFLUID_WITH_CHOLMOD
// OpenBLAS, which CHOLMOD's supernodal factorisation calls (the tests link it through otfluid).
extern "C" void openblas_set_num_threads(int count);
#endif

TEST_CASE("Newton's weights are bitwise the same with 1 and 2 threads and whatever OpenBLAS was set to", "[ot][newton]") {
    // Large enough for the parallel diagram loops (4096 cells) and for CHOLMOD's supernodal factorisation,
    // whose dense blocks go to OpenBLAS: with two BLAS threads they come out different in the last bits.
    // Without CHOLMOD in the build, LDLT's (and the diagrams') results.
    const int saved = thread_count();
    for (const bool air : {false, true}) {
        const std::size_t n = 20000;
        const auto sites = test::gaussian_clusters(n, 95);
        const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
        OtDef def = make_def(OtMethod::newton, air, 1e-10);
        // At this N `auto` would take Eigen's LDLT.
        def.solver.linear_solver = build_has_cholmod ? NewtonLinearSolver::cholmod : NewtonLinearSolver::cholesky;
        std::vector<std::vector<double>> runs;
        for (const int threads : {1, 2}) {
            set_thread_count(threads);
#if OTFLUID_WITH_CHOLMOD
            openblas_set_num_threads(threads);
#endif
            const OtResult r = solve_ot(sites, targets, def);
            REQUIRE(r.converged());
            runs.push_back(r.weights);
        }
        INFO((air ? "with air" : "without air"));
        CHECK(std::memcmp(runs[0].data(), runs[1].data(), n * sizeof(double)) == 0);
    }
    set_thread_count(saved);
}

TEST_CASE("an OtSolver kept from solve to solve gives bitwise the results of fresh solves", "[ot][newton]") {
    // Its workspace keeps the diagram builder, the linear solver's analysis and the diagrams' memory.
    OtSolver solver;
    for (const NewtonLinearSolver linear : {NewtonLinearSolver::automatic, NewtonLinearSolver::cholmod})
    for (const bool air : {false, true, false}) {
        if (!built_in(linear)) continue;
        for (const std::size_t n : {6000, 300}) {
            const auto sites = random_sites(n, 97 + n);
            const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
            OtDef def = make_def(OtMethod::newton, air, 1e-9);
            def.solver.linear_solver = linear;
            def.keep_boundaries = n == 300;
            const OtResult kept = solver.solve(sites, targets, def);
            const OtResult fresh = solve_ot(sites, targets, def);
            REQUIRE(kept.converged());
            CHECK(kept.evaluations == fresh.evaluations);
            CHECK(std::memcmp(kept.weights.data(), fresh.weights.data(), n * sizeof(double)) == 0);
            bool same_boundaries = true;
            for (std::size_t i = 0; i < n; ++i)
                same_boundaries = same_boundaries && kept.diagram.cells[i].boundary.size() == fresh.diagram.cells[i].boundary.size();
            CHECK(same_boundaries);
        }
    }
}

TEST_CASE("every accepted Newton step keeps every cell above the area floor, from hard starts", "[ot][newton]") {
    // A solve stopped after k diagrams returns its last accepted iterate: stopping after every k in turn
    // shows every iterate. Sites squeezed into a corner (their cold start is far from the solution) and a
    // start with many empty cells, each line search, with and without air.
    const std::size_t n = 400;
    const auto cornered = clustered_sites(n, 61);
    const auto spread = random_sites(n, 62);
    std::vector<double> hostile(n, 0.0);
    for (std::size_t i = 0; i < n; i += 2) hostile[i] = -20.0 / static_cast<double>(n);
    for (const NewtonLineSearch line_search : {NewtonLineSearch::armijo, NewtonLineSearch::kmt}) {
        for (const bool air : {false, true}) {
            for (const bool hostile_start : {false, true}) {
                DYNAMIC_SECTION(to_string(line_search) << (air ? " air" : " no air") << (hostile_start ? " empty cells" : " cornered")) {
                    const auto& sites = hostile_start ? spread : cornered;
                    const auto targets = uniform_targets(n, air ? 0.5 : 1.0);
                    OtDef def = make_def(OtMethod::newton, air, 1e-8);
                    def.solver.line_search = line_search;
                    const OtResult full = hostile_start ? solve_ot(sites, targets, def, hostile) : solve_ot(sites, targets, def);
                    INFO(full.reason);
                    REQUIRE(full.converged());
                    int iterates = 0;
                    for (int k = 1; k <= full.evaluations; ++k) {
                        def.solver.max_evaluations = k;
                        const OtResult r = hostile_start ? solve_ot(sites, targets, def, hostile) : solve_ot(sites, targets, def);
                        if (r.newton_steps == 0) continue;  // still in the start's repairs
                        ++iterates;
                        // ε0 = ½ min(min λ, smallest area at the start): at least above zero.
                        const double smallest = std::min_element(r.diagram.cells.begin(), r.diagram.cells.end(),
                                                                 [](const Cell& a, const Cell& b) { return a.area < b.area; })->area;
                        INFO("after " << k << " diagrams, " << r.newton_steps << " steps");
                        CHECK(smallest > 0.0);
                        if (air) CHECK(r.diagram.air_area() > 0.0);
                    }
                    CHECK(iterates >= full.newton_steps);
                }
            }
        }
    }
}
