// The drop's free fall against the discrete closed form (docs/math.md, (V1)): the centre of mass of a drop
// in the air follows symplectic Euler under g exactly, up to the solver's area error, whatever the motion
// inside; and the interior air that opens in it at zero pressure (docs/math.md, (A1)-(A3)).
#include <cmath>
#include <iostream>

#include "otfluid/diagnostics.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

namespace {

constexpr double g = 9.81;
constexpr double radius = 0.15;
constexpr Vec2 centre{0.5, 0.8};
constexpr double t_end = 0.3;   // the drop's bottom falls 0.44 of its 0.65 above the floor

}  // namespace

otfluid::SceneDef free_fall_scene(long particles, double softness) {
    const double h = std::sqrt(M_PI * radius * radius / static_cast<double>(particles));
    const double epsilon = epsilon_for(softness, h, 1.0, g);
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"free-fall\"\n[[fluid]]\nregion = [{ shape = \"disk\", centre = [0.5, 0.8], radius = 0.15 }]\n",
        "free-fall");
    scene.fluids[0].particles = static_cast<int>(particles);
    scene.simulation.epsilon = epsilon;
    scene.simulation.dt = 0.25 * epsilon;  // ω dt = 0.25
    return scene;
}

void case_free_fall(const CaseOptions& options) {
    struct Run {
        long particles;
        SolveSettings solve;
    };
    std::vector<Run> runs;
    for (const long n : options.quick ? std::vector<long>{250} : std::vector<long>{250, 1000, 4000}) runs.push_back({n, {}});
    if (!options.quick) {
        for (const double tolerance : {1e-4, 1e-8}) runs.push_back({1000, {tolerance}});
        runs.push_back({1000, {1e-6, otfluid::OtMethod::lbfgs}});
        runs.push_back({1000, {1e-6, otfluid::OtMethod::newton, otfluid::DiagramBackend::clipper}});
    }
    Table summary({"particles", "epsilon", "dt", "tolerance", "method", "backend", "seconds", "steps", "com_error",
                   "velocity_error", "angular_momentum_error", "min_fluid_fraction", "max_air_pockets",
                   "max_isolated_cells", "status"});
    Table series({"particles", "tolerance", "method", "backend", "time", "com_error", "fluid_fraction", "air_pockets",
                  "isolated_cells"});
    for (const Run& run : runs) {
        otfluid::SceneDef scene = free_fall_scene(run.particles, 0.1);
        apply(run.solve, scene);
        const otfluid::Simulation simulation = otfluid::make_simulation(scene);
        const double dt = scene.simulation.dt;
        double mass = 0.0;
        for (const double a : simulation.stepper.target_areas) mass += a;
        Vec2 x0;
        for (std::size_t i = 0; i < simulation.state.positions.size(); ++i)
            x0 += simulation.stepper.target_areas[i] / mass * simulation.state.positions[i];
        double com_error = 0.0, velocity_error = 0.0, angular_error = 0.0, min_fraction = 1.0;
        int max_pockets = 0, max_isolated = 0;
        double angular_expected = 0.0;  // L_{k+1} = L_k + dt M X_k × g (V1)
        Vec2 previous_com = x0;
        const long steps = std::lround(t_end / dt);
        const RunResult result = run_steps(
            simulation, steps,
            [&](const otfluid::Stepper& stepper) {
                const otfluid::State& state = stepper.state();
                const double k = static_cast<double>(state.step);
                Vec2 com, velocity;
                double angular = 0.0;
                for (std::size_t i = 0; i < state.positions.size(); ++i) {
                    const double m = stepper.mass_of(i);
                    com += m / mass * state.positions[i];
                    velocity += m / mass * state.velocities[i];
                    angular += m * otfluid::cross(state.positions[i], state.velocities[i]);
                }
                if (state.step > 0) {
                    angular_expected += dt * mass * otfluid::cross(previous_com, Vec2{0.0, -g});
                    const Vec2 closed{x0.x, x0.y - g * dt * dt * k * (k + 1.0) / 2.0};
                    const double fall = g * state.time * state.time / 2.0;
                    com_error = std::max(com_error, otfluid::norm(com - closed) / fall);
                    velocity_error = std::max(velocity_error, std::abs(velocity.y + g * state.time) / (g * state.time) +
                                                                  std::abs(velocity.x) / (g * state.time));
                    angular_error = std::max(angular_error, std::abs(angular - angular_expected) /
                                                                (mass * otfluid::norm(x0) * g * state.time));
                }
                previous_com = com;
                const otfluid::InteriorAirReport air =
                    otfluid::interior_air(stepper.solve().diagram, state.positions, stepper.solve().weights);
                min_fraction = std::min(min_fraction, air.fluid_fraction());
                max_pockets = std::max(max_pockets, air.air_pockets);
                max_isolated = std::max(max_isolated, air.isolated_cells);
                series.row().add(run.particles).add(run.solve.tolerance).add(std::string(otfluid::to_string(run.solve.method)))
                    .add(std::string(otfluid::to_string(run.solve.backend))).add(state.time).add(state.step > 0 ? com_error : 0.0)
                    .add(air.fluid_fraction()).add(air.air_pockets).add(air.isolated_cells);
                return true;
            },
            true);
        summary.row().add(run.particles).add(scene.simulation.epsilon).add(dt).add(run.solve.tolerance)
            .add(std::string(otfluid::to_string(run.solve.method))).add(std::string(otfluid::to_string(run.solve.backend)))
            .add(result.seconds).add(result.steps).add(com_error).add(velocity_error).add(angular_error).add(min_fraction)
            .add(max_pockets).add(max_isolated).add(std::string(otfluid::to_string(result.status)));
        std::cout << "free-fall: N = " << run.particles << " tol " << run.solve.tolerance << " "
                  << otfluid::to_string(run.solve.method) << "/" << otfluid::to_string(run.solve.backend) << ": centre of mass "
                  << otfluid::rounded_text(com_error, 3) << ", velocity " << otfluid::rounded_text(velocity_error, 3)
                  << ", L " << otfluid::rounded_text(angular_error, 3) << ", fluid fraction ≥ "
                  << otfluid::rounded_text(min_fraction, 4) << ", " << otfluid::rounded_text(result.seconds, 3) << " s"
                  << (result.ok() ? "" : " " + result.message) << std::endl;
    }
    summary.write(options.out / "free_fall.csv");
    series.write(options.out / "free_fall_series.csv");
}

}  // namespace otfluid_validate
