// Monaghan's stretching elliptical drop (docs/math.md, (V5)): a disk of radius 1, no gravity, started with
// v = (−A0 x, A0 y), A0 = 100 s⁻¹, stays an ellipse whose semi-axes follow
// dA/dt = A²(a⁴ − R⁴)/(a⁴ + R⁴), da/dt = −aA, ab = R². Semi-axes from the cells' inertia tensor, and the
// fluid fraction inside the drop (the low-pressure artefact, (A1)-(A3)).
#include <cmath>
#include <iostream>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double A0 = 100.0;
constexpr double t_end = 0.0076;

struct Axes {
    double a = 1.0;  // along x (shrinks)
    double b = 1.0;  // along y (stretches)
};

// The exact semi-axes at time t (RK4 on (A, a), 10⁴ steps).
Axes exact_axes(double t) {
    double A = A0, a = 1.0;
    const int steps = 10000;
    const double dt = t / steps;
    const auto rate = [](double A, double a) {
        const double a4 = a * a * a * a;
        return std::pair{A * A * (a4 - 1.0) / (a4 + 1.0), -a * A};
    };
    for (int k = 0; k < steps; ++k) {
        const auto [dA1, da1] = rate(A, a);
        const auto [dA2, da2] = rate(A + 0.5 * dt * dA1, a + 0.5 * dt * da1);
        const auto [dA3, da3] = rate(A + 0.5 * dt * dA2, a + 0.5 * dt * da2);
        const auto [dA4, da4] = rate(A + dt * dA3, a + dt * da3);
        A += dt / 6.0 * (dA1 + 2.0 * dA2 + 2.0 * dA3 + dA4);
        a += dt / 6.0 * (da1 + 2.0 * da2 + 2.0 * da3 + da4);
    }
    return {a, 1.0 / a};
}

std::string drop_text(long particles) {
    return "name = \"elliptical-drop\"\n[box]\nmin = [-3.0, -3.0]\nmax = [3.0, 3.0]\n[simulation]\ngravity = [0.0, 0.0]\n"
           "[[fluid]]\nlayout = \"lattice\"\nvelocity = [\"-100 * x\", \"100 * y\"]\nparticles = " +
           std::to_string(particles) + "\n"
           "region = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 1.0 }]\n";
}

// The disk's hexagonal-lattice count nearest to the target: one that closes a shell (its error says which).
long disk_count(long target) {
    try {
        (void)otfluid::parse_scene(drop_text(target), "elliptical-drop");
        return target;
    } catch (const otfluid::Error& e) {
        const std::string message = e.what();
        return std::stol(message.substr(message.find("try ") + 4));
    }
}

}  // namespace

void case_elliptical_drop(const CaseOptions& options) {
    struct Run {
        long target;
        double epsilon;
        SolveSettings solve;
        std::string series;
    };
    std::vector<Run> runs;
    for (const long n : options.quick ? std::vector<long>{500} : std::vector<long>{500, 2000, 8000, 32000})
        runs.push_back({n, 0.001, {}, "eps=0.001"});
    if (!options.quick) {
        for (const double e : {0.002, 0.0005}) runs.push_back({8000, e, {}, "N=8000"});
        for (const double tolerance : {1e-4, 1e-8}) runs.push_back({2000, 0.001, {tolerance}, "tolerance"});
        runs.push_back({2000, 0.001, {1e-6, otfluid::OtMethod::lbfgs}, "lbfgs"});
    }
    const Axes mid = exact_axes(0.0038), end = exact_axes(t_end);
    Table summary({"series", "particles", "epsilon", "dt", "tolerance", "method", "seconds", "steps", "b_error_mid",
                   "a_error_mid", "b_error_end", "a_error_end", "kinetic_ratio", "min_fluid_fraction", "max_air_pockets",
                   "max_isolated_cells", "status"});
    Table series({"series", "particles", "epsilon", "time", "a", "b", "a_exact", "b_exact", "fluid_fraction",
                  "air_pockets", "isolated_cells"});
    for (const Run& run : runs) {
        const long n = disk_count(run.target);
        otfluid::SceneDef scene = otfluid::parse_scene(drop_text(n), "elliptical-drop");
        scene.simulation.epsilon = run.epsilon;
        scene.simulation.dt = 0.25 * run.epsilon;
        apply(run.solve, scene);
        const otfluid::Simulation simulation = otfluid::make_simulation(scene);
        double kinetic0 = 0.0;
        for (std::size_t i = 0; i < simulation.state.positions.size(); ++i)
            kinetic0 += 0.5 * simulation.stepper.target_areas[i] * otfluid::squared_norm(simulation.state.velocities[i]);
        const long steps = std::lround(t_end / scene.simulation.dt);
        const long mid_step = std::lround(0.0038 / scene.simulation.dt);
        double b_mid = 0, a_mid = 0, b_end = 0, a_end = 0, kinetic_ratio = 1.0, min_fraction = 1.0;
        int max_pockets = 0, max_isolated = 0;
        const RunResult result = run_steps(
            simulation, steps,
            [&](const otfluid::Stepper& stepper) {
                const otfluid::State& state = stepper.state();
                const otfluid::OtResult& ot = stepper.solve();
                const auto [a, b] = semi_axes(fluid_inertia(ot.diagram, state.positions, ot.weights));
                const Axes exact = exact_axes(state.time);
                const otfluid::InteriorAirReport air = otfluid::interior_air(ot.diagram, state.positions, ot.weights);
                min_fraction = std::min(min_fraction, air.fluid_fraction());
                max_pockets = std::max(max_pockets, air.air_pockets);
                max_isolated = std::max(max_isolated, air.isolated_cells);
                kinetic_ratio = stepper.energies().kinetic / kinetic0;
                if (state.step == mid_step) {
                    a_mid = a / mid.a - 1.0;
                    b_mid = b / mid.b - 1.0;
                }
                if (state.step == steps) {
                    a_end = a / end.a - 1.0;
                    b_end = b / end.b - 1.0;
                }
                series.row().add(run.series).add(n).add(run.epsilon).add(state.time).add(a).add(b).add(exact.a)
                    .add(exact.b).add(air.fluid_fraction()).add(air.air_pockets).add(air.isolated_cells);
                return true;
            },
            true);
        summary.row().add(run.series).add(n).add(run.epsilon).add(scene.simulation.dt).add(run.solve.tolerance)
            .add(std::string(otfluid::to_string(run.solve.method))).add(result.seconds).add(result.steps).add(b_mid)
            .add(a_mid).add(b_end).add(a_end).add(kinetic_ratio).add(min_fraction).add(max_pockets).add(max_isolated)
            .add(std::string(otfluid::to_string(result.status)));
        std::cout << "elliptical-drop: N = " << n << " eps = " << run.epsilon << " tol " << run.solve.tolerance << " "
                  << otfluid::to_string(run.solve.method) << ": b " << otfluid::rounded_text(100.0 * b_end, 3)
                  << " %, a " << otfluid::rounded_text(100.0 * a_end, 3) << " % at t = 0.0076; fluid fraction ≥ "
                  << otfluid::rounded_text(min_fraction, 4) << ", " << max_isolated << " isolated cells, "
                  << otfluid::rounded_text(result.seconds, 3) << " s" << (result.ok() ? "" : " " + result.message)
                  << std::endl;
    }
    summary.write(options.out / "elliptical_drop.csv");
    series.write(options.out / "elliptical_drop_series.csv");
}

}  // namespace otfluid_validate
