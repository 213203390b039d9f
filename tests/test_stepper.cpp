// The stepper (stepper.hpp): closed forms (free fall of a lone particle, wall reflection), the drop's physics
// smoke test with the stepper's solve checked against the diagram at its state, every preset stepping at small N,
// failure detection, the step profile, and thread-count determinism.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "otfluid/scene.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/threads.hpp"
#include "support.hpp"

using namespace otfluid;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// One particle whose disk lies well inside the box: its cell is that disk, centred on the particle, so
// the spring vanishes and it falls freely.
// `dynamics`: the integrator and sub-steps; its dt is replaced by `dt`, its ε by 0.01.
Stepper lone_particle(Vec2 position, Vec2 velocity, double dt, const DynamicsDef& dynamics = {}, BodyForce force = {}) {
    StepperDef def;
    static_cast<DynamicsDef&>(def) = dynamics;
    def.body_force = std::move(force);
    def.dt = dt;
    def.epsilon = 0.01;
    def.target_areas = {0.01};
    def.free_surface = true;
    def.solver.tolerance = 1e-12;
    State state;
    state.positions = {position};
    state.velocities = {velocity};
    return Stepper(def, state);
}

}  // namespace

TEST_CASE("a lone particle falls freely: symplectic Euler in closed form", "[stepper]") {
    const double dt = 0.01, g = 9.81, y0 = 0.7;
    Stepper s = lone_particle({0.5, y0}, {0.0, 0.0}, dt);
    for (int k = 1; k <= 20; ++k) {
        REQUIRE(s.step().ok());
        // v_k = −g k dt,  y_k = y0 − g dt² k(k+1)/2
        CHECK_THAT(s.state().velocities[0].y, WithinAbs(-g * k * dt, 1e-12));
        CHECK_THAT(s.state().positions[0].y, WithinAbs(y0 - g * dt * dt * k * (k + 1) / 2.0, 1e-12));
        CHECK(s.state().positions[0].x == 0.5);
        CHECK_THAT(s.state().time, WithinAbs(k * dt, 1e-15));
    }
}

TEST_CASE("sub-steps keep the free fall in closed form, and equal the steps of dt / m", "[stepper][substeps]") {
    // Gravity (0, −1), v0 = −2: a step of 0.01 moves 0.20 … 0.22 cell sizes (sqrt(0.01) = 0.1) over the 20
    // steps, so max_cfl = 0.06 splits every step into m = ceil(0.20 / 0.06) = ceil(0.22 / 0.06) = 4 sub-steps.
    const double dt = 0.01, g = 1.0, y0 = 0.8, v0 = -2.0;
    const auto make = [&](double step, double max_cfl) {
        StepperDef def;
        def.dt = step;
        def.gravity = {0.0, -g};
        def.max_cfl = max_cfl;
        def.target_areas = {0.01};
        def.free_surface = true;
        def.solver.tolerance = 1e-12;
        State state;
        state.positions = {{0.5, y0}};
        state.velocities = {{0.0, v0}};
        return Stepper(def, state);
    };
    Stepper split = make(dt, 0.06);
    Stepper fine = make(dt / 4.0, 0.0);
    for (int k = 1; k <= 20; ++k) {
        const StepReport r = split.step();
        REQUIRE(r.ok());
        CHECK(r.profile.substeps == 4);
        CHECK(r.profile.evaluations >= 4);
        for (int s = 0; s < 4; ++s) REQUIRE(fine.step().ok());
        // K = 4k sub-steps of h: v = v0 − g h K,  y = y0 + v0 h K − g h² K(K+1)/2
        const double h = dt / 4.0;
        const double K = 4.0 * k;
        CHECK_THAT(split.state().velocities[0].y, WithinAbs(v0 - g * h * K, 1e-12));
        CHECK_THAT(split.state().positions[0].y, WithinAbs(y0 + v0 * h * K - g * h * h * K * (K + 1.0) / 2.0, 1e-12));
        CHECK(split.state().positions[0] == fine.state().positions[0]);
        CHECK(split.state().velocities[0] == fine.state().velocities[0]);
        CHECK(split.state().step == k);
        CHECK_THAT(split.state().time, WithinAbs(k * dt, 1e-15));
    }
    // Without the limit the same step is one solve.
    Stepper whole = make(dt, 0.0);
    CHECK(whole.step().profile.substeps == 1);
}

