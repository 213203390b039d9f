// Surface tension (otfluid/surface_tension.hpp, docs/math.md (C1)-(C8)): the free-surface arcs against the
// diagram's own arc lengths, the energy's partial derivatives and its force through the transport against
// central differences, the reused factorisation, σ = 0 costing nothing, and the scene key.
#include <cmath>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/otfluid.hpp"
#include "otfluid/surface_tension.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

// Random sites in the unit box holding half of it, solved to 1e-12: cells meet their neighbours, the air
// and the walls, so arcs end on circles and on walls.
struct Problem {
    std::vector<Vec2> sites;
    std::vector<double> targets;
    OtDef def;
};
Problem random_problem(std::size_t n, std::uint64_t seed) {
    Problem p;
    p.sites = test::random_sites(n, seed);
    p.targets.assign(n, 0.5 / static_cast<double>(n));
    p.def.free_surface = true;
    p.def.edge_midpoints = true;
    p.def.solver.tolerance = 1e-12;
    return p;
}

// A disk of n sites on a hexagonal lattice of side h about (0.5, 0.5), each of area h² √3/2, in the unit box.
Problem drop_problem(double radius, double h) {
    Problem p;
    const double row = h * std::sqrt(3.0) / 2.0;
    for (int j = -40; j <= 40; ++j)
        for (int i = -40; i <= 40; ++i) {
            const Vec2 q{(i + 0.5 * (j & 1)) * h, j * row};
            if (norm(q) < radius) p.sites.push_back(Vec2{0.5, 0.5} + q);
        }
    p.targets.assign(p.sites.size(), h * row);
    p.def.free_surface = true;
    p.def.edge_midpoints = true;
    p.def.solver.tolerance = 1e-12;
    return p;
}

// The problem solved to its tolerance (1e-12).
OtResult solved_for(const Problem& p) {
    OtResult solved = solve_ot(p.sites, p.targets, p.def);
    REQUIRE(solved.converged());
    return solved;
}

double energy_at(std::span<const Vec2> sites, std::span<const double> weights, std::span<const double> tension) {
    DiagramDef d;
    d.air_weight = 0.0;
    d.keep_boundaries = false;
    const PowerDiagram diagram = compute_power_diagram(sites, weights, d);
    double e = 0.0;
    for (std::size_t i = 0; i < sites.size(); ++i) e += tension[i] * diagram.cells[i].arc_length;
    return e;
}

}  // namespace

TEST_CASE("the free-surface arcs add up to each cell's arc length, walls and neighbours clipping them", "[surface]") {
    const Problem p = random_problem(40, 7);
    const OtResult solved = solved_for(p);
    int wall_ends = 0, neighbour_ends = 0, arcs = 0;
    for (std::size_t i = 0; i < p.sites.size(); ++i) {
        double length = 0.0;
        for (const SurfaceArc& arc : free_surface_arcs(solved.diagram, p.sites, solved.weights, p.def.box, i)) {
            length += std::sqrt(solved.weights[i]) * arc.angle;
            ++arcs;
            for (const SurfaceArcEnd& end : {arc.from, arc.to}) (end.neighbour >= 0 ? neighbour_ends : wall_ends) += !arc.full;
        }
        INFO("cell " << i);
        CHECK_THAT(length, WithinAbs(solved.diagram.cells[i].arc_length, 1e-12));
    }
    CHECK(arcs > 20);
    CHECK(wall_ends > 2);
    CHECK(neighbour_ends > 20);
}

