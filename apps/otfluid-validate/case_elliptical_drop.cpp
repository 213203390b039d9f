// Monaghan's stretching elliptical drop (docs/math.md, (V5)): a disk of radius 1, no gravity, started with
// v = (−A0 x, A0 y), A0 = 100 s⁻¹, stays an ellipse whose semi-axes follow
// dA/dt = A²(a⁴ − R⁴)/(a⁴ + R⁴), da/dt = −aA, ab = R². Semi-axes from the cells' inertia tensor, and the
// fluid fraction inside the drop (the low-pressure artefact, (A1)-(A3)). case_pressurised_drop: the issue's
// drop (R = 0.3, A0 = 1 s⁻¹, to A0 t = 1) with and without the pressurised start of docs/math.md (I6).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

long nearest_lattice_count(const std::function<std::string(long)>& scene_text, const std::string& name, long target) {
    try {
        (void)otfluid::parse_scene(scene_text(target), name);
        return target;
    } catch (const otfluid::Error& e) {
        const std::string message = e.what();
        return std::stol(message.substr(message.find("try ") + 4));
    }
}

std::string disk_flow_text(const std::string& name, const std::string& velocity, long particles,
                           const std::string& pressure) {
    return "name = \"" + name + "\"\n[box]\nmin = [-0.9, -0.9]\nmax = [0.9, 0.9]\n[simulation]\n"
           "gravity = [0.0, 0.0]\n[initial]\npressure = \"" + pressure + "\"\n"
           "[[fluid]]\nlayout = \"lattice\"\nvelocity = " + velocity + "\nparticles = " + std::to_string(particles) +
           "\nregion = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 0.3 }]\n";
}

namespace {

constexpr double A0 = 100.0;
constexpr double t_end = 0.0076;

struct Axes {
    double a = 1.0;  // along x (shrinks)
    double b = 1.0;  // along y (stretches)
};

// The drop of radius 1 started at rate A_start, at time t: {A, a} by RK4 on (A, a), 10⁴ steps.
std::pair<double, double> drop_ode(double A_start, double t) {
    double A = A_start, a = 1.0;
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
    return {A, a};
}

// The exact semi-axes at time t.
Axes exact_axes(double t) {
    const double a = drop_ode(A0, t).second;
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
    return nearest_lattice_count([](long n) { return drop_text(n); }, "elliptical-drop", target);
}

// The exact drop of radius R started at rate A0, in τ = A0 t and lengths over R: {A/A0, a/R}.
std::pair<double, double> scaled_drop(double tau) { return drop_ode(1.0, tau); }

// The drop: radius 0.3 in a box three radii wide each side, u = A0 (−x, y), A0 = 1, density 1.
constexpr double drop_radius = 0.3;
constexpr double drop_rate = 1.0;
std::string pressurised_drop_text(long particles, const std::string& pressure) {
    return disk_flow_text("pressurised-drop", "[\"-1.0 * x\", \"1.0 * y\"]", particles, pressure);
}
long pressurised_drop_count(long target) {
    return nearest_lattice_count([](long n) { return pressurised_drop_text(n, "none"); }, "pressurised-drop", target);
}

}  // namespace

