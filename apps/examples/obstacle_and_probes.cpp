// A scene built in code: the dam break with a block on the floor in the water's way, and two probes (the
// front along x and the force on the block), stepped by the library; the same scene as docs/tutorial.md's
// TOML, without a file.
#include <cmath>
#include <cstdio>
#include <otfluid/otfluid.hpp>

int main() {
    otfluid::SceneDef scene = otfluid::preset_scene("dam-break");
    otfluid::Shape block;
    block.kind = otfluid::Shape::Kind::rectangle;
    block.rectangle = otfluid::Box{{0.6, 0.0}, {0.66, 0.12}};
    scene.obstacles.push_back(block);
    otfluid::ProbeDef front;                              // max over particles of x + h/2
    front.name = "front";
    otfluid::ProbeDef force;                              // ∫ p n ds over the block's wet boundary
    force.kind = otfluid::ProbeKind::obstacle_force;
    force.name = "block";
    force.obstacle = 0;
    scene.probes = {front, force};
    otfluid::validate_scene(scene);                       // otfluid::Error naming the field on a bad scene

    const otfluid::Simulation simulation = otfluid::make_simulation(scene);
    otfluid::Stepper stepper(simulation.stepper, simulation.state);
    const otfluid::Obstacle obstacle = otfluid::obstacle_of(block);
    for (int k = 1; k <= 60; ++k) {
        const otfluid::StepReport report = stepper.step();
        if (!report.ok()) {
            std::printf("step %ld failed: %s\n", report.step, report.message.c_str());
            return 1;
        }
        for (const otfluid::Vec2 p : stepper.state().positions)
            if (obstacle.contains(p)) {
                std::printf("step %d: a particle is inside the block at (%g, %g)\n", k, p.x, p.y);
                return 1;
            }
        if (k % 20 != 0) continue;
        // The probes' values, in the order of probe_columns: front, block_x, block_y.
        const std::vector<double> values =
            otfluid::probe_values(scene.probes, stepper.def(), stepper.state(), stepper.solve());
        std::printf("t = %.3f s: front %.4f, force on the block (%.4f, %.4f)\n", stepper.state().time, values[0],
                    values[1], values[2]);
        if (!std::isfinite(values[1]) || !std::isfinite(values[2])) return 1;
    }
}