TEST_CASE("the surface energy's partial derivatives match central differences", "[surface]") {
    const Problem p = random_problem(40, 7);
    const OtResult solved = solved_for(p);
    const std::size_t n = p.sites.size();
    test::Random random(11);
    std::vector<double> tension(n);
    for (double& s : tension) s = random.uniform(0.5, 1.5);
    const SurfaceEnergy e = surface_energy(solved.diagram, p.sites, solved.weights, p.def.box, tension);
    CHECK_THAT(e.energy, WithinAbs(energy_at(p.sites, solved.weights, tension), 1e-13));
    // Central differences of step h have error O(h²) ~ 1e-12 relative to the second derivatives here; the
    // rounding of E (~1e-16) over 2h adds ~1e-9.
    const double h = 1e-6;
    for (std::size_t j = 0; j < n; ++j) {
        std::vector<double> up = solved.weights, down = solved.weights;
        up[j] += h * solved.weights[j];
        down[j] -= h * solved.weights[j];
        const double fd = (energy_at(p.sites, up, tension) - energy_at(p.sites, down, tension)) / (2.0 * h * solved.weights[j]);
        INFO("weight " << j);
        CHECK_THAT(fd, WithinAbs(e.d_weights[j], 1e-6 * (1.0 + std::abs(e.d_weights[j]))));
        for (const Vec2 axis : {Vec2{1.0, 0.0}, Vec2{0.0, 1.0}}) {
            std::vector<Vec2> ys = p.sites, yd = p.sites;
            ys[j] += h * axis;
            yd[j] -= h * axis;
            const double fdy = (energy_at(ys, solved.weights, tension) - energy_at(yd, solved.weights, tension)) / (2.0 * h);
            const double analytic = dot(e.d_sites[j], axis);
            INFO("site " << j << " along " << axis.x << ", " << axis.y);
            CHECK_THAT(fdy, WithinAbs(analytic, 1e-6 * (1.0 + std::abs(analytic))));
        }
    }
}

TEST_CASE("the surface tension force is minus the derivative of E(x) with the transport re-solved", "[surface]") {
    for (const bool drop : {false, true}) {
        DYNAMIC_SECTION((drop ? "a drop on a lattice" : "random sites touching the walls")) {
            Problem p = drop ? drop_problem(0.2, 0.05) : random_problem(40, 7);
            const std::size_t n = p.sites.size();
            if (drop) // off the lattice's symmetry, so that every force is not zero by symmetry
                for (std::size_t i = 0; i < n; ++i) p.sites[i] += 0.004 * Vec2{std::sin(7.0 * i), std::cos(5.0 * i)};
            const std::vector<double> tension(n, 0.7);
            OtSolver solver;
            const OtResult solved = solver.solve(p.sites, p.targets, p.def);
            REQUIRE(solved.converged());
            const std::vector<Vec2> forces = surface_tension_forces(solver, solved, p.sites, p.targets, p.def, tension);
            // E(x) with the weights that keep every area at its target, re-solved to 1e-12 from the solve's.
            const auto energy = [&](const std::vector<Vec2>& sites) {
                const OtResult s = solve_ot(sites, p.targets, p.def, solved.weights);
                REQUIRE(s.converged());
                return energy_at(sites, s.weights, tension);
            };
            const double h = 1e-6;
            double largest = 0.0;
            for (const Vec2& f : forces) largest = std::max(largest, norm(f));
            CHECK(largest > 0.1);
            for (std::size_t j = 0; j < n; j += drop ? 3 : 2)
                for (const Vec2 axis : {Vec2{1.0, 0.0}, Vec2{0.0, 1.0}}) {
                    std::vector<Vec2> up = p.sites, down = p.sites;
                    up[j] += h * axis;
                    down[j] -= h * axis;
                    const double fd = -(energy(up) - energy(down)) / (2.0 * h);
                    INFO("site " << j << " along " << axis.x << ", " << axis.y);
                    // The re-solve's area error 1e-12 moves E by ~1e-12 × ∂E/∂w: ~1e-6 over 2h.
                    CHECK_THAT(fd, WithinAbs(dot(forces[j], axis), 1e-4 * (1.0 + largest)));
                }
        }
    }
}

TEST_CASE("the transposed area change of moves is the transpose of area_change_of_moves", "[surface][predictor]") {
    const Problem p = random_problem(40, 9);
    const OtResult solved = solved_for(p);
    const std::size_t n = p.sites.size();
    test::Random random(3);
    std::vector<double> mu(n);
    std::vector<Vec2> moves(n);
    for (std::size_t i = 0; i < n; ++i) {
        mu[i] = random.uniform(-1.0, 1.0);
        moves[i] = {random.uniform(-1.0, 1.0), random.uniform(-1.0, 1.0)};
    }
    // μ·(J_y δy) = (J_yᵀ μ)·δy for any μ and δy.
    const std::vector<double> forward = area_change_of_moves(solved.diagram, p.sites, moves);
    const std::vector<Vec2> transposed = area_change_of_moves_transposed(solved.diagram, p.sites, mu);
    double left = 0.0, right = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        left += mu[i] * forward[i];
        right += dot(transposed[i], moves[i]);
    }
    CHECK_THAT(left, WithinAbs(right, 1e-13));
}

