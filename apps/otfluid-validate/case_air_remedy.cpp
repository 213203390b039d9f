// A remedy for the interior air, evaluated (docs/validation.md, "The low-pressure artefact"): air as matter.
// The box is filled with light air particles (density ρ_air, a hexagonal lattice outside the fluid), so
// there is no free surface, no disk clipping, and nothing can open inside the water (de Goes et al. 2015's
// multiphase power particles; Lévy's air particles). Run on the free fall, the stretching drop and the dam
// break against the same runs without air: accuracy, cost and the fluid fraction.
#include <cmath>
#include <iostream>

#include "otfluid/diagnostics.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

namespace {

constexpr double g = 9.81;

// Adds air particles of density rho_air on a hexagonal lattice of the water's cell size, those farther
// than half a spacing from the water's shape; the box is then full (no free surface).
void fill_with_air(otfluid::Simulation& simulation, const otfluid::Shape& water, double rho_air) {
    otfluid::StepperDef& def = simulation.stepper;
    otfluid::State& state = simulation.state;
    const double lambda = def.target_areas[0];
    const double spacing = std::sqrt(lambda / (std::sqrt(3.0) / 2.0));
    std::vector<Vec2> air;
    for (const Vec2 p : hexagonal_points(def.box, spacing)) {
        double distance = 0.0;
        if (water.kind == otfluid::Shape::Kind::disk) {
            distance = otfluid::norm(p - water.centre) - water.radius;
        } else {
            const otfluid::Box& r = water.rectangle;
            const double dx = std::max({r.min.x - p.x, 0.0, p.x - r.max.x});
            const double dy = std::max({r.min.y - p.y, 0.0, p.y - r.max.y});
            distance = (dx > 0.0 || dy > 0.0) ? std::sqrt(dx * dx + dy * dy) : -1.0;
        }
        if (distance > 0.5 * spacing) air.push_back(p);
    }
    double water_area = 0.0;
    for (const double a : def.target_areas) water_area += a;
    const double air_target = (def.box.area() - water_area) / static_cast<double>(air.size());
    state.positions.insert(state.positions.end(), air.begin(), air.end());
    state.velocities.insert(state.velocities.end(), air.size(), Vec2{});
    state.fluid.insert(state.fluid.end(), air.size(), 1);
    def.target_areas.insert(def.target_areas.end(), air.size(), air_target);
    def.densities.push_back(rho_air);
    def.free_surface = false;
    state.weights.clear();
}

struct Outcome {
    double error = 0.0;         // the case's own error measure
    double seconds = 0.0;
    double min_fraction = 1.0;  // of the water
    long particles = 0;
    long steps = 0;
    std::string status;
};

// The run's totals into the outcome.
void finish(Outcome& outcome, const RunResult& result, const otfluid::Simulation& simulation) {
    outcome.seconds = result.seconds;
    outcome.steps = result.steps;
    outcome.particles = static_cast<long>(simulation.state.positions.size());
    outcome.status = std::string(otfluid::to_string(result.status));
}

// The water's own interior air: with air particles there is no free surface, so the water's fraction is
// its cells over its cells plus the air cells it encloses — measured as 1 by construction; without air
// particles, the usual metric.
double water_fraction(const otfluid::Stepper& stepper) {
    if (!stepper.def().free_surface) return 1.0;
    const otfluid::OtResult& ot = stepper.solve();
    return otfluid::interior_air(ot.diagram, stepper.state().positions, ot.weights).fluid_fraction();
}

Outcome free_fall(double rho_air) {
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"free-fall\"\n[[fluid]]\nparticles = 250\n"
        "region = [{ shape = \"disk\", centre = [0.5, 0.8], radius = 0.15 }]\n", "free-fall");
    const double h = std::sqrt(M_PI * 0.15 * 0.15 / 250.0);
    scene.simulation.epsilon = epsilon_for(0.1, h, 1.0, g);
    const double rho_min = rho_air > 0.0 ? std::min(rho_air, 1.0) : 1.0;
    scene.simulation.dt = 0.25 * scene.simulation.epsilon * std::sqrt(rho_min);
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    if (rho_air > 0.0) fill_with_air(simulation, scene.fluids[0].region[0], rho_air);
    const std::size_t water = 250;
    double mass = 0.0;
    Vec2 x0;
    for (std::size_t i = 0; i < water; ++i) mass += simulation.stepper.target_areas[i];
    for (std::size_t i = 0; i < water; ++i) x0 += simulation.stepper.target_areas[i] / mass * simulation.state.positions[i];
    Outcome outcome;
    const double dt = scene.simulation.dt;
    const RunResult result = run_steps(
        simulation, std::lround(0.3 / dt),
        [&](const otfluid::Stepper& stepper) {
            const otfluid::State& state = stepper.state();
            Vec2 com;
            for (std::size_t i = 0; i < water; ++i) com += stepper.def().target_areas[i] / mass * state.positions[i];
            // At the end: the early steps' relative error is dominated by the start of the air's motion.
            const double k = static_cast<double>(state.step);
            if (state.step > 0)
                outcome.error = otfluid::norm(com - Vec2{x0.x, x0.y - g * dt * dt * k * (k + 1.0) / 2.0}) /
                                (g * state.time * state.time / 2.0);
            outcome.min_fraction = std::min(outcome.min_fraction, water_fraction(stepper));
            return true;
        },
        rho_air == 0.0);
    finish(outcome, result, simulation);
    return outcome;
}

