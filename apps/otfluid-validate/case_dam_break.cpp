// The dam break against Martin & Moyce (1952) (docs/math.md, (V6)): a column a × 2a (n² = 2, a = 0.25) at
// rest against the left wall of the unit box, released at t = 0. The surge front Z = z/a against
// T = t sqrt(2g/a), as the times at which the front passes the experiment's stations.
#include <cmath>
#include <iostream>

#include "otfluid/diagnostics.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

namespace {

constexpr double g = 9.81;
constexpr double a = 0.25;

// Martin & Moyce (1952), n² = 2, a = 2¼ in, as transcribed in Ocellaris and Lethe (REFERENCES, table A):
// the times T at which the front passed the stations Z.
constexpr double station_z[] = {1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89};
constexpr double station_t[] = {0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11};

}  // namespace

void case_dam_break(const CaseOptions& options) {
    struct Run {
        long target;
        otfluid::Layout layout;
        double softness;
        SolveSettings solve;
        std::string series;
    };
    std::vector<Run> runs;
    const auto hydrostatic = otfluid::Layout::hydrostatic;
    for (const long n : options.quick ? std::vector<long>{300} : std::vector<long>{500, 2000, 8000})
        runs.push_back({n, hydrostatic, 0.1, {}, "hydrostatic"});
    if (!options.quick) {
        for (const long n : {500, 2000, 8000}) runs.push_back({n, otfluid::Layout::relaxed, 0.1, {}, "relaxed"});
        for (const double s : {0.05, 0.2}) runs.push_back({2000, hydrostatic, s, {}, "N=2000"});
        for (const double tolerance : {1e-4, 1e-8}) runs.push_back({2000, hydrostatic, 0.1, {tolerance}, "tolerance"});
        runs.push_back({2000, hydrostatic, 0.1, {1e-6, otfluid::OtMethod::lbfgs}, "lbfgs"});
    }
    Table summary({"series", "particles", "layout", "softness", "epsilon", "dt", "tolerance", "method", "seconds",
                   "steps", "front_start", "rms_unshifted", "best_shift", "rms_shifted", "late_slope",
                   "min_fluid_fraction", "status"});
    Table series({"series", "particles", "layout", "softness", "T", "Z", "fluid_fraction"});
    const double time_scale = std::sqrt(2.0 * g / a);
    for (const Run& run : runs) {
        const long n = run.layout == hydrostatic ? hexagonal_count(a, 2.0 * a, run.target) : run.target;
        const double h = std::sqrt(2.0 * a * a / static_cast<double>(n));
        const double epsilon = epsilon_for(run.softness, h, 1.0, g);
        otfluid::SceneDef scene = otfluid::parse_scene(
            "name = \"martin-moyce\"\n[simulation]\nepsilon = " + otfluid::format_double(epsilon) +
                "\n[[fluid]]\nlayout = " + "\"" + std::string(otfluid::to_string(run.layout)) + "\"\nparticles = " +
                std::to_string(n) + "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.25, 0.5] }]\n",
            "martin-moyce");
        scene.simulation.dt = 0.25 * epsilon;
        apply(run.solve, scene);
        const otfluid::Simulation simulation = otfluid::make_simulation(scene);
        std::vector<double> times, fronts;
        double min_fraction = 1.0;
        const long steps = std::lround(0.40 / scene.simulation.dt);
        const RunResult result = run_steps(
            simulation, steps,
            [&](const otfluid::Stepper& stepper) {
                const otfluid::OtResult& ot = stepper.solve();
                const double front = floor_front(ot.diagram, stepper.state().positions, ot.weights, 0.0) / a;
                const otfluid::InteriorAirReport air = otfluid::interior_air(ot.diagram, stepper.state().positions, ot.weights);
                min_fraction = std::min(min_fraction, air.fluid_fraction());
                const double T = stepper.state().time * time_scale;
                times.push_back(T);
                fronts.push_back(front);
                series.row().add(run.series).add(n).add(std::string(otfluid::to_string(run.layout))).add(run.softness)
                    .add(T).add(front).add(air.fluid_fraction());
                return front < 3.95;  // the far wall is at Z = 4
            },
            true);
        // Crossing times of the stations 1.5 ≤ Z ≤ 3.9, interpolated; the RMS against the experiment,
        // as measured and after the best constant shift in T.
        std::vector<double> differences;
        std::size_t stations = 0;
        for (std::size_t s = 0; s < std::size(station_z); ++s) {
            if (station_z[s] < 1.5) continue;
            ++stations;
            for (std::size_t k = 1; k < fronts.size(); ++k)
                if (fronts[k] >= station_z[s]) {
                    const double w = (station_z[s] - fronts[k - 1]) / (fronts[k] - fronts[k - 1]);
                    differences.push_back(times[k - 1] + w * (times[k] - times[k - 1]) - station_t[s]);
                    break;
                }
        }
        double mean = 0.0, rms = 0.0, shifted = 0.0;
        for (const double d : differences) mean += d / static_cast<double>(differences.size());
        for (const double d : differences) {
            rms += d * d / static_cast<double>(differences.size());
            shifted += (d - mean) * (d - mean) / static_cast<double>(differences.size());
        }
        // The late front speed dZ/dT over T ≥ 2 (the experiment: about 1.4; shallow water: 2).
        std::vector<double> late_t, late_z;
        for (std::size_t k = 0; k < times.size(); ++k)
            if (times[k] >= 2.0) {
                late_t.push_back(times[k]);
                late_z.push_back(fronts[k]);
            }
        const double slope = late_t.size() > 2 ? linear_fit(late_t, late_z).first : 0.0;
        const bool complete = differences.size() == stations;
        summary.row().add(run.series).add(n).add(std::string(otfluid::to_string(run.layout))).add(run.softness)
            .add(epsilon).add(scene.simulation.dt).add(run.solve.tolerance)
            .add(std::string(otfluid::to_string(run.solve.method))).add(result.seconds).add(result.steps).add(fronts.front())
            .add(complete ? std::sqrt(rms) : -1.0).add(complete ? -mean : 0.0).add(complete ? std::sqrt(shifted) : -1.0)
            .add(slope).add(min_fraction).add(std::string(otfluid::to_string(result.status)));
        std::cout << "dam-break: N = " << n << " " << otfluid::to_string(run.layout) << " S = " << run.softness << " tol "
                  << run.solve.tolerance << " " << otfluid::to_string(run.solve.method) << ": Z(0) = "
                  << otfluid::rounded_text(fronts.front(), 4) << ", RMS ΔT " << otfluid::rounded_text(std::sqrt(rms), 3)
                  << " (shift " << otfluid::rounded_text(-mean, 3) << ", then " << otfluid::rounded_text(std::sqrt(shifted), 3)
                  << "), late slope " << otfluid::rounded_text(slope, 3) << ", " << otfluid::rounded_text(result.seconds, 3)
                  << " s" << (result.ok() ? "" : " " + result.message) << std::endl;
    }
    summary.write(options.out / "dam_break.csv");
    series.write(options.out / "dam_break_series.csv");
}

}  // namespace otfluid_validate