TEST_CASE("the predictor after a surface tension solve reuses its factorisation and predicts bitwise the same",
          "[surface][predictor]") {
    const Problem p = random_problem(60, 5);
    OtSolver solver;
    const OtResult solved = solver.solve(p.sites, p.targets, p.def);
    REQUIRE(solved.converged());
    std::vector<Vec2> moves(p.sites.size());
    for (std::size_t i = 0; i < moves.size(); ++i) moves[i] = 1e-3 * Vec2{std::sin(3.0 * i), std::cos(2.0 * i)};
    const WeightPrediction alone = solver.predict_weights(solved, p.sites, moves, p.targets, p.def);
    const std::vector<double> tension(p.sites.size(), 1.0);
    OtProfile profile;
    const SurfaceEnergy e = surface_energy(solved.diagram, p.sites, solved.weights, p.def.box, tension);
    REQUIRE(solver.solve_area_jacobian(solved, p.sites, e.d_weights, p.targets, p.def, &profile).size() == p.sites.size());
    CHECK(profile.factorisation_ms > 0.0);
    const WeightPrediction shared = solver.predict_weights(solved, p.sites, moves, p.targets, p.def);
    REQUIRE(alone.solved);
    REQUIRE(shared.solved);
    CHECK(shared.weights == alone.weights);
    // No factorisation in the shared prediction: the held one was used.
    CHECK(shared.profile.factorisation_ms == 0.0);
    CHECK(alone.profile.factorisation_ms > 0.0);
}

TEST_CASE("a stepper with surface tension 0 steps bitwise as one without the key and has no surface energy",
          "[surface][stepper]") {
    const Problem p = drop_problem(0.15, 0.03);
    StepperDef def;
    def.box = p.def.box;
    def.free_surface = true;
    def.target_areas = p.targets;
    def.gravity = {0.0, -1.0};
    def.epsilon = 0.02;
    def.dt = 0.002;
    State state;
    state.positions = p.sites;
    state.velocities.assign(p.sites.size(), Vec2{0.1, 0.0});
    Stepper without(def, state);
    StepperDef zero = def;
    zero.surface_tensions = {0.0};
    Stepper with_zero(zero, state);
    for (int k = 0; k < 5; ++k) {
        REQUIRE(without.step().ok());
        REQUIRE(with_zero.step().ok());
    }
    CHECK(without.state() == with_zero.state());
    CHECK(with_zero.energies().surface == 0.0);
    StepperDef some = def;
    some.surface_tensions = {0.5};
    Stepper with(some, state);
    const Energies e = with.energies();
    double length = 0.0;
    for (const Cell& c : with.solve().diagram.cells) length += c.arc_length;
    CHECK_THAT(e.surface, WithinAbs(0.5 * length, 1e-12));
    CHECK(e.surface > 0.5 * 2.0 * std::numbers::pi * 0.15);   // at least the smooth circle's perimeter
    REQUIRE(with.step().ok());
    CHECK(!(with.state() == without.state()));
}

TEST_CASE("the stepper refuses bad surface tensions with the fluid and value", "[surface][stepper]") {
    const Problem p = drop_problem(0.15, 0.03);
    StepperDef def;
    def.box = p.def.box;
    def.free_surface = true;
    def.target_areas = p.targets;
    State state;
    state.positions = p.sites;
    state.velocities.assign(p.sites.size(), Vec2{});
    StepperDef bad = def;
    bad.surface_tensions = {-1.0};
    CHECK_THROWS_WITH(Stepper(bad, state), Contains("surface tension of fluid 0") && Contains("-1"));
    bad.surface_tensions = {std::nan("")};
    CHECK_THROWS_WITH(Stepper(bad, state), Contains("finite"));
    bad.surface_tensions = {1.0, 2.0};
    CHECK_THROWS_WITH(Stepper(bad, state), Contains("2 surface tensions for 1 fluids"));
    bad.surface_tensions = {1.0};
    bad.free_surface = false;
    CHECK_THROWS_WITH(Stepper(bad, state), Contains("needs a free surface"));
}

