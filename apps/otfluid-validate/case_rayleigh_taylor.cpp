// Rayleigh–Taylor growth against linear theory (docs/math.md, (V4)): a heavy layer on a light one filling the
// box, both at their hydrostatic rest (the stratified layout), the interface displaced by the solenoidal
// eigenmode of amplitude a0; the growth rate fitted to a0 cosh σt while κa ≤ 0.1.
#include <cmath>
#include <iostream>
#include <numbers>

#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double g = 9.81;
constexpr double rho_heavy = 3.0;
constexpr double rho_light = 1.0;
constexpr double depth = 0.5;   // each layer, in the unit box

// σ² [ρ̃_h coth κH_h + ρ̃_l coth κH_l] = g κ (ρ_h − ρ_l), ρ̃ = ρ / (1 + ε²ρσ²) (ε = 0: the continuum).
double growth_rate(double kappa, double epsilon) {
    const double coth = 1.0 / std::tanh(kappa * depth);
    double sigma2 = g * kappa * (rho_heavy - rho_light) / ((rho_heavy + rho_light) * coth);
    for (int i = 0; i < 100; ++i) {
        const double heavy = rho_heavy / (1.0 + epsilon * epsilon * rho_heavy * sigma2);
        const double light = rho_light / (1.0 + epsilon * epsilon * rho_light * sigma2);
        sigma2 = g * kappa * (rho_heavy - rho_light) / ((heavy + light) * coth);
    }
    return std::sqrt(sigma2);
}

std::string scene_text(int columns, double epsilon, double dt, double amplitude) {
    // Hexagonal rows: √3/2 of a column width high (docs/scenes.md, "Hydrostatic layout").
    const long rows = std::lround(depth * columns / (std::sqrt(3.0) / 2.0));
    const long per_layer = static_cast<long>(columns) * rows;
    const auto n = [](double v) { return otfluid::format_double(v); };
    return "name = \"rt-validation\"\n[simulation]\ngravity = [0.0, -9.81]\nepsilon = " + n(epsilon) + "\ndt = " + n(dt) +
           "\n[initial]\nperturbation_amplitude = " + n(amplitude) +
           "\nperturbation_wavenumber = 1\nperturbation_shape = \"interface\"\n"
           "[[fluid]]\nname = \"heavy\"\ndensity = 3.0\nlayout = \"hydrostatic\"\nparticles = " +
           std::to_string(per_layer) +
           "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.5], max = [1.0, 1.0] }]\n"
           "[[fluid]]\nname = \"light\"\ndensity = 1.0\nlayout = \"hydrostatic\"\nparticles = " +
           std::to_string(per_layer) + "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.5] }]\n";
}

struct Growth {
    double sigma = 0.0;
    double amplitude = 0.0;
    double rms = 0.0;
};

// a(t) ≈ A cosh σt by least squares: A in closed form for each σ, σ by golden section.
Growth fit_cosh(const std::vector<double>& t, const std::vector<double>& a, double lo, double hi) {
    const auto residual = [&](double sigma, double& amplitude) {
        double num = 0.0, den = 0.0;
        for (std::size_t i = 0; i < t.size(); ++i) {
            num += a[i] * std::cosh(sigma * t[i]);
            den += std::cosh(sigma * t[i]) * std::cosh(sigma * t[i]);
        }
        amplitude = num / den;
        double sum = 0.0;
        for (std::size_t i = 0; i < t.size(); ++i) sum += std::pow(a[i] - amplitude * std::cosh(sigma * t[i]), 2);
        return sum;
    };
    double A = 0.0;
    const double sigma = golden_section_minimum([&](double s) { return residual(s, A); }, lo, hi, 200);
    Growth growth;
    growth.sigma = sigma;
    growth.rms = std::sqrt(residual(growth.sigma, growth.amplitude) / static_cast<double>(t.size()));
    return growth;
}

}  // namespace