TEST_CASE("velocity Verlet lands a lone particle on the exact parabola", "[stepper][verlet]") {
    const double dt = 0.01, g = 9.81, y0 = 0.7, v0 = 0.5;
    DynamicsDef verlet;
    verlet.integrator = Integrator::verlet;
    Stepper s = lone_particle({0.5, y0}, {0.0, v0}, dt, verlet);
    for (int k = 1; k <= 20; ++k) {
        REQUIRE(s.step().ok());
        // (S7) with a constant acceleration is exact: v = v0 − g t, y = y0 + v0 t − g t²/2 at t = k dt.
        const double t = k * dt;
        CHECK_THAT(s.state().velocities[0].y, WithinAbs(v0 - g * t, 1e-13));
        CHECK_THAT(s.state().positions[0].y, WithinAbs(y0 + v0 * t - 0.5 * g * t * t, 1e-13));
        CHECK(s.state().positions[0].x == 0.5);
    }
}

TEST_CASE("adaptive sub-steps keep the free fall in closed form, with each integrator", "[stepper][substeps]") {
    // ε = 0.01, ρ = 1: ω = 100, and dt = 0.008 gives ω dt = 0.8, so ω τ ≤ 0.5 splits every step into two
    // halves (the relative move is 0: a lone particle has no neighbour).
    const double dt = 0.008, g = 9.81, y0 = 0.8, v0 = -1.0;
    for (const Integrator integrator : {Integrator::euler, Integrator::verlet}) {
        DYNAMIC_SECTION(to_string(integrator)) {
            DynamicsDef adaptive;
            adaptive.adaptive = true;
            adaptive.integrator = integrator;
            Stepper s = lone_particle({0.5, y0}, {0.0, v0}, dt, adaptive);
            for (int k = 1; k <= 15; ++k) {
                const StepReport r = s.step();
                REQUIRE(r.ok());
                CHECK(r.profile.substeps == 2);
                CHECK(r.profile.rejected_substeps == 0);
                CHECK(s.state().step == k);
                CHECK_THAT(s.state().time, WithinAbs(k * dt, 1e-15));
                const double h = dt / 2.0, K = 2.0 * k, t = k * dt;
                CHECK_THAT(s.state().velocities[0].y, WithinAbs(v0 - g * t, 1e-12));
                // Euler after K sub-steps of h: y0 + v0 t − g h² K(K+1)/2; Verlet: the exact parabola.
                const double y = integrator == Integrator::euler ? y0 + v0 * t - g * h * h * K * (K + 1.0) / 2.0
                                                                 : y0 + v0 * t - 0.5 * g * t * t;
                CHECK_THAT(s.state().positions[0].y, WithinAbs(y, 1e-12));
            }
        }
    }
}

