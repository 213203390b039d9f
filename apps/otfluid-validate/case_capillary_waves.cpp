// Capillary-gravity waves on a flat surface (docs/math.md, "Capillary waves", (W1)-(W5); docs/validation.md,
// "Capillary waves"): water of depth H at its hydrostatic rest in a tank of width L, its surface displaced
// by the standing mode η = a cos κx (κ = 4π/L, two wavelengths, the walls free-slip), let go, against
//   ω² = (gκ + σκ³/ρ) tanh κH (W1), and the model's at finite ε, ω²/(1 + ε²ρω²) (L3).
// Each N runs twice in the same layout, at σ = 0 (gravity waves alone) and at σ, so that the capillary part
// ω²(σ) − ω²(0) is measured apart from the gravity waves' own error (W4). The mode amplitude is the least-
// squares amplitude of the eigenmode's vertical displacement over all particles, less that of the same
// layout unperturbed stepped beside (W3); the period a fit of its zero crossings; the energy drift against
// the wave's energy (the total less the unperturbed layout's).
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>

#include "otfluid/format.hpp"
#include "otfluid/surface_tension.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double g = 9.81;
constexpr double density = 1.0;
constexpr double width = 1.0;          // L
constexpr double depth = 0.25;         // H
constexpr double tension = 0.2;       // σ: σκ²/(ρg) = 3.2, the capillary part 76 % of ω² (W1)
constexpr double amplitude = 0.004;   // a: κa = 0.05
constexpr double softness = 0.2;      // S = ε²ρg/h of (V4), fixed: ε, h/ε and ε²ρω² shrink with N (W5)
constexpr double relax_periods = 1.0; // of the damped relaxation with σ (W2)
const double kappa = 4.0 * std::numbers::pi / width;   // m = 4: two wavelengths across the tank

// (W1): ω² of the mode, and (L3) its value at finite ε.
double omega2_exact(double sigma) { return (g * kappa + sigma * kappa * kappa * kappa / density) * std::tanh(kappa * depth); }
double dressed(double omega2, double epsilon) { return omega2 / (1.0 + epsilon * epsilon * density * omega2); }

// The eigenmode's vertical profile (W2): F(y) = sinh κy / sinh κH, 1 at the surface, 0 on the floor.
double profile(double y) { return std::sinh(kappa * y) / std::sinh(kappa * depth); }
double profile_slope(double y) { return kappa * std::cosh(kappa * y) / std::sinh(kappa * depth); }

// (W3): the least-squares a of y_i = y_i⁰ + a cos κx_i⁰ F(y_i⁰) over the particles, y⁰ the rest state.
double mode_amplitude(std::span<const otfluid::Vec2> positions, std::span<const otfluid::Vec2> rest) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < positions.size(); ++i) {
        const double shape = std::cos(kappa * rest[i].x) * profile(rest[i].y);
        num += (positions[i].y - rest[i].y) * shape;
        den += shape * shape;
    }
    return num / den;
}

std::string scene_text(long particles, double epsilon, double dt, double sigma) {
    const auto n = [](double v) { return otfluid::format_double(v); };
    return "name = \"capillary-waves\"\n[box]\nmin = [0.0, 0.0]\nmax = [" + n(width) + ", " + n(2.0 * depth) +
           "]\n[simulation]\ngravity = [0.0, " + n(-g) + "]\nepsilon = " + n(epsilon) + "\ndt = " + n(dt) +
           "\nintegrator = \"verlet\"\n[solver]\ntolerance = 1e-6\n[[fluid]]\nlayout = \"hydrostatic\"\n"
           "particles_rounding = \"nearest\"\nparticles = " +
           std::to_string(particles) + "\nsurface_tension = " + n(sigma) +
           "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [" + n(width) + ", " + n(depth) + "] }]\n";
}

struct Wave {
    double period = 0.0;
    long crossings = 0;
    double drift = 0.0;   // max |E(t) − E(0)| / (E(0) − E_rest)
    double seconds = 0.0;
    double setup = 0.0;   // make_simulation and the relaxation
    long steps = 0;
    std::string status;
};

}  // namespace