void case_pressurised_drop(const CaseOptions& options) {
    // h/ε = 0.3 and 0.6 at each N (the two regimes), each with and without the pressurised start.
    struct Run {
        long target;
        double h_over_epsilon;
        std::string pressure;
    };
    std::vector<Run> runs;
    const std::vector<long> targets = options.quick ? std::vector<long>{500} : std::vector<long>{500, 2000, 8000};
    for (const long n : targets)
        for (const double ratio : {0.15, 0.3, 0.6})
            for (const char* pressure : {"none", "flow"}) runs.push_back({n, ratio, pressure});
    Table summary({"pressure", "particles", "epsilon", "h_over_epsilon", "dt", "setup_seconds", "seconds", "steps",
                   "start_iterations", "setup_warning", "initial_accel_error_max", "initial_accel_error_rms",
                   "kinetic_rate_first_step", "kinetic_burst", "kinetic_drift_end", "a_error", "b_error", "area_error",
                   "site_area_error", "min_fluid_fraction", "status"});
    Table series({"pressure", "particles", "h_over_epsilon", "time", "a", "b", "a_exact", "b_exact", "kinetic",
                  "kinetic_exact", "fluid_fraction"});
    const double R = drop_radius, A0 = drop_rate;
    for (const Run& run : runs) {
        const long n = pressurised_drop_count(run.target);
        otfluid::SceneDef scene = otfluid::parse_scene(pressurised_drop_text(n, run.pressure), "pressurised-drop");
        const double h = std::sqrt(std::numbers::pi * R * R / static_cast<double>(n));
        scene.simulation.epsilon = h / run.h_over_epsilon;
        scene.simulation.dt = 0.25 * scene.simulation.epsilon;   // ω dt = 0.25 at ρ = 1
        double setup_seconds = 0.0;
        const otfluid::Simulation simulation = timed_simulation(scene, setup_seconds);
        const double t_end = 1.0 / A0;
        const long steps = std::lround(t_end / scene.simulation.dt);
        const double eps2 = scene.simulation.epsilon * scene.simulation.epsilon;
        // The exact kinetic energy is constant (no work at p = 0 on the surface): the discrete one against
        // its start, over the first spring period 2π ε √ρ (a burst) and at the end (a drift).
        const double spring_period = 2.0 * std::numbers::pi * scene.simulation.epsilon;
        double kinetic0 = 0.0, kinetic_rate = 0.0, kinetic_burst = 0.0, kinetic_drift = 0.0, site_area0 = 0.0;
        double accel_max = 0.0, accel_rms = 0.0, min_fraction = 1.0;
        double a_error = 0.0, b_error = 0.0, area_error = 0.0, site_area_error = 0.0;
        const RunResult result = run_steps(
            simulation, steps,
            [&](const otfluid::Stepper& stepper) {
                const otfluid::State& state = stepper.state();
                const otfluid::OtResult& ot = stepper.solve();
                if (state.step == 0) {
                    // The springs' acceleration (c − x)/(ε² ρ) against the flow's A0² x (ρ = 1).
                    double sum = 0.0;
                    for (std::size_t i = 0; i < state.positions.size(); ++i) {
                        const otfluid::Vec2 spring = (ot.diagram.cells[i].centroid - state.positions[i]) / eps2;
                        const double error = otfluid::norm(spring - A0 * A0 * state.positions[i]) / (A0 * A0 * R);
                        accel_max = std::max(accel_max, error);
                        sum += error * error;
                    }
                    accel_rms = std::sqrt(sum / static_cast<double>(state.positions.size()));
                }
                const auto [a, b] = semi_axes(fluid_inertia(ot.diagram, state.positions, ot.weights));
                const auto [rate, a_scaled] = scaled_drop(A0 * state.time);
                const double a_exact = R * a_scaled, b_exact = R / a_scaled, A = A0 * rate;
                // E = ρ/2 ∫ A² |x|² over the ellipse = ρ π A² a b (a² + b²) / 8.
                const double kinetic_exact = std::numbers::pi * A * A * a_exact * b_exact *
                                             (a_exact * a_exact + b_exact * b_exact) / 8.0;
                const double kinetic = stepper.energies().kinetic;
                if (state.step == 0) kinetic0 = kinetic;
                if (state.step == 1) kinetic_rate = (kinetic - kinetic0) / (scene.simulation.dt * A0 * kinetic0);
                if (state.time <= spring_period)
                    kinetic_burst = std::max(kinetic_burst, std::abs(kinetic / kinetic0 - 1.0));
                kinetic_drift = kinetic / kinetic0 - 1.0;
                // The area the sites span, from their own second moments (blind to air between the cells),
                // against its start (a lattice's sites span a little less than its cells).
                Inertia sites;
                const double count = static_cast<double>(state.positions.size());
                for (const otfluid::Vec2& x : state.positions) sites.centroid += x / count;
                for (const otfluid::Vec2& x : state.positions) {
                    const otfluid::Vec2 d = x - sites.centroid;
                    sites.xx += d.x * d.x / count;
                    sites.yy += d.y * d.y / count;
                    sites.xy += d.x * d.y / count;
                }
                const auto [a_sites, b_sites] = semi_axes(sites);
                if (state.step == 0) site_area0 = a_sites * b_sites;
                const otfluid::InteriorAirReport air = otfluid::interior_air(ot.diagram, state.positions, ot.weights);
                min_fraction = std::min(min_fraction, air.fluid_fraction());
                if (state.step == steps) {
                    a_error = a / a_exact - 1.0;
                    b_error = b / b_exact - 1.0;
                    area_error = a * b / (R * R) - 1.0;
                    site_area_error = a_sites * b_sites / site_area0 - 1.0;
                }
                series.row().add(run.pressure).add(n).add(run.h_over_epsilon).add(state.time).add(a).add(b)
                    .add(a_exact).add(b_exact).add(kinetic).add(kinetic_exact).add(air.fluid_fraction());
                return true;
            },
            true);
        summary.row().add(run.pressure).add(n).add(scene.simulation.epsilon).add(run.h_over_epsilon)
            .add(scene.simulation.dt).add(setup_seconds).add(result.seconds).add(result.steps)
            .add(simulation.setup.settle_iterations).add(simulation.setup.warning).add(accel_max).add(accel_rms)
            .add(kinetic_rate).add(kinetic_burst).add(kinetic_drift).add(a_error).add(b_error).add(area_error)
            .add(site_area_error).add(min_fraction)
            .add(std::string(otfluid::to_string(result.status)));
        std::cout << "pressurised-drop: pressure " << run.pressure << " N = " << n << " h/eps = " << run.h_over_epsilon
                  << ": a·b/R² − 1 = " << otfluid::rounded_text(100.0 * area_error, 3) << " %, b "
                  << otfluid::rounded_text(100.0 * b_error, 3) << " %, a " << otfluid::rounded_text(100.0 * a_error, 3)
                  << " % at A0 t = 1 (sites' a·b " << otfluid::rounded_text(100.0 * site_area_error, 3)
                  << " %); E_kin: dE/dt / (A0 E) = " << otfluid::rounded_text(kinetic_rate, 3) << " at step 1, within "
                  << otfluid::rounded_text(100.0 * kinetic_burst, 3) << " % over a spring period, "
                  << otfluid::rounded_text(100.0 * kinetic_drift, 3) << " % at the end; initial acceleration error max " << otfluid::rounded_text(accel_max, 3) << " rms "
                  << otfluid::rounded_text(accel_rms, 3) << " of A0² R; set-up "
                  << otfluid::rounded_text(setup_seconds, 3) << " s (" << simulation.setup.settle_iterations
                  << " iterations), run " << otfluid::rounded_text(result.seconds, 3)
                  << " s" << (simulation.setup.warning.empty() ? "" : "; " + simulation.setup.warning)
                  << (result.ok() ? "" : " " + result.message) << std::endl;
    }
    summary.write(options.out / "pressurised_drop.csv");
    series.write(options.out / "pressurised_drop_series.csv");
}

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