TEST_CASE("a body force in time moves a lone particle by each integrator's sums, at the sub-steps' times", "[stepper][body_force]") {
    // a(t) = (B cos Ωt, 0) besides gravity: the x motion is the integrator's own sums of a at the times it
    // evaluates it, which the test recomputes; Verlet also converges to x0 + B (1 − cos Ωt)/Ω² at second order.
    const double B = 3.0, Omega = 7.0, x0 = 0.5;
    const auto force = [&](std::vector<double>* calls) {
        return [=](double t, std::span<const Vec2> positions, std::span<Vec2> accelerations) {
            REQUIRE(positions.size() == accelerations.size());
            if (calls != nullptr) calls->push_back(t);
            for (Vec2& a : accelerations) a.x += B * std::cos(Omega * t);
        };
    };
    const auto run = [&](double dt, int steps, const DynamicsDef& dynamics, std::vector<double>* calls) {
        Stepper s = lone_particle({x0, 0.9}, {0.0, 0.0}, dt, dynamics, force(calls));
        for (int k = 0; k < steps; ++k) REQUIRE(s.step().ok());
        return s.state();
    };
    const double dt = 0.004;
    const int steps = 25;
    for (const Integrator integrator : {Integrator::euler, Integrator::verlet}) {
        DYNAMIC_SECTION(to_string(integrator)) {
            DynamicsDef dynamics;
            dynamics.integrator = integrator;
            std::vector<double> calls;
            const State end = run(dt, steps, dynamics, &calls);
            double x = x0, v = 0.0;
            for (int k = 0; k < steps; ++k) {
                const double a0 = B * std::cos(Omega * k * dt), a1 = B * std::cos(Omega * (k + 1) * dt);
                if (integrator == Integrator::euler) {
                    v += dt * a0;   // (S1)-(S2)
                    x += dt * v;
                } else {
                    x += dt * v + 0.5 * dt * dt * a0;   // (S7)
                    v += 0.5 * dt * (a0 + a1);
                }
            }
            CHECK_THAT(end.positions[0].x, WithinAbs(x, 1e-13));
            CHECK_THAT(end.velocities[0].x, WithinAbs(v, 1e-12));
            // Called at the start of every step and at its end: the times k dt, each once per step start and
            // once more at the end of the step before (the constructor's solve does not call it).
            REQUIRE(calls.size() == static_cast<std::size_t>(2 * steps));
            for (int k = 0; k < steps; ++k) {
                CHECK(calls[2 * k] == static_cast<double>(k) * dt);
                CHECK_THAT(calls[2 * k + 1], WithinAbs((k + 1) * dt, 1e-15));
            }
        }
    }
    // Verlet's error against the exact motion falls by 4 when dt halves.
    DynamicsDef verlet;
    verlet.integrator = Integrator::verlet;
    const double T = 0.2;
    const double exact = x0 + B * (1.0 - std::cos(Omega * T)) / (Omega * Omega);
    const double coarse = std::abs(run(0.01, 20, verlet, nullptr).positions[0].x - exact);
    const double fine = std::abs(run(0.005, 40, verlet, nullptr).positions[0].x - exact);
    CHECK_THAT(coarse / fine, WithinAbs(4.0, 0.2));
    // Adaptive sub-steps (ω dt = 0.8: two halves) evaluate it at the half step too.
    DynamicsDef adaptive;
    adaptive.adaptive = true;
    std::vector<double> calls;
    (void)run(0.008, 3, adaptive, &calls);
    REQUIRE(calls.size() == 9);   // per step: start, middle, end
    CHECK(calls[0] == 0.0);
    CHECK_THAT(calls[1], WithinAbs(0.004, 1e-15));
    CHECK_THAT(calls[2], WithinAbs(0.008, 1e-15));
    CHECK_THAT(calls[4], WithinAbs(0.012, 1e-15));
}

TEST_CASE("what a body force captures changes the forces of a running stepper, without rebuilding it", "[stepper][body_force]") {
    // A particle at rest without gravity, pushed by a captured acceleration switched on after step 5.
    auto push = std::make_shared<Vec2>();
    DynamicsDef weightless;
    weightless.gravity = {0.0, 0.0};
    Stepper s = lone_particle({0.5, 0.5}, {0.0, 0.0}, 0.01, weightless,
                              [push](double, std::span<const Vec2>, std::span<Vec2> accelerations) {
                                  for (Vec2& a : accelerations) a += *push;
                              });
    for (int k = 0; k < 5; ++k) REQUIRE(s.step().ok());
    CHECK(s.state().positions[0] == Vec2{0.5, 0.5});
    *push = {0.0, 2.0};
    for (int k = 0; k < 5; ++k) REQUIRE(s.step().ok());
    // Symplectic Euler from rest: y = y0 + a dt² k(k+1)/2 after k steps.
    CHECK_THAT(s.state().positions[0].y, WithinAbs(0.5 + 2.0 * 0.01 * 0.01 * 15.0, 1e-13));
    CHECK(s.state().positions[0].x == 0.5);
}

