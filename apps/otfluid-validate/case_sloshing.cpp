// Sloshing in a tank against the linear sloshing frequency (docs/math.md, (L1)-(L4)): water of depth H at its
// hydrostatic rest in a tank of width L, shaken by a one-period sin² pulse of horizontal gravity (a scene's gravity
// expression in t, in the tank's frame), then left to slosh; the free-surface height at the left wall (a
// `height` probe, otfluid/probes.hpp) fitted to c + a sin ωt + b cos ωt after the pulse, against
// ω² = g k tanh kH, k = π/L (mode 1).
#include <cmath>
#include <iostream>
#include <numbers>

#include "otfluid/format.hpp"
#include "otfluid/probes.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double g = 9.81;
constexpr double width = 1.0;   // L
constexpr double depth = 0.4;   // H
constexpr double pulse = 0.5;   // the peak horizontal gravity A of the pulse, m/s²: wall amplitude (2L/π)(A/g) (L4)

// (L1) and (L3): the linear mode-1 frequency, and the model's at finite ε, ω²/(1 + ε²ρω²).
double mode_frequency(double epsilon) {
    const double k = std::numbers::pi / width;
    const double omega2 = g * k * std::tanh(k * depth);
    return std::sqrt(omega2 / (1.0 + epsilon * epsilon * omega2));
}

std::string scene_text(long particles, double epsilon, double dt, double pulse_length) {
    const auto n = [](double v) { return otfluid::format_double(v); };
    // (L4): g_x = A sin²(π t / τ) for t < τ, then 0.
    const std::string gx = n(pulse) + " * (t < " + n(pulse_length) + ") * sin(pi * t / " + n(pulse_length) + ")^2";
    return "name = \"sloshing-validation\"\n[simulation]\ngravity = [\"" + gx + "\", -9.81]\nepsilon = " + n(epsilon) +
           "\ndt = " + n(dt) + "\nintegrator = \"verlet\"\n[solver]\ntolerance = 1e-6\n"
           "[[fluid]]\nlayout = \"hydrostatic\"\nparticles = " + std::to_string(particles) +
           "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [" + n(width) + ", " + n(depth) + "] }]\n"
           "[[probe]]\nkind = \"height\"\nname = \"wall\"\nstation = 0.0\n";
}

struct Oscillation {
    double omega = 0.0;
    double amplitude = 0.0;   // sqrt(a² + b²)
    double rms = 0.0;         // of the residual
};

// z(t) ≈ c + a sin ωt + b cos ωt by least squares: a, b, c in closed form (3 × 3 normal equations) for each
// ω, ω by golden section on the residual in [lo, hi].
Oscillation fit_sine(const std::vector<double>& t, const std::vector<double>& z, double lo, double hi) {
    const auto residual = [&](double omega, double& amplitude) {
        double m[3][4] = {};
        for (std::size_t i = 0; i < t.size(); ++i) {
            const double f[3] = {1.0, std::sin(omega * t[i]), std::cos(omega * t[i])};
            for (int r = 0; r < 3; ++r) {
                for (int c = 0; c < 3; ++c) m[r][c] += f[r] * f[c];
                m[r][3] += f[r] * z[i];
            }
        }
        for (int p = 0; p < 3; ++p)   // Gauss–Jordan: the matrix is symmetric positive definite
            for (int r = 0; r < 3; ++r) {
                if (r == p) continue;
                const double factor = m[r][p] / m[p][p];
                for (int c = 0; c < 4; ++c) m[r][c] -= factor * m[p][c];
            }
        const double c0 = m[0][3] / m[0][0], a = m[1][3] / m[1][1], b = m[2][3] / m[2][2];
        amplitude = std::hypot(a, b);
        double sum = 0.0;
        for (std::size_t i = 0; i < t.size(); ++i)
            sum += std::pow(z[i] - c0 - a * std::sin(omega * t[i]) - b * std::cos(omega * t[i]), 2);
        return sum;
    };
    Oscillation fit;
    fit.omega = golden_section_minimum([&](double w) { return residual(w, fit.amplitude); }, lo, hi, 100);
    fit.rms = std::sqrt(residual(fit.omega, fit.amplitude) / static_cast<double>(t.size()));
    return fit;
}

}  // namespace