void case_capillary_waves(const CaseOptions& options) {
    const double periods = options.quick ? 1.0 : 3.0;
    const std::vector<long> targets = options.quick ? std::vector<long>{250} : std::vector<long>{250, 500, 1000};
    Table summary({"particles", "h", "epsilon", "h_over_epsilon", "sigma", "dt", "steps", "crossings", "period",
                   "period_exact", "period_exact_eps", "period_error", "period_error_eps", "capillary_ratio",
                   "energy_drift", "setup_seconds", "seconds", "status"});
    Table series({"particles", "sigma", "time", "amplitude", "wave_energy"});
    for (const long target : targets) {
        // The count of the nearest hexagonal layer (the scene rounds it: particles_rounding = "nearest").
        const long n = static_cast<long>(
            otfluid::make_simulation(otfluid::parse_scene(scene_text(target, 0.01, 0.001, 0.0), "capillary-waves"))
                .state.positions.size());
        const double h = std::sqrt(width * depth / static_cast<double>(n));
        const double epsilon = epsilon_for(softness, h, density, g);
        double omega2_gravity = 0.0;   // the σ = 0 run's
        for (const double sigma : {0.0, tension}) {
            // The springs' ω dt = 0.25 and the cell-size capillary wave's ω dt ≤ 0.5 (C9).
            double dt = 0.25 * epsilon * std::sqrt(density);
            if (sigma > 0.0)
                dt = std::min(dt, 0.5 * otfluid::capillary_wave_time(density, h, sigma));
            const otfluid::SceneDef scene = otfluid::parse_scene(scene_text(n, epsilon, dt, sigma), "capillary-waves");
            Wave wave;
            otfluid::Simulation simulation = timed_simulation(scene, wave.setup);
            const auto relaxation = std::chrono::steady_clock::now();
            if (sigma > 0.0 && relax_periods > 0.0) {
                // The hydrostatic layout is the rest of σ = 0; with σ the scallops' forces move the top rows:
                // damped steps (γ = 2ω of the mode) bring it to rest with σ first.
                const double omega = std::sqrt(omega2_exact(sigma));
                simulation.state = damped_steps(simulation.stepper, simulation.state, dt,
                                                std::lround(relax_periods * 2.0 * std::numbers::pi / omega / dt),
                                                1.0 - 2.0 * omega * dt);
            }
            wave.setup += std::chrono::duration<double>(std::chrono::steady_clock::now() - relaxation).count();
            // The same state unperturbed, stepped beside: what is left of the layout's own motion (the walls'
            // corners, the relaxation's rest) is taken out of the amplitude by difference (W3).
            const otfluid::State rest_state = simulation.state;
            const std::vector<otfluid::Vec2>& rest = rest_state.positions;
            // (W2): the solenoidal displacement of the mode, zero normal component on walls and floor.
            otfluid::State state = rest_state;
            for (otfluid::Vec2& p : state.positions) {
                const otfluid::Vec2 at = p;
                p.x += -(amplitude / kappa) * std::sin(kappa * at.x) * profile_slope(at.y);
                p.y += amplitude * std::cos(kappa * at.x) * profile(at.y);
            }
            state.weights.clear();
            state.previous_weights.clear();
            const double period_exact = 2.0 * std::numbers::pi / std::sqrt(omega2_exact(sigma));
            const double period_exact_eps = 2.0 * std::numbers::pi / std::sqrt(dressed(omega2_exact(sigma), epsilon));
            const auto start = std::chrono::steady_clock::now();
            otfluid::Stepper waving(simulation.stepper, state);
            otfluid::Stepper resting(simulation.stepper, rest_state);
            const auto amplitude_now = [&] {
                return mode_amplitude(waving.state().positions, rest) - mode_amplitude(resting.state().positions, rest);
            };
            const double energy0 = waving.energies().total();
            const double wave_energy = energy0 - resting.energies().total();
            const double a0 = amplitude_now();
            ZeroCrossings crossings(waving.state().time, a0);
            double previous_a = a0;
            std::string message;
            const long steps = std::lround(periods * period_exact / dt);
            for (long k = 0; k < steps; ++k) {
                if (k % 4 == 0) series.row().add(n).add(sigma).add(waving.state().time).add(previous_a)
                                    .add(waving.energies().total() - resting.energies().total());
                const otfluid::StepReport report = waving.step();
                const otfluid::StepReport rest_report = report.ok() ? resting.step() : report;
                if (!report.ok() || !rest_report.ok()) {
                    wave.status = std::string(otfluid::to_string(report.ok() ? rest_report.status : report.status));
                    message = report.ok() ? rest_report.message : report.message;
                    break;
                }
                ++wave.steps;
                const double t = waving.state().time;
                const double a = amplitude_now();
                wave.drift = std::max(wave.drift, std::abs(waving.energies().total() - energy0) / wave_energy);
                crossings.add(t, a);
                previous_a = a;
            }
            if (wave.status.empty()) wave.status = "ok";
            wave.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            wave.crossings = static_cast<long>(crossings.count());
            wave.period = crossings.period();
            // (W4): the capillary part of ω², against σκ³ tanh κH / ρ.
            double capillary_ratio = 0.0;
            const double omega2 = wave.period > 0.0 ? std::pow(2.0 * std::numbers::pi / wave.period, 2) : 0.0;
            if (sigma == 0.0) {
                omega2_gravity = omega2;
            } else if (omega2 > 0.0 && omega2_gravity > 0.0) {
                capillary_ratio = (omega2 - omega2_gravity) / (omega2_exact(sigma) - omega2_exact(0.0));
            }
            const double error = wave.period / period_exact - 1.0;
            const double error_eps = wave.period / period_exact_eps - 1.0;
            summary.row().add(n).add(h).add(epsilon).add(h / epsilon).add(sigma).add(dt).add(wave.steps).add(wave.crossings)
                .add(wave.period).add(period_exact).add(period_exact_eps).add(error).add(error_eps).add(capillary_ratio)
                .add(wave.drift).add(wave.setup).add(wave.seconds).add(wave.status);
            std::cout << "capillary-waves: N = " << n << " sigma = " << otfluid::rounded_text(sigma, 3) << " (h/eps "
                      << otfluid::rounded_text(h / epsilon, 3) << ", dt " << otfluid::rounded_text(dt, 3) << "): period "
                      << otfluid::rounded_text(wave.period, 4) << " s against " << otfluid::rounded_text(period_exact, 4)
                      << " (" << otfluid::rounded_text(100.0 * error, 3) << " %; "
                      << otfluid::rounded_text(100.0 * error_eps, 3) << " % against the model's), "
                      << (sigma > 0.0 ? "capillary part of omega^2 " + otfluid::rounded_text(capillary_ratio, 4) + " of theory, " : "")
                      << "energy drift " << otfluid::rounded_text(100.0 * wave.drift, 3) << " % of the wave's, "
                      << wave.crossings << " crossings, " << otfluid::rounded_text(wave.seconds, 3) << " s "
                      << message << std::endl;
        }
    }
    summary.write(options.out / "capillary_waves.csv");
    series.write(options.out / "capillary_waves_series.csv");
}

}  // namespace otfluid_validate