void case_rayleigh_taylor(const CaseOptions& options) {
    const double kappa = 2.0 * std::numbers::pi;
    const double a0 = 0.002;  // κ a0 = 0.0126
    const double t_end = 0.6;
    struct Run {
        int columns;
        double softness;   // of the heavy layer
        SolveSettings solve;
        std::string series;
    };
    std::vector<Run> runs;
    for (const int c : options.quick ? std::vector<int>{20} : std::vector<int>{20, 40, 80, 120})
        runs.push_back({c, 0.4, {}, "S=0.4"});
    if (!options.quick) {
        for (const int c : {20, 40, 80}) runs.push_back({c, 0.1, {}, "S=0.1"});
        for (const double s : {0.1, 0.2, 0.3}) runs.push_back({80, s, {}, "N=7360"});
        for (const double tolerance : {1e-4, 1e-8}) runs.push_back({40, 0.4, {tolerance}, "tolerance"});
        runs.push_back({40, 0.4, {1e-6, otfluid::OtMethod::lbfgs}, "lbfgs"});
    }
    Table summary({"series", "columns", "particles", "softness", "epsilon", "dt", "tolerance", "method",
                   "setup_seconds", "seconds", "steps",
                   "sigma_fit", "sigma_theory", "sigma_theory_eps", "relative_error", "relative_error_eps",
                   "fit_points", "kinetic_ratio_early"});
    Table series({"series", "columns", "softness", "time", "amplitude", "kinetic", "kinetic_mode"});
    for (const Run& run : runs) {
        const double h = 1.0 / run.columns;
        const double epsilon = epsilon_for(run.softness, h, rho_heavy, g);
        const double dt = 0.25 * epsilon;  // ω dt = 0.25 for the light fluid
        otfluid::SceneDef scene = otfluid::parse_scene(scene_text(run.columns, epsilon, dt, a0), "rayleigh-taylor");
        apply(run.solve, scene);
        double setup = 0.0;
        const otfluid::Simulation simulation = timed_simulation(scene, setup);
        const std::vector<otfluid::Vec2> start = simulation.state.positions;
        const double lambda = simulation.stepper.target_areas[0];
        const double projection = 1.0 / (2.0 * kappa) * 2.0 * std::tanh(kappa * depth / 2.0);
        const double inertia = 1.0 / (2.0 * kappa) * (rho_heavy + rho_light) / std::tanh(kappa * depth);
        std::vector<double> times, amplitudes;
        double kinetic_early = 0.0, mode_early = 0.0;
        const long steps = std::lround(t_end / dt);
        const RunResult result = run_steps(simulation, steps, [&](const otfluid::Stepper& stepper) {
            const otfluid::State& state = stepper.state();
            double d = 0.0, v = 0.0;
            for (std::size_t i = 0; i < start.size(); ++i) {
                const double c = std::cos(kappa * start[i].x);
                d += lambda * (state.positions[i].y - start[i].y) * c;
                v += lambda * state.velocities[i].y * c;
            }
            const double amplitude = a0 + d / projection;
            const double rate = v / projection;
            const double kinetic = stepper.energies().kinetic;
            const double kinetic_mode = 0.5 * rate * rate * inertia;
            series.row().add(run.series).add(static_cast<long>(run.columns)).add(run.softness).add(state.time).add(amplitude).add(kinetic).add(kinetic_mode);
            if (kappa * std::abs(amplitude) <= 0.1) {
                times.push_back(state.time);
                amplitudes.push_back(amplitude);
            }
            if (state.time <= 0.1) {
                kinetic_early = kinetic;
                mode_early = kinetic_mode;
            }
            return kappa * std::abs(amplitude) <= 0.3;
        });
        const double sigma0 = growth_rate(kappa, 0.0);
        const double sigma_eps = growth_rate(kappa, epsilon);
        const Growth growth = fit_cosh(times, amplitudes, 0.3 * sigma0, 3.0 * sigma0);
        summary.row().add(run.series).add(static_cast<long>(run.columns)).add(static_cast<long>(start.size()))
            .add(run.softness).add(epsilon).add(dt).add(run.solve.tolerance)
            .add(std::string(otfluid::to_string(run.solve.method))).add(setup).add(result.seconds).add(result.steps)
            .add(growth.sigma).add(sigma0).add(sigma_eps).add(growth.sigma / sigma0 - 1.0)
            .add(growth.sigma / sigma_eps - 1.0).add(static_cast<long>(times.size()))
            .add(mode_early > 0.0 ? kinetic_early / mode_early : 0.0);
        std::cout << "rayleigh-taylor: N = " << start.size() << " S = " << run.softness << " tol " << run.solve.tolerance
                  << " " << otfluid::to_string(run.solve.method) << ": sigma "
                  << otfluid::rounded_text(growth.sigma, 4) << " against " << otfluid::rounded_text(sigma0, 4) << " ("
                  << otfluid::rounded_text(100.0 * (growth.sigma / sigma0 - 1.0), 3) << " %), KE/KE_mode at 0.1 s "
                  << otfluid::rounded_text(kinetic_early / mode_early, 3) << ", " << otfluid::rounded_text(result.seconds, 3)
                  << " s" << (result.status == otfluid::StepStatus::ok ? "" : ", " + result.message) << std::endl;
    }
    summary.write(options.out / "rayleigh_taylor.csv");
    series.write(options.out / "rayleigh_taylor_series.csv");
}

}  // namespace otfluid_validate