TEST_CASE("the relative move: neighbours moving apart count, a translation does not", "[stepper][substeps]") {
    // Two cells of the unit box split at x = 0.5: targets 0.5 each, so the cell size is sqrt(0.5).
    const std::vector<Vec2> sites{{0.25, 0.5}, {0.75, 0.5}};
    const std::vector<double> areas{0.5, 0.5};
    DiagramDef box;
    const PowerDiagram diagram = compute_power_diagram(sites, std::vector<double>{0.0, 0.0}, box);
    REQUIRE(diagram.edges.size() == 1);
    const std::vector<Vec2> still{{0.0, 0.0}, {0.0, 0.0}};
    const std::vector<Vec2> apart{{-1.0, 0.0}, {1.0, 0.0}};
    const std::vector<Vec2> along{{0.3, -0.2}, {0.3, -0.2}};
    // τ v + τ² a (Euler), τ v + τ²/2 a (Verlet): here |Δ_0 − Δ_1| = 2τ, or 2τ² for the accelerations.
    const double tau = 0.1, h = std::sqrt(0.5);
    CHECK_THAT(relative_move(diagram, areas, Integrator::euler, tau, apart, still), WithinRel(2.0 * tau / h, 1e-14));
    CHECK_THAT(relative_move(diagram, areas, Integrator::euler, tau, still, apart), WithinRel(2.0 * tau * tau / h, 1e-14));
    CHECK_THAT(relative_move(diagram, areas, Integrator::verlet, tau, still, apart), WithinRel(tau * tau / h, 1e-14));
    CHECK(relative_move(diagram, areas, Integrator::verlet, tau, along, along) == 0.0);
    std::vector<Vec2> moved = sites;
    for (Vec2& p : moved) p += Vec2{0.1, 0.05};
    CHECK(relative_move(diagram, areas, sites, moved) == 0.0);
}

TEST_CASE("adaptive steps take a drop through its impact within the relative move, and resume bit for bit", "[stepper][substeps]") {
    const std::vector<std::string> small{"fluid.0.particles=300", "simulation.adaptive=true",
                                         "simulation.integrator=\"verlet\""};
    const Simulation sim = make_simulation(preset_scene("drop", small));
    Stepper s(sim.stepper, sim.state);
    REQUIRE(s.initial_report().ok());
    int split = 0;
    State halfway;
    for (int k = 1; k <= 170; ++k) {
        const StepReport r = s.step();
        INFO("step " << k << ": " << r.message);
        REQUIRE(r.ok());
        CHECK(s.state().time == k * sim.stepper.dt);
        split += r.profile.substeps > 1;
        // Before the walls the prediction keeps the bound; the floor's mirror can add to it.
        if (s.centre_of_mass().y > 0.4) CHECK(r.profile.max_relative_move <= sim.stepper.max_relative_move * (1.0 + 1e-9));
        if (k == 150) halfway = s.state();
    }
    CHECK(split > 0);                   // the impact was split
    CHECK(s.centre_of_mass().y < 0.3);  // and the drop is on the floor
    // Resumed from the state at step 150 (a dump holds exactly State), it goes on to the same state.
    Stepper resumed(sim.stepper, halfway);
    for (int k = 151; k <= 170; ++k) REQUIRE(resumed.step().ok());
    CHECK(resumed.state() == s.state());
}

