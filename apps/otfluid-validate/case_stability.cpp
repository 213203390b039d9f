// Stability maps (docs/validation.md, "Where the methods fail"): drop and dam-break over a grid of ω dt and
// the softness S, and over the solver (newton, lbfgs) and the diagram backend (cgal, clipper). Each run is
// classified: stable, energy growth, left the box, solver failure, or interior air above a threshold.
#include <algorithm>
#include <cmath>
#include <iostream>

#include "otfluid/diagnostics.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double g = 9.81;
constexpr double t_end = 0.45;            // the drop lands near 0.3 s; the column reaches the far wall
constexpr long min_steps = 150;           // and at least this many steps, so a growing mode has time to show
constexpr double growth_limit = 0.05;     // energy growth: E − E(0) above 5 % of the initial potential energy
constexpr double fraction_limit = 0.95;   // interior air: the fluid fraction below 95 % at some step

otfluid::SceneDef map_scene(const std::string& preset, double omega_dt, double softness, const SolveSettings& solve,
                            long particles) {
    otfluid::SceneDef scene =
        otfluid::preset_scene(preset, std::vector<std::string>{"fluid.0.particles=" + std::to_string(particles)});
    const double h = std::sqrt(scene.fluids[0].area() / static_cast<double>(particles));
    scene.simulation.epsilon = epsilon_for(softness, h, scene.fluids[0].density, g);
    scene.simulation.dt = omega_dt * scene.simulation.epsilon * std::sqrt(scene.fluids[0].density);
    scene.simulation.steps = std::max(min_steps, std::lround(t_end / scene.simulation.dt));
    // The maps of docs/validation.md are symplectic Euler's; the presets now step with Verlet, whose limit
    // docs/math.md (S7) measures on its own small map.
    scene.simulation.integrator = otfluid::Integrator::euler;
    apply(solve, scene);
    return scene;
}

}  // namespace

void case_stability(const CaseOptions& options) {
    const std::vector<double> omega_dts = options.quick ? std::vector<double>{0.3, 2.5}
                                                        : std::vector<double>{0.1, 0.3, 0.6, 1.0, 1.5, 1.9, 2.2};
    const std::vector<double> softnesses = options.quick ? std::vector<double>{0.1}
                                                         : std::vector<double>{0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0};
    // Newton on CGAL over the whole grid; the other three over a sub-grid (L-BFGS on the O(N²) clipper
    // takes minutes a run): 3 × 3 points, the slowest pair 2 × 2.
    struct Variant {
        SolveSettings solve;
        std::vector<double> omega_dts;   // empty: the whole grid
        std::vector<double> softnesses;
    };
    const std::vector<Variant> variants{
        {{1e-6, otfluid::OtMethod::newton, otfluid::DiagramBackend::cgal}, {}, {}},
        {{1e-6, otfluid::OtMethod::lbfgs, otfluid::DiagramBackend::cgal}, {0.3, 1.0, 1.9}, {0.05, 0.2, 1.0}},
        {{1e-6, otfluid::OtMethod::newton, otfluid::DiagramBackend::clipper}, {0.3, 1.0, 1.9}, {0.05, 0.2, 1.0}},
        {{1e-6, otfluid::OtMethod::lbfgs, otfluid::DiagramBackend::clipper}, {0.3, 1.9}, {0.05, 1.0}},
    };
    const long particles = options.quick ? 150 : 300;
    Table table({"scene", "method", "backend", "omega_dt", "softness", "epsilon", "dt", "steps_requested", "steps",
                 "class", "energy_growth", "min_fluid_fraction", "seconds", "message"});
    for (const std::string preset : {"drop", "dam-break"})
        for (const Variant& variant : variants)
            for (const double omega_dt : omega_dts)
                for (const double softness : softnesses) {
                    const auto listed = [](const std::vector<double>& values, double v) {
                        return values.empty() || std::find(values.begin(), values.end(), v) != values.end();
                    };
                    const bool full = variant.omega_dts.empty();
                    if (!full && (options.quick || !listed(variant.omega_dts, omega_dt) ||
                                  !listed(variant.softnesses, softness)))
                        continue;
                    const otfluid::SceneDef scene = map_scene(preset, omega_dt, softness, variant.solve, particles);
                    const otfluid::Simulation simulation = otfluid::make_simulation(scene);
                    double energy0 = 0.0, potential0 = 0.0, growth = 0.0, min_fraction = 1.0;
                    const RunResult result = run_steps(
                        simulation, scene.simulation.steps,
                        [&](const otfluid::Stepper& stepper) {
                            const otfluid::Energies e = stepper.energies();
                            if (stepper.state().step == 0) {
                                energy0 = e.total();
                                potential0 = e.potential;
                            }
                            growth = std::max(growth, (e.total() - energy0) / potential0);
                            const otfluid::OtResult& ot = stepper.solve();
                            min_fraction = std::min(
                                min_fraction,
                                otfluid::interior_air(ot.diagram, stepper.state().positions, ot.weights).fluid_fraction());
                            return growth <= 1.0;  // far past the limit: no need to go on
                        },
                        true);
                    std::string kind = "stable";
                    if (result.status == otfluid::StepStatus::left_box || result.status == otfluid::StepStatus::non_finite)
                        kind = "left_box";
                    else if (result.status == otfluid::StepStatus::solve_failed)
                        kind = "solver_failure";
                    else if (growth > growth_limit)
                        kind = "energy_growth";
                    else if (min_fraction < fraction_limit)
                        kind = "interior_air";
                    std::string message = result.message;
                    for (char& c : message)
                        if (c == ',' || c == '\n') c = ';';
                    table.row().add(preset).add(std::string(otfluid::to_string(variant.solve.method)))
                        .add(std::string(otfluid::to_string(variant.solve.backend))).add(omega_dt).add(softness)
                        .add(scene.simulation.epsilon).add(scene.simulation.dt).add(scene.simulation.steps).add(result.steps)
                        .add(kind).add(growth).add(min_fraction).add(result.seconds).add(message);
                    std::cout << "stability: " << preset << " " << otfluid::to_string(variant.solve.method) << "/"
                              << otfluid::to_string(variant.solve.backend) << " ω dt = " << omega_dt << " S = " << softness
                              << ": " << kind << " (energy " << otfluid::rounded_text(growth, 3) << ", fluid fraction ≥ "
                              << otfluid::rounded_text(min_fraction, 3) << ", " << result.steps << "/"
                              << scene.simulation.steps << " steps, " << otfluid::rounded_text(result.seconds, 3) << " s)"
                              << std::endl;
                }
    table.write(options.out / "stability.csv");
}

}  // namespace otfluid_validate
