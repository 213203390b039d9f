// The Taylor–Green (Beltrami) steady flow in the unit square, Gallouët & Mérigot (2018)'s first test
// (docs/math.md, (V3)): u = (sin πx cos πy, −cos πx sin πy), no gravity, no air, the particles on a
// hexagonal lattice with the exact velocity. At t = 1: kinetic energy kept, and positions and velocities
// against the exact flow map (RK4).
#include <cmath>
#include <iostream>

#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

namespace {

Vec2 flow(Vec2 p) {
    return {std::sin(M_PI * p.x) * std::cos(M_PI * p.y), -std::cos(M_PI * p.x) * std::sin(M_PI * p.y)};
}

// The exact flow map over time t: RK4 with 500 steps per unit time (error ~1e-11).
Vec2 flow_map(Vec2 p, double t) {
    const int steps = std::max(1, static_cast<int>(std::ceil(500.0 * t)));
    const double dt = t / steps;
    for (int k = 0; k < steps; ++k) {
        const Vec2 k1 = flow(p), k2 = flow(p + 0.5 * dt * k1), k3 = flow(p + 0.5 * dt * k2), k4 = flow(p + dt * k3);
        p += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    return p;
}

otfluid::SceneDef vortex_scene(long particles, double epsilon) {
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"taylor-green\"\n[simulation]\ngravity = [0.0, 0.0]\n[[fluid]]\nlayout = \"lattice\"\nparticles = " +
            std::to_string(particles) + "\n"
        "velocity = [\"sin(pi * x) * cos(pi * y)\", \"-cos(pi * x) * sin(pi * y)\"]\n"
        "region = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 1.0] }]\n",
        "taylor-green");
    scene.simulation.epsilon = epsilon;
    scene.simulation.dt = 0.2 * epsilon;  // ω dt = 0.2
    return scene;
}

}  // namespace

void case_taylor_green(const CaseOptions& options) {
    struct Run {
        long target;
        double epsilon;   // 0: GM's scaling ε² = 0.3 h (ε = 0.1 at N = 900)
        SolveSettings solve;
        std::string series;  // which convergence study it belongs to
    };
    std::vector<Run> runs;
    for (const long n : options.quick ? std::vector<long>{400} : std::vector<long>{400, 900, 1600, 6400, 25600})
        runs.push_back({n, 0.0, {}, "eps2=0.3h"});
    if (!options.quick) {
        for (const long n : {400, 1600, 6400, 25600}) runs.push_back({n, 0.1, {}, "eps=0.1"});
        for (const double e : {0.2, 0.05, 0.025}) runs.push_back({6400, e, {}, "N=6400"});
        for (const double tolerance : {1e-4, 1e-8}) runs.push_back({1600, 0.0, {tolerance}, "tolerance"});
        runs.push_back({1600, 0.0, {1e-6, otfluid::OtMethod::lbfgs}, "lbfgs"});
    }
    const double t_end = 1.0;
    Table summary({"series", "particles", "epsilon", "dt", "tolerance", "method", "seconds", "steps", "kinetic_ratio",
                   "position_error", "velocity_error", "status"});
    Table history({"series", "particles", "epsilon", "time", "kinetic_ratio", "position_error"});
    for (const Run& run : runs) {
        const long n = hexagonal_count(1.0, 1.0, run.target);
        const double h = 1.0 / std::sqrt(static_cast<double>(n));
        const double epsilon = run.epsilon > 0.0 ? run.epsilon : std::sqrt(0.3 * h);
        otfluid::SceneDef scene = vortex_scene(n, epsilon);
        apply(run.solve, scene);
        const otfluid::Simulation simulation = otfluid::make_simulation(scene);
        const std::vector<Vec2> start = simulation.state.positions;
        const double lambda = simulation.stepper.target_areas[0];
        double kinetic0 = 0.0;
        for (const Vec2 v : simulation.state.velocities) kinetic0 += 0.5 * lambda * otfluid::squared_norm(v);
        const long steps = std::lround(t_end / scene.simulation.dt);
        const long every = std::max(1L, steps / 20);
        double kinetic_ratio = 1.0, position_error = 0.0, velocity_error = 0.0;
        std::vector<Vec2> exact = start;  // the flow map at exact_time, advanced checkpoint by checkpoint
        double exact_time = 0.0;
        const RunResult result = run_steps(simulation, steps, [&](const otfluid::Stepper& stepper) {
            const otfluid::State& state = stepper.state();
            kinetic_ratio = stepper.energies().kinetic / kinetic0;
            const bool last = state.step == steps;
            if (state.step % every != 0 && !last) return true;
            double ex = 0.0, ev = 0.0;
            for (std::size_t i = 0; i < start.size(); ++i) {
                exact[i] = flow_map(exact[i], state.time - exact_time);
                ex += lambda * otfluid::squared_norm(state.positions[i] - exact[i]);
                ev += lambda * otfluid::squared_norm(state.velocities[i] - flow(state.positions[i]));
            }
            exact_time = state.time;
            position_error = std::sqrt(ex);
            velocity_error = std::sqrt(ev);
            history.row().add(run.series).add(n).add(epsilon).add(state.time).add(kinetic_ratio).add(position_error);
            return true;
        });
        summary.row().add(run.series).add(n).add(epsilon).add(scene.simulation.dt).add(run.solve.tolerance)
            .add(std::string(otfluid::to_string(run.solve.method))).add(result.seconds).add(result.steps)
            .add(kinetic_ratio).add(position_error).add(velocity_error).add(std::string(otfluid::to_string(result.status)));
        std::cout << "taylor-green: N = " << n << " eps = " << otfluid::rounded_text(epsilon, 3) << " tol "
                  << run.solve.tolerance << " " << otfluid::to_string(run.solve.method) << ": KE kept "
                  << otfluid::rounded_text(kinetic_ratio, 4) << ", position error " << otfluid::rounded_text(position_error, 3)
                  << ", velocity error " << otfluid::rounded_text(velocity_error, 3) << ", "
                  << otfluid::rounded_text(result.seconds, 3) << " s" << (result.ok() ? "" : " " + result.message)
                  << std::endl;
    }
    summary.write(options.out / "taylor_green.csv");
    history.write(options.out / "taylor_green_series.csv");
}

}  // namespace otfluid_validate