void case_sloshing(const CaseOptions& options) {
    const double omega0 = mode_frequency(0.0);
    const double period = 2.0 * std::numbers::pi / omega0;
    const double pulse_length = period;   // τ = T1: mode 3 gets 1 % of mode 1's amplitude (L4)
    const double periods = options.quick ? 2.0 : 3.0;   // fitted after the pulse
    struct Run {
        long target;
        double softness;
        std::string series;
    };
    std::vector<Run> runs;
    for (const long target : options.quick ? std::vector<long>{250} : std::vector<long>{250, 1000, 4000})
        runs.push_back({target, 0.1, "S=0.1"});
    if (!options.quick)
        for (const double s : {0.2, 0.4}) runs.push_back({1000, s, "N=1034"});
    Table summary({"series", "particles", "softness", "epsilon", "dt", "setup_seconds", "seconds", "steps", "omega_fit",
                   "omega_theory", "omega_theory_eps", "period_error", "period_error_eps", "amplitude",
                   "amplitude_theory", "fit_rms", "status"});
    Table series({"series", "particles", "softness", "time", "height"});
    for (const Run& run : runs) {
        const double softness = run.softness;
        const long n = hexagonal_count(width, depth, run.target);
        const double h = std::sqrt(width * depth / static_cast<double>(n));
        const double epsilon = epsilon_for(softness, h, 1.0, g);
        // ω dt = 0.4, inside the stability maps for Verlet; the pulse and the window in whole steps.
        const double dt = 0.4 * epsilon;
        otfluid::SceneDef scene = otfluid::parse_scene(scene_text(n, epsilon, dt, pulse_length), "sloshing");
        double setup = 0.0;
        const otfluid::Simulation simulation = timed_simulation(scene, setup);
        std::vector<double> times, heights;
        const long steps = std::lround((pulse_length + periods * period) / dt);
        const RunResult result = run_steps(simulation, steps, [&](const otfluid::Stepper& stepper) {
            const otfluid::State& state = stepper.state();
            const double z = otfluid::probe_values(scene.probes, stepper.def(), state, stepper.solve())[0];
            series.row().add(run.series).add(n).add(softness).add(state.time).add(z);
            if (state.time >= pulse_length) {
                times.push_back(state.time);
                heights.push_back(z);
            }
            return true;
        });
        const double omega_eps = mode_frequency(epsilon);
        const Oscillation fit = fit_sine(times, heights, 0.7 * omega0, 1.3 * omega0);
        // (L4): the free amplitude at the wall after the pulse of τ = T1, (π/2)(4L/π²)(A/g) = (2L/π)(A/g).
        const double amplitude_theory = 2.0 * width / std::numbers::pi * pulse / g;
        summary.row().add(run.series).add(n).add(softness).add(epsilon).add(dt).add(setup).add(result.seconds).add(result.steps)
            .add(fit.omega).add(omega0).add(omega_eps).add(omega0 / fit.omega - 1.0).add(omega_eps / fit.omega - 1.0)
            .add(fit.amplitude).add(amplitude_theory).add(fit.rms).add(std::string(otfluid::to_string(result.status)));
        std::cout << "sloshing: N = " << n << " S = " << softness << ": omega " << otfluid::rounded_text(fit.omega, 4)
                  << " against " << otfluid::rounded_text(omega0, 4) << " (period "
                  << otfluid::rounded_text(100.0 * (omega0 / fit.omega - 1.0), 3) << " %; "
                  << otfluid::rounded_text(100.0 * (omega_eps / fit.omega - 1.0), 3) << " % against the model's), amplitude "
                  << otfluid::rounded_text(fit.amplitude, 3) << " against " << otfluid::rounded_text(amplitude_theory, 3)
                  << ", " << otfluid::rounded_text(result.seconds, 3) << " s"
                  << (result.status == otfluid::StepStatus::ok ? "" : ", " + result.message) << std::endl;
    }
    summary.write(options.out / "sloshing.csv");
    series.write(options.out / "sloshing_series.csv");
}

}  // namespace otfluid_validate
