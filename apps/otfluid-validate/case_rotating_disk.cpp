// A disk in rigid rotation, u = Ω (−y, x), no gravity (docs/validation.md, "Rotating disk"): the pressure it
// needs, p = ρ Ω² (r² − R²) / 2, is negative inside (tension), which the partial transport's free surface
// cannot hold (cells only push). Run with and without the pressurised start (docs/math.md (I6)): how far
// the start's fixed point gets, the springs' first acceleration against the centripetal −Ω² x, and the
// spread of the disk, the ratio r_g²(t) / r_g²(0) of its radius of gyration (rigid rotation: 1; free flight
// of every particle: 1 + Ω² t²).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double disk_radius = 0.3;
constexpr double spin = 1.0;   // Ω, s⁻¹

std::string rotating_disk_text(long particles, const std::string& pressure) {
    return disk_flow_text("rotating-disk", "[\"-1.0 * y\", \"1.0 * x\"]", particles, pressure);
}

long rotating_disk_count(long target) {
    return nearest_lattice_count([](long n) { return rotating_disk_text(n, "none"); }, "rotating-disk", target);
}

}  // namespace

void case_rotating_disk(const CaseOptions& options) {
    struct Run {
        long target;
        double h_over_epsilon;
        std::string pressure;
    };
    std::vector<Run> runs;
    for (const long n : options.quick ? std::vector<long>{500} : std::vector<long>{500, 2000})
        for (const double ratio : {0.3, 0.6})
            for (const char* pressure : {"none", "flow"}) runs.push_back({n, ratio, pressure});
    Table summary({"pressure", "particles", "epsilon", "h_over_epsilon", "setup_seconds", "seconds", "steps",
                   "setup_warning", "initial_accel_error_max", "initial_accel_error_rms", "initial_min_fluid_fraction",
                   "spread_end", "spread_ballistic_end", "min_fluid_fraction", "status"});
    Table series({"pressure", "particles", "h_over_epsilon", "time", "spread", "kinetic", "fluid_fraction"});
    const double R = disk_radius, W = spin;
    for (const Run& run : runs) {
        const long n = rotating_disk_count(run.target);
        otfluid::SceneDef scene = otfluid::parse_scene(rotating_disk_text(n, run.pressure), "rotating-disk");
        const double h = std::sqrt(std::numbers::pi * R * R / static_cast<double>(n));
        scene.simulation.epsilon = h / run.h_over_epsilon;
        scene.simulation.dt = 0.25 * scene.simulation.epsilon;
        double setup_seconds = 0.0;
        const otfluid::Simulation simulation = timed_simulation(scene, setup_seconds);
        const double t_end = 1.0 / W;
        const long steps = std::lround(t_end / scene.simulation.dt);
        const double eps2 = scene.simulation.epsilon * scene.simulation.epsilon;
        double gyration0 = 0.0, spread_end = 0.0, accel_max = 0.0, accel_rms = 0.0, min_fraction = 1.0,
               initial_fraction = 1.0;
        const RunResult result = run_steps(
            simulation, steps,
            [&](const otfluid::Stepper& stepper) {
                const otfluid::State& state = stepper.state();
                const otfluid::OtResult& ot = stepper.solve();
                const Inertia inertia = fluid_inertia(ot.diagram, state.positions, ot.weights);
                const double gyration = inertia.xx + inertia.yy;
                const otfluid::InteriorAirReport air = otfluid::interior_air(ot.diagram, state.positions, ot.weights);
                min_fraction = std::min(min_fraction, air.fluid_fraction());
                if (state.step == 0) {
                    gyration0 = gyration;
                    initial_fraction = air.fluid_fraction();
                    double sum = 0.0;
                    for (std::size_t i = 0; i < state.positions.size(); ++i) {
                        const otfluid::Vec2 spring = (ot.diagram.cells[i].centroid - state.positions[i]) / eps2;
                        const double error = otfluid::norm(spring + W * W * state.positions[i]) / (W * W * R);
                        accel_max = std::max(accel_max, error);
                        sum += error * error;
                    }
                    accel_rms = std::sqrt(sum / static_cast<double>(state.positions.size()));
                }
                const double spread = gyration / gyration0;
                if (state.step == steps) spread_end = spread;
                series.row().add(run.pressure).add(n).add(run.h_over_epsilon).add(state.time).add(spread)
                    .add(stepper.energies().kinetic).add(air.fluid_fraction());
                return true;
            },
            true);
        const double ballistic = 1.0 + W * W * t_end * t_end;
        summary.row().add(run.pressure).add(n).add(scene.simulation.epsilon).add(run.h_over_epsilon).add(setup_seconds)
            .add(result.seconds).add(result.steps).add(simulation.setup.warning).add(accel_max).add(accel_rms)
            .add(initial_fraction).add(spread_end).add(ballistic).add(min_fraction)
            .add(std::string(otfluid::to_string(result.status)));
        std::cout << "rotating-disk: pressure " << run.pressure << " N = " << n << " h/eps = " << run.h_over_epsilon
                  << ": r_g²(Ω t = 1)/r_g²(0) = " << otfluid::rounded_text(spread_end, 4) << " (rigid 1, free flight "
                  << otfluid::rounded_text(ballistic, 3) << "); initial acceleration error max "
                  << otfluid::rounded_text(accel_max, 3) << " rms " << otfluid::rounded_text(accel_rms, 3)
                  << " of Ω² R; fluid fraction at t = 0 " << otfluid::rounded_text(initial_fraction, 4) << ", min "
                  << otfluid::rounded_text(min_fraction, 4) << "; set-up " << otfluid::rounded_text(setup_seconds, 3)
                  << " s, run " << otfluid::rounded_text(result.seconds, 3) << " s"
                  << (simulation.setup.warning.empty() ? "" : "; " + simulation.setup.warning)
                  << (result.ok() ? "" : " " + result.message) << std::endl;
    }
    summary.write(options.out / "rotating_disk.csv");
    series.write(options.out / "rotating_disk_series.csv");
}

}  // namespace otfluid_validate
