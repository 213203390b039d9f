// Surface tension (docs/math.md, "Surface tension", (C1)-(C10); docs/validation.md, "Surface tension"): a 2D drop of
// radius R without gravity.
//   Laplace: at rest, the pressure inside exceeds the surface's by σ/R (C8). Through the transport the
//     pressure has two parts (C10): the capillary μ = ∂E/∂A (the areas' multiplier of (C6)), and the
//     springs' p_ε of (S6), whose force on the upper half is 2R × the mean on the diameter (zero for a
//     smooth surface). The case reports their sum over σ/R, each part, and the mean of p_ε over the inner
//     cells with σ and at σ = 0 (the floor the free surface's disks leave, about Δp* of (A4)); averaged
//     over 24 snapshots of the drop at rest along the mode-2 run, with their spread.
//     Relaxation: a quench at a fifth of the step (the cloud of beads the layout starts as collapses),
//     then a period of steps whose velocities are damped by γ = 2ω_2 after each (mode 2 critically damped:
//     e^{−2π} of its amplitude is left).
//   The step: the springs' ω dt = 0.25, and the capillary waves of the cell size h (k = π/h,
//     ω² = σk³/ρ) at ω dt ≤ 0.25: explicit steps of surface tension need dt ≲ sqrt(ρh³/σ) (C9).
//   Mode n = 2: an area-keeping elliptical stretch x(1 + δ), y/(1 + δ) of the drop at rest oscillates with
//     ω² = n(n² − 1)σ/(ρR³) = 6σ/(ρR³) (C8); the period from the zero crossings of the deformation
//     Q = Σ m ((x − x̄)² − (y − ȳ)²) less that of the drop at rest stepped beside (the motion the relaxation
//     leaves is not small against the stretch's), and the drift of the total energy (surface included) over
//     the run, against the total and against the mode's energy (the stretched drop's less the rest's).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/surface_tension.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double radius = 0.5;
constexpr double density = 1.0;

// The step of (C9): the springs' ω dt = 0.25, and the cell-size capillary wave's ω dt ≤ 0.25.
double step_for(long particles, double epsilon, double tension) {
    const double h = std::sqrt(std::numbers::pi * radius * radius / static_cast<double>(particles));
    return std::min(0.25 * epsilon * std::sqrt(density), 0.25 * otfluid::capillary_wave_time(density, h, tension));
}

otfluid::SceneDef drop_scene(long particles, double epsilon, double tension) {
    const std::string text = "name = \"surface-tension\"\n[box]\nmin = [-1.0, -1.0]\nmax = [1.0, 1.0]\n[simulation]\n"
                             "gravity = [0.0, 0.0]\nintegrator = \"verlet\"\n[solver]\ntolerance = 1e-6\n[[fluid]]\n"
                             "particles = " + std::to_string(particles) + "\nsurface_tension = " +
                             otfluid::format_double(tension) +
                             "\nregion = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 0.5 }]\n";
    otfluid::SceneDef scene = otfluid::parse_scene(text, "surface-tension");
    scene.simulation.epsilon = epsilon;
    scene.simulation.dt = step_for(particles, epsilon, tension);
    return scene;
}

// Laplace's pressure in the scheme (C10): the capillary part μ = ∂E/∂A (C6), the multiplier of the areas,
// averaged over the cells within R/2 of the centre of mass, plus the springs' part, the force (S6) of their
// pressure on the upper half over the diameter (zero for a smooth surface, whose length is stationary in
// area-keeping moves). Also the mean of p_ε over the same cells, the free boundary's length and the
// kinetic energy left.
struct DropMeasures {
    double capillary = 0.0;
    double cut = 0.0;
    double pressure = 0.0;
    double length = 0.0;
    double kinetic = 0.0;
};
DropMeasures measure_drop(const otfluid::StepperDef& def, const otfluid::State& state) {
    const otfluid::Stepper stepper(def, state);
    const otfluid::PowerDiagram& diagram = stepper.solve().diagram;
    const std::vector<double>& w = stepper.solve().weights;
    const otfluid::Vec2 centre = stepper.centre_of_mass();
    std::vector<double> mu(w.size(), 0.0);
    if (otfluid::has_surface_tension(def)) {
        const std::vector<double> tension(w.size(), def.surface_tensions[0]);
        const otfluid::SurfaceEnergy e =
            otfluid::surface_energy(diagram, state.positions, w, def.box, tension);
        otfluid::OtSolver solver;
        mu = solver.solve_area_jacobian(stepper.solve(), state.positions, e.d_weights, def.target_areas, otfluid::ot_def(def));
    }
    DropMeasures m;
    long count = 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
        const otfluid::Cell& c = diagram.cells[i];
        m.length += c.arc_length;
        if (state.positions[i].y > centre.y)
            m.cut += c.area * (c.centroid.y - state.positions[i].y) / (def.epsilon * def.epsilon) / (2.0 * radius);
        if (otfluid::norm(state.positions[i] - centre) < 0.5 * radius && c.area > 0.0) {
            m.pressure += (w[i] - c.second_moment / c.area) / (2.0 * def.epsilon * def.epsilon);
            m.capillary += mu[i];
            ++count;
        }
    }
    m.pressure /= static_cast<double>(count);
    m.capillary /= static_cast<double>(count);
    m.kinetic = stepper.energies().kinetic;
    return m;
}