TEST_CASE("the predicted warm start begins a free-falling drop's solves closer to the targets", "[stepper][predictor]") {
    const std::vector<std::string> small{"fluid.0.particles=300"};
    const Simulation sim = make_simulation(preset_scene("drop", small));
    double start_error[2] = {0.0, 0.0};
    int evaluations[2] = {0, 0};
    for (const WarmStart warm : {WarmStart::previous, WarmStart::predicted}) {
        StepperDef def = sim.stepper;
        def.warm_start = warm;
        Stepper s(def, sim.state);
        const int which = warm == WarmStart::predicted;
        // The first 40 steps of the fall: the drop moves up to half a cell per step, without touching the floor.
        for (int k = 0; k < 40; ++k) {
            const StepReport r = s.step();
            REQUIRE(r.ok());
            REQUIRE_FALSE(s.solve().start_had_empty_cells);
            start_error[which] += s.solve().error_history.front();
            evaluations[which] += r.profile.evaluations;
        }
    }
    INFO("mean start error: previous " << start_error[0] / 40 << ", predicted " << start_error[1] / 40);
    CHECK(start_error[1] < 0.25 * start_error[0]);
    CHECK(evaluations[1] <= evaluations[0]);
}

TEST_CASE("L-BFGS steps a drop through its impact", "[stepper][lbfgs]") {
    // The impact hides cells at the starts of the solves, which L-BFGS must get past (docs/math.md, (T5)).
    // At the preset's 1000 particles it once ran out of evaluations (benchmarks: lbfgs-simulation).
    const std::vector<std::string> small{"fluid.0.particles=200", "solver.method=lbfgs"};
    const Simulation sim = make_simulation(preset_scene("drop", small));
    Stepper s(sim.stepper, sim.state);
    REQUIRE(s.initial_report().ok());
    bool hidden = false;
    for (int k = 0; k < 170; ++k) {
        const StepReport r = s.step();
        INFO("step " << r.step << ": " << r.message);
        REQUIRE(r.ok());
        hidden = hidden || s.solve().start_had_empty_cells;
    }
    CHECK(hidden);                      // the impact did hide cells
    CHECK(s.centre_of_mass().y < 0.3);  // and the drop is on the floor
}

TEST_CASE("walls mirror the position and reverse the normal velocity times the restitution", "[stepper]") {
    const double dt = 0.01;
    // Heading down fast enough to cross the floor in one step.
    Stepper s = lone_particle({0.5, 0.06}, {0.0, -10.0}, dt);
    REQUIRE(s.step().ok());
    const double v = -10.0 - 9.81 * dt;          // after the velocity update
    const double y = 0.06 + dt * v;              // below the floor
    REQUIRE(y < 0.0);
    CHECK_THAT(s.state().positions[0].y, WithinAbs(-y, 1e-15));
    CHECK_THAT(s.state().velocities[0].y, WithinAbs(-0.5 * v, 1e-12));
}

TEST_CASE("drop: the centre of mass falls and every cell holds its target area every step", "[stepper]") {
    const std::vector<std::string> small{"fluid.0.particles=300"};
    const SceneDef scene = preset_scene("drop", small);
    const Simulation sim = make_simulation(scene);
    Stepper s(sim.stepper, sim.state);
    double previous_height = s.centre_of_mass().y;
    for (int k = 0; k < 30; ++k) {
        // The stepper's solve is always the one at its current positions.
        const OtResult& ot = s.solve();
        REQUIRE(ot.converged());
        CHECK(max_relative_area_error(ot.diagram, s.def().target_areas, true) <= scene.solver.tolerance);
        DiagramDef at_state;
        at_state.box = s.def().box;
        at_state.air_weight = 0.0;
        const PowerDiagram again = compute_power_diagram(s.state().positions, ot.weights, at_state);
        for (std::size_t i = 0; i < again.cells.size(); ++i) REQUIRE(again.cells[i].area == ot.diagram.cells[i].area);
        REQUIRE(s.step().ok());
        const double height = s.centre_of_mass().y;
        if (k >= 2) CHECK(height < previous_height);
        previous_height = height;
    }
}

TEST_CASE("every preset steps at small N", "[stepper]") {
    for (const std::string& name : preset_names()) {
        DYNAMIC_SECTION(name) {
            // Shrunk to keep the test fast (lattices to a count that fills their regions).
            const SceneDef scene = preset_scene(name, test::small_preset_overrides(name, 200));
            const Simulation sim = make_simulation(scene);
            Stepper s(sim.stepper, sim.state);
            for (int k = 0; k < 3; ++k) {
                const StepReport r = s.step();
                INFO(r.message);
                REQUIRE(r.ok());
            }
            const Energies e = s.energies();
            CHECK(std::isfinite(e.total()));
            CHECK(e.potential >= 0.0);
        }
    }
}