TEST_CASE("fluid.N.surface_tension is read, checked, written and refused without a free surface", "[surface][scene]") {
    const SceneDef scene = preset_scene("two-drops", std::vector<std::string>{"fluid.1.surface_tension=0.25"});
    CHECK(scene.fluids[0].surface_tension == 0.0);
    CHECK(scene.fluids[1].surface_tension == 0.25);
    CHECK(to_toml(scene).find("surface_tension = 0.25") != std::string::npos);
    CHECK(parse_scene(to_toml(scene), "round-trip.toml") == scene);
    // two-drops' dt = 0.0025 is far beyond the capillary bound of (C9) at σ = 0.25: a warning says so.
    CHECK_THAT(make_simulation(scene).setup.warning,
               Contains("fluid.1.surface_tension = 0.25: simulation.dt = 0.0025 is beyond") && Contains("(C9)"));
    CHECK(make_simulation(preset_scene("two-drops")).setup.warning.find("surface_tension") == std::string::npos);
    const StepperDef stepper = make_stepper_def(scene);
    CHECK(stepper.surface_tensions == std::vector<double>{0.0, 0.25});
    CHECK(make_stepper_def(preset_scene("two-drops")).surface_tensions.empty());
    CHECK_THROWS_WITH(preset_scene("two-drops", std::vector<std::string>{"fluid.0.surface_tension=-0.5"}),
                      Contains("fluid.0.surface_tension = -0.5") && Contains("must not be negative"));
    CHECK_THROWS_WITH(preset_scene("two-drops", std::vector<std::string>{"fluid.0.surface_tension=nan"}),
                      Contains("fluid.0.surface_tension"));
    CHECK_THROWS_WITH(preset_scene("rayleigh-taylor", std::vector<std::string>{"fluid.0.surface_tension=0.1"}),
                      Contains("fluid.0.surface_tension = 0.1") && Contains("needs a free surface"));
    const std::string with_obstacle = "name = \"block\"\n[[fluid]]\nparticles = 200\nsurface_tension = 0.1\n"
                                      "region = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.3, 0.5] }]\n"
                                      "[[obstacle]]\nshape = \"rectangle\"\nmin = [0.6, 0.0]\nmax = [0.7, 0.2]\n";
    CHECK_THROWS_WITH(parse_scene(with_obstacle, "block.toml"),
                      Contains("block.toml:4: fluid.0.surface_tension = 0.1") && Contains("[[obstacle]]"));
}

namespace {

// A drop of radius 0.25 in the unit box, N = 120, ε = 0.02, σ = 1, without gravity, relaxed at rest: a
// quench (a fifth of the step, velocities × 0.8 after each) while the layout's cloud of beads closes, then
// a period of mode 2 with the velocities damped by γ = 2ω_2 (docs/validation.md, "Surface tension").
struct RestingDrop {
    double cut_pressure = 0.0;   // the springs' force on the upper half, over the diameter 2R
    double stretch = 0.0;        // dL/dδ, the upper half moved up by δ with the areas re-solved
    double capillary = 0.0;      // the mean μ of the cells within R/2 of the centre
    double kinetic = 0.0;
};
RestingDrop resting_drop(double radius, double tension) {
    SceneDef scene = parse_scene("name = \"laplace\"\n[simulation]\ngravity = [0.0, 0.0]\nepsilon = 0.02\n"
                                 "integrator = \"verlet\"\n[solver]\ntolerance = 1e-8\n[[fluid]]\nparticles = 120\n"
                                 "surface_tension = " + format_double(tension) + "\n"
                                 "region = [{ shape = \"disk\", centre = [0.5, 0.5], radius = " + format_double(radius) + " }]\n",
                                 "laplace.toml");
    const double h = std::sqrt(std::numbers::pi * radius * radius / 120.0);
    const double pi3 = std::numbers::pi * std::numbers::pi * std::numbers::pi;
    scene.simulation.dt = 0.25 * std::sqrt(h * h * h / (pi3 * tension));   // (C9)
    const Simulation simulation = make_simulation(scene);
    const StepperDef& def = simulation.stepper;
    State state = simulation.state;
    const double omega = std::sqrt(6.0 * tension / (radius * radius * radius));
    const long quench = 100;
    const long damped = std::lround(2.0 * std::numbers::pi / omega / def.dt);
    for (long k = 0; k < quench + damped; ++k) {
        StepperDef d = def;
        if (k < quench) d.dt = def.dt / 5.0;
        Stepper stepper(d, state);
        REQUIRE(stepper.step().ok());
        state = stepper.state();
        const double factor = k < quench ? 0.8 : 1.0 - 2.0 * omega * d.dt;
        for (Vec2& v : state.velocities) v = factor * v;
    }
    const Stepper at_rest(def, state);
    const double middle = at_rest.centre_of_mass().y;
    RestingDrop drop;
    for (std::size_t i = 0; i < state.positions.size(); ++i) {
        const Cell& c = at_rest.solve().diagram.cells[i];
        if (state.positions[i].y > middle)
            drop.cut_pressure += c.area * (c.centroid.y - state.positions[i].y) / (def.epsilon * def.epsilon) / (2.0 * radius);
        drop.kinetic += 0.5 * def.target_areas[i] * squared_norm(state.velocities[i]);
    }
    const auto length = [&](double delta) {
        std::vector<Vec2> moved = state.positions;
        for (Vec2& p : moved)
            if (p.y > middle) p.y += delta;
        const OtResult s = solve_ot(moved, def.target_areas, ot_def(def), at_rest.solve().weights);
        REQUIRE(s.converged());
        double l = 0.0;
        for (const Cell& c : s.diagram.cells) l += c.arc_length;
        return l;
    };
    drop.stretch = (length(1e-5) - length(-1e-5)) / 2e-5;
    // The capillary pressure μ = ∂E/∂A of (C6), over the cells within R/2 of the centre (C10).
    OtSolver solver;
    const std::vector<double> t(state.positions.size(), tension);
    const SurfaceEnergy e = surface_energy(at_rest.solve().diagram, state.positions, at_rest.solve().weights, def.box, t);
    const std::vector<double> mu =
        solver.solve_area_jacobian(at_rest.solve(), state.positions, e.d_weights, def.target_areas, ot_def(def));
    REQUIRE(mu.size() == state.positions.size());
    int inner = 0;
    for (std::size_t i = 0; i < mu.size(); ++i)
        if (norm(state.positions[i] - at_rest.centre_of_mass()) < 0.5 * radius) {
            drop.capillary += mu[i];
            ++inner;
        }
    drop.capillary /= inner;
    return drop;
}

}  // namespace

