// Archimedes (docs/math.md, (V7)): a block held fixed under water. The force of the fluid on it,
// ∫ p n ds over its boundary (the obstacle probe, (O3)), is ρ|g|A upward in the fluid at rest, whatever its
// shape. The particles start from the relaxed layout around the block and are never exactly at rest, so
// the force is averaged over the run after its first quarter; its spread is reported beside the mean.
#include <cmath>
#include <iostream>

#include "otfluid/format.hpp"
#include "otfluid/probes.hpp"
#include "validate.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

namespace {

constexpr double g = 9.81;
constexpr double depth = 0.5;
const otfluid::Box block{{0.4, 0.2}, {0.6, 0.3}};

// Water of depth 0.5 in the unit box around the block, as four rectangles (a region cannot hold a hole),
// ε of softness S, ω dt = 0.25.
otfluid::SceneDef archimedes_scene(long particles, double softness, const std::string& pressure) {
    const std::string rectangle = "{ shape = \"rectangle\", min = [";
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"archimedes\"\n[simulation]\nsoftness = " + otfluid::format_double(softness) +
            "\nrestitution = 0.0\n[initial]\nrelax_iterations = 50\npressure = \"" + pressure + "\"\n[[fluid]]\nparticles = " +
            std::to_string(particles) + "\nregion = [" + rectangle + "0.0, 0.0], max = [1.0, 0.2] }, " + rectangle +
            "0.0, 0.2], max = [0.4, 0.3] }, " + rectangle + "0.6, 0.2], max = [1.0, 0.3] }, " + rectangle +
            "0.0, 0.3], max = [1.0, 0.5] }]\n[[obstacle]]\nshape = \"rectangle\"\nmin = [0.4, 0.2]\nmax = [0.6, 0.3]\n",
        "archimedes");
    scene.simulation.dt = 0.25 * scene.simulation.epsilon;
    return scene;
}

}  // namespace

void case_archimedes(const CaseOptions& options) {
    const double buoyancy = g * block.area();   // ρ = 1
    const double duration = options.quick ? 0.1 : 1.0;
    Table summary({"start", "particles", "softness", "epsilon", "dt", "duration", "setup_seconds", "seconds", "force_x",
                   "force_y", "force_y_error", "force_x_relative", "force_y_spread", "kinetic_ratio", "status"});
    Table series({"start", "particles", "time", "force_x", "force_y"});
    // "none": the relaxed layout at zero pressure, which falls onto the block and rings; "flow": settled to
    // its hydrostatic rest among the obstacles first (docs/math.md (I7)).
    struct Run {
        long particles;
        std::string start;
    };
    const std::vector<Run> runs = options.quick ? std::vector<Run>{{400, "flow"}}
                                                : std::vector<Run>{{500, "none"}, {500, "flow"}, {2000, "none"},
                                                                   {2000, "flow"}, {8000, "none"}, {8000, "flow"}};
    for (const auto& [n, start] : runs) {
        const double softness = 0.1;
        const otfluid::SceneDef scene = archimedes_scene(n, softness, start);
        double setup = 0.0;
        const otfluid::Simulation simulation = timed_simulation(scene, setup);
        const long steps = std::lround(duration / scene.simulation.dt);
        double sum_x = 0.0, sum_y = 0.0, sum_y2 = 0.0, kinetic = 0.0, potential = 1.0;
        long samples = 0;
        const RunResult result = run_steps(simulation, steps, [&](const otfluid::Stepper& stepper) {
            const Vec2 force = otfluid::obstacle_force(stepper.def(), stepper.solve(), 0);
            const double t = stepper.state().time;
            series.row().add(start).add(n).add(t).add(force.x).add(force.y);
            if (t >= 0.25 * duration) {
                sum_x += force.x;
                sum_y += force.y;
                sum_y2 += force.y * force.y;
                ++samples;
            }
            const otfluid::Energies energies = stepper.energies();
            kinetic = energies.kinetic;
            potential = energies.potential;
            return true;
        });
        const double mean_x = sum_x / static_cast<double>(std::max(samples, 1L));
        const double mean_y = sum_y / static_cast<double>(std::max(samples, 1L));
        const double spread = std::sqrt(std::max(sum_y2 / static_cast<double>(std::max(samples, 1L)) - mean_y * mean_y, 0.0));
        summary.row().add(start).add(n).add(softness).add(scene.simulation.epsilon).add(scene.simulation.dt).add(duration)
            .add(setup).add(result.seconds).add(mean_x).add(mean_y).add(mean_y / buoyancy - 1.0).add(mean_x / buoyancy)
            .add(spread / buoyancy).add(kinetic / potential).add(std::string(otfluid::to_string(result.status)));
        std::cout << "archimedes: " << start << " start, N = " << n << ": mean force (" << otfluid::rounded_text(mean_x, 3) << ", "
                  << otfluid::rounded_text(mean_y, 4) << ") against (0, " << otfluid::rounded_text(buoyancy, 4)
                  << "), error " << otfluid::rounded_text(100.0 * (mean_y / buoyancy - 1.0), 3) << " %, spread "
                  << otfluid::rounded_text(100.0 * spread / buoyancy, 3) << " % (" << otfluid::rounded_text(setup, 3)
                  << " s set-up, " << otfluid::rounded_text(result.seconds, 3) << " s)" << std::endl;
    }
    summary.write(options.out / "archimedes.csv");
    series.write(options.out / "archimedes_series.csv");
}

}  // namespace otfluid_validate