double deformation(const otfluid::State& state) {
    otfluid::Vec2 mean;
    for (const otfluid::Vec2& p : state.positions) mean += p;
    mean = mean / static_cast<double>(state.positions.size());
    double q = 0.0;
    for (const otfluid::Vec2& p : state.positions) q += (p.x - mean.x) * (p.x - mean.x) - (p.y - mean.y) * (p.y - mean.y);
    return q / static_cast<double>(state.positions.size());
}

}  // namespace

void case_surface_tension(const CaseOptions& options) {
    struct Run {
        long particles;
        double epsilon;
        double tension;
        double periods;   // of the mode-2 run
    };
    // Two series in N: ε = 0.04, whose surface cells' radius (r² = 2ε²σ/R, (C8)) is 1.4-2.9 cell sizes h,
    // and ε = 0.02, where it is 0.7-1.4 h and the runs cross the arc energy's non-smooth events (C9).
    // Ten periods at N = 250 for the energy's drift.
    const std::vector<Run> runs = options.quick ? std::vector<Run>{{250, 0.04, 1.0, 1.0}}
                                                : std::vector<Run>{{250, 0.04, 1.0, 10.0}, {500, 0.04, 1.0, 3.0},
                                                                   {1000, 0.04, 1.0, 3.0}, {250, 0.02, 1.0, 3.0},
                                                                   {500, 0.02, 1.0, 3.0}, {1000, 0.02, 1.0, 3.0}};
    Table summary({"particles", "epsilon", "sigma", "dt", "h_over_epsilon", "laplace_ratio", "laplace_spread", "capillary_ratio",
                   "cut_ratio", "interior_pressure", "pressure_floor", "length_ratio", "rest_kinetic_ratio", "periods", "period",
                   "period_exact", "period_error", "energy_drift", "mode_energy_drift", "seconds", "status"});
    Table series({"particles", "epsilon", "time", "deformation", "kinetic", "spring", "surface", "total"});
    for (const Run& run : runs) {
        const auto start = std::chrono::steady_clock::now();
        const otfluid::SceneDef scene = drop_scene(run.particles, run.epsilon, run.tension);
        const otfluid::Simulation simulation = otfluid::make_simulation(scene);
        const otfluid::StepperDef& def = simulation.stepper;
        otfluid::StepperDef without = def;
        without.surface_tensions.clear();
        const double omega = std::sqrt(6.0 * run.tension / (density * radius * radius * radius));
        const double period_exact = 2.0 * std::numbers::pi / omega;
        const double laplace = run.tension / radius;

        // Laplace: the drop at rest with σ against the layout's floor at σ = 0.
        otfluid::State rest = damped_steps(def, simulation.state, def.dt / 5.0, 100, 0.8);
        rest = damped_steps(def, rest, def.dt, std::lround((options.quick ? 0.5 : 1.0) * period_exact / def.dt),
                           1.0 - 2.0 * omega * def.dt);
        const DropMeasures floor = measure_drop(without, simulation.state);
        const double h = std::sqrt(def.target_areas[0]);

        // Mode 2 from the drop at rest: stretched by 1 + δ along x, squeezed along y, velocities 0.
        constexpr double stretch = 0.05;
        otfluid::State state = rest;
        const otfluid::Vec2 centre = otfluid::Stepper(def, state).centre_of_mass();
        for (otfluid::Vec2& p : state.positions)
            p = centre + otfluid::Vec2{(p.x - centre.x) * (1.0 + stretch), (p.y - centre.y) / (1.0 + stretch)};
        for (otfluid::Vec2& v : state.velocities) v = {};
        state.weights.clear();
        state.previous_weights.clear();
        otfluid::Stepper stepper(def, state);
        // The drop at rest unstretched, stepped beside: the motion the relaxation leaves (and the springs'
        // ripple it carries) is taken out of Q by difference, and the mode's energy is the difference of the
        // totals at the start.
        otfluid::State still = rest;
        for (otfluid::Vec2& v : still.velocities) v = {};
        otfluid::Stepper resting(def, still);
        const long steps = std::lround(run.periods * period_exact / def.dt);
        const double energy0 = stepper.energies().total();
        const double mode_energy = energy0 - resting.energies().total();
        const double q0 = deformation(stepper.state()) - deformation(resting.state());
        double drift = 0.0;
        ZeroCrossings crossings(stepper.state().time, q0);
        // Laplace's pressure, averaged over 24 snapshots of the drop at rest along the run: one snapshot
        // moves with the relaxation's path by a few % (C10).
        const long sample_every = std::max(1L, steps / 24);
        DropMeasures with;
        double laplace_sum = 0.0, laplace_square = 0.0;
        long samples = 0;
        const auto sample = [&] {
            const DropMeasures m = measure_drop(def, resting.state());
            with.capillary += m.capillary;
            with.cut += m.cut;
            with.pressure += m.pressure;
            with.length += m.length;
            with.kinetic += m.kinetic;
            const double ratio = (m.capillary + m.cut) / laplace;
            laplace_sum += ratio;
            laplace_square += ratio * ratio;
            ++samples;
        };
        std::string status = "ok";
        for (long k = 0; k < steps; ++k) {
            if (k % sample_every == 0) sample();
            const otfluid::StepReport report = stepper.step();
            const otfluid::StepReport rest_report = report.ok() ? resting.step() : report;
            if (!report.ok() || !rest_report.ok()) {
                status = std::string(otfluid::to_string(report.ok() ? rest_report.status : report.status));
                break;
            }
            const otfluid::Energies e = stepper.energies();
            drift = std::max(drift, std::abs(e.total() - energy0));
            const double q = deformation(stepper.state()) - deformation(resting.state());
            const double t = stepper.state().time;
            crossings.add(t, q);   // the springs' ripple about zero adds none
            if (k % 8 == 0)
                series.row().add(run.particles).add(run.epsilon).add(t).add(q).add(e.kinetic).add(e.spring).add(e.surface)
                    .add(e.total());
        }
        const double period = crossings.period();
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        for (double* m : {&with.capillary, &with.cut, &with.pressure, &with.length, &with.kinetic})
            *m /= static_cast<double>(std::max(1L, samples));
        const double laplace_mean = laplace_sum / static_cast<double>(std::max(1L, samples));
        const double laplace_spread =
            std::sqrt(std::max(0.0, laplace_square / static_cast<double>(std::max(1L, samples)) - laplace_mean * laplace_mean));
        const double length_ratio = with.length / (2.0 * std::numbers::pi * radius);
        const double laplace_ratio = (with.capillary + with.cut) / laplace;
        const double rest_kinetic = with.kinetic / (run.tension * with.length);
        summary.row().add(run.particles).add(run.epsilon).add(run.tension).add(def.dt).add(h / run.epsilon)
            .add(laplace_ratio).add(laplace_spread).add(with.capillary / laplace).add(with.cut / laplace).add(with.pressure).add(floor.pressure)
            .add(length_ratio).add(rest_kinetic)
            .add(run.periods).add(period).add(period_exact).add(period / period_exact - 1.0).add(drift / std::abs(energy0)).add(drift / mode_energy).add(seconds)
            .add(status);
        std::cout << "surface-tension: N = " << run.particles << " eps = " << run.epsilon << " (h/eps "
                  << otfluid::rounded_text(h / run.epsilon, 3) << ", dt " << otfluid::rounded_text(def.dt, 3)
                  << "): Laplace pressure / (sigma/R) = " << otfluid::rounded_text(laplace_ratio, 4) << " ± " << otfluid::rounded_text(laplace_spread, 2) << " (capillary "
                  << otfluid::rounded_text(with.capillary / laplace, 3) << " + springs " << otfluid::rounded_text(with.cut / laplace, 3)
                  << "), L / 2 pi R = "
                  << otfluid::rounded_text(length_ratio, 4) << "; mode-2 period " << otfluid::rounded_text(period, 4)
                  << " s against " << otfluid::rounded_text(period_exact, 4) << " ("
                  << otfluid::rounded_text(100.0 * (period / period_exact - 1.0), 3) << " %), energy drift "
                  << otfluid::rounded_text(100.0 * drift / std::abs(energy0), 3) << " % of the total, "
                  << otfluid::rounded_text(100.0 * drift / mode_energy, 3) << " % of the mode's, over " << otfluid::rounded_text(run.periods, 3)
                  << " periods, " << otfluid::rounded_text(seconds, 3) << " s " << status << std::endl;
    }
    summary.write(options.out / "surface_tension.csv");
    series.write(options.out / "surface_tension_series.csv");
}

}  // namespace otfluid_validate