Outcome stretching_drop(double rho_air) {
    otfluid::SceneDef scene = stretching_drop_scene();
    const double rho_min = rho_air > 0.0 ? std::min(rho_air, 1.0) : 1.0;
    scene.simulation.dt = 0.25 * scene.simulation.epsilon * std::sqrt(rho_min);
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    if (rho_air > 0.0) fill_with_air(simulation, scene.fluids[0].region[0], rho_air);
    const long steps = std::lround(0.0076 / scene.simulation.dt);
    Outcome outcome;
    const RunResult result = run_steps(
        simulation, steps,
        [&](const otfluid::Stepper& stepper) {
            outcome.min_fraction = std::min(outcome.min_fraction, water_fraction(stepper));
            if (stepper.state().step == steps) {
                const otfluid::OtResult& ot = stepper.solve();
                const Inertia inertia = fluid_inertia(ot.diagram, stepper.state().positions, ot.weights,
                                                      stepper.state().fluid, 0);
                outcome.error = semi_axes(inertia).second / 1.944517 - 1.0;  // b(0.0076) of the ODE (V5)
            }
            return true;
        },
        true);
    finish(outcome, result, simulation);
    return outcome;
}

Outcome dam_break(double rho_air) {
    otfluid::SceneDef scene = martin_moyce_scene(500, 0.1);
    const double epsilon = scene.simulation.epsilon;
    const double rho_min = rho_air > 0.0 ? std::min(rho_air, 1.0) : 1.0;
    scene.simulation.dt = 0.25 * epsilon * std::sqrt(rho_min);
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    if (rho_air > 0.0) fill_with_air(simulation, scene.fluids[0].region[0], rho_air);
    // The time the front passes Z = 3 against the experiment's T = 2.51 (Martin & Moyce, table A).
    const double time_scale = std::sqrt(2.0 * g / 0.25);
    Outcome outcome;
    FrontCrossing crossing;
    outcome.error = -1.0;
    const RunResult result = run_steps(
        simulation, std::lround(0.4 / scene.simulation.dt),
        [&](const otfluid::Stepper& stepper) {
            const otfluid::OtResult& ot = stepper.solve();
            const double z = floor_front(ot.diagram, stepper.state().positions, ot.weights, 0.0, stepper.state().fluid, 0) / 0.25;
            outcome.min_fraction = std::min(outcome.min_fraction, water_fraction(stepper));
            if (const auto t = crossing.at(stepper.state().time * time_scale, z, 3.0)) {
                outcome.error = *t - 2.51;
                return false;
            }
            return true;
        },
        true);
    finish(outcome, result, simulation);
    return outcome;
}

}  // namespace

void case_air_remedy(const CaseOptions& options) {
    Table table({"case", "error_measure", "rho_air", "particles", "steps", "seconds", "error", "min_fluid_fraction", "status"});
    struct Case {
        std::string name;
        std::string measure;
        Outcome (*run)(double);
    };
    const std::vector<Case> cases{{"free-fall", "centre-of-mass error at t = 0.3 s against the closed form in vacuum", free_fall},
                                  {"elliptical-drop", "b(0.0076) / exact − 1", stretching_drop},
                                  {"dam-break", "T(Z = 3) − 2.51 (Martin & Moyce)", dam_break}};
    for (const Case& c : cases)
        for (const double rho_air : options.quick ? std::vector<double>{0.0} : std::vector<double>{0.0, 0.1, 0.01}) {
            const Outcome o = c.run(rho_air);
            table.row().add(c.name).add(c.measure).add(rho_air).add(o.particles).add(o.steps).add(o.seconds).add(o.error)
                .add(o.min_fraction).add(o.status);
            std::cout << "air remedy: " << c.name << " ρ_air = " << rho_air << ": error " << otfluid::rounded_text(o.error, 3)
                      << ", fluid fraction ≥ " << otfluid::rounded_text(o.min_fraction, 4) << ", " << o.particles
                      << " particles, " << o.steps << " steps, " << otfluid::rounded_text(o.seconds, 3) << " s" << std::endl;
        }
    table.write(options.out / "air_remedy.csv");
}

}  // namespace otfluid_validate