TEST_CASE("a step far above the stability limit fails with a reason and keeps a finite state", "[stepper]") {
    const std::vector<std::string> blow_up{"fluid.0.particles=200", "simulation.dt=0.5"};
    const Simulation sim = make_simulation(preset_scene("drop", blow_up));
    Stepper s(sim.stepper, sim.state);
    StepReport r;
    int steps = 0;
    for (; steps < 5 && r.ok(); ++steps) r = s.step();
    CHECK_FALSE(r.ok());
    CHECK_FALSE(r.message.empty());
    // The state stays at the last good step, with the converged solve at it; later steps fail the same way.
    CHECK(s.state().step == steps - 1);
    CHECK(r.step == steps);
    CHECK(s.solve().converged());
    for (const Vec2& p : s.state().positions) CHECK((std::isfinite(p.x) && std::isfinite(p.y)));
    const StepReport again = s.step();
    CHECK_FALSE(again.ok());
    CHECK(s.state().step == steps - 1);
}

TEST_CASE("the same run gives bitwise the same state with 1 and 2 threads", "[stepper]") {
    // 5000 particles: above the size where the diagram runs its parallel loop.
    // max_cfl 0.05: the first steps split into sub-steps, each with its predicted warm start; or the adaptive
    // step with Verlet, at a max_relative_move small enough to split the first steps too.
    const std::vector<std::string> split = GENERATE(values<std::vector<std::string>>(
        {{"simulation.max_cfl=0.05"},
         {"simulation.adaptive=true", "simulation.integrator=\"verlet\"", "simulation.max_relative_move=0.002"}}));
    std::vector<std::string> large{"fluid.0.particles=5000", "initial.relax_iterations=2"};
    large.insert(large.end(), split.begin(), split.end());
    INFO(split.back());
    const Simulation sim = make_simulation(preset_scene("dam-break", large));
    const int default_threads = thread_count();
    int substeps = 0;
    auto run = [&](int threads) {
        set_thread_count(threads);
        Stepper s(sim.stepper, sim.state);
        for (int k = 0; k < 4; ++k) {
            const StepReport r = s.step();
            REQUIRE(r.ok());
            substeps += r.profile.substeps;
        }
        return s.state();
    };
    const State one = run(1);
    const State two = run(2);
    set_thread_count(default_threads);
    CHECK(substeps > 8);
    REQUIRE(one.positions.size() == two.positions.size());
    for (std::size_t i = 0; i < one.positions.size(); ++i) {
        CHECK(one.positions[i] == two.positions[i]);
        CHECK(one.velocities[i] == two.velocities[i]);
        CHECK(one.weights[i] == two.weights[i]);
    }
}

TEST_CASE("the step profile accounts for the solve's phases and its diagrams", "[stepper]") {
    const std::vector<std::string> small{"fluid.0.particles=300"};
    const Simulation sim = make_simulation(preset_scene("dam-break", small));
    Stepper s(sim.stepper, sim.state);
    for (int k = 0; k < 10; ++k) {
        const StepReport r = s.step();
        REQUIRE(r.ok());
        const OtProfile& p = r.profile.solve;
        const double phases = p.start_ms + p.jacobian_ms + p.factorisation_ms + p.linear_solve_ms + p.line_search_ms;
        CHECK(phases <= p.total_ms * (1.0 + 1e-9));
        CHECK(p.total_ms <= r.profile.solve_ms * (1.0 + 1e-9) + 1e-3);
        CHECK(p.diagram_ms <= phases * (1.0 + 1e-9));
        CHECK(p.diagram_ms > 0.0);
        // Every accepted Newton step is one trial diagram plus the rejected ones; the start adds at least one.
        CHECK(s.solve().evaluations >= 1 + s.solve().newton_steps + p.rejected_steps);
    }
}