// At rest the drop's pressure is Laplace's σ/R (C8), in two parts (C10): the capillary μ = ∂E/∂A, and the
// springs' pressure on the diameter, whose force 2R p_cut balances the surface's pull σ dL/dδ on the half
// (C6). A smooth surface's length is stationary in area-keeping moves (dL/dδ = 0); at N = 120 the
// scalloped one's is not (dL/dδ ≈ 0.8), and the springs carry about 40 % of σ/R. The balance is held to
// 2 % (the relaxation leaves a kinetic energy below 1e-3 of the surface energy); the sum to 15 %: at this N
// it is 1.09 σ/R, the free boundary 2.7 % longer than the circle, and the mean over the inner 30 cells
// (docs/validation.md, "Surface tension": 1.0x at N = 250 … 1000).
TEST_CASE("a small drop at rest holds Laplace's pressure sigma over R, capillary and spring parts together",
          "[surface][laplace]") {
    const double radius = 0.25, tension = 1.0;
    const RestingDrop drop = resting_drop(radius, tension);
    const double laplace = tension / radius;
    INFO("capillary " << drop.capillary / laplace << ", springs " << drop.cut_pressure / laplace << " of sigma/R, dL/ddelta "
                      << drop.stretch << ", kinetic " << drop.kinetic);
    CHECK(drop.kinetic < 1e-3 * tension * 2.0 * std::numbers::pi * radius);
    CHECK_THAT(2.0 * radius * drop.cut_pressure, WithinAbs(tension * drop.stretch, 0.02 * tension * drop.stretch));
    CHECK_THAT((drop.capillary + drop.cut_pressure) / laplace, WithinAbs(1.0, 0.15));
}

TEST_CASE("the surface energy's terms are bitwise the same with 1 and 2 threads", "[surface]") {
    // Above the cell count from which the arcs' loop runs in parallel (4096).
    Problem p = random_problem(5000, 13);
    const OtResult solved = solved_for(p);
    const std::vector<double> tension(p.sites.size(), 1.0);
    const int saved = thread_count();
    set_thread_count(1);
    const SurfaceEnergy one = surface_energy(solved.diagram, p.sites, solved.weights, p.def.box, tension);
    set_thread_count(2);
    const SurfaceEnergy two = surface_energy(solved.diagram, p.sites, solved.weights, p.def.box, tension);
    set_thread_count(saved);
    CHECK(one.energy > 0.0);
    CHECK(one.energy == two.energy);
    CHECK(one.d_weights == two.d_weights);
    CHECK(one.d_sites == two.d_sites);
}
