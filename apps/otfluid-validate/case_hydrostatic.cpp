// The hydrostatic tank (docs/math.md, (V2)): the face pressures of the settled lattice against
// p = ρ|g|(H − y), the floor-force identity ∫_floor p = M|g|, and how long the rest state lasts.
#include <cmath>
#include <iostream>

#include "otfluid/diagnostics.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

namespace {

constexpr double g = 9.81;
constexpr double depth = 0.4;

otfluid::SceneDef tank_scene(long particles, double softness, otfluid::LatticeKind lattice) {
    const double h = std::sqrt(depth / static_cast<double>(particles));
    const double epsilon = epsilon_for(softness, h, 1.0, g);
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"tank\"\n[simulation]\nepsilon = " + otfluid::format_double(epsilon) +
            "\n[[fluid]]\nlayout = \"hydrostatic\"\nlattice = \"" + std::string(otfluid::to_string(lattice)) +
            "\"\nparticles = " + std::to_string(particles) +
            "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [1.0, 0.4] }]\n",
        "tank");
    scene.simulation.dt = 0.25 * epsilon;
    return scene;
}

struct Pressures {
    double rms = 0.0;        // interior faces, weighted by length, relative to ρ|g|H
    double max = 0.0;
    double floor = 0.0;      // |∫_floor p − M|g|| / M|g|
    int faces = 0;
};

// Face pressures: the mean of p_ε along each piece of a cell's boundary (otfluid::face_pressure, (S6), (V2)).
Pressures measure(const otfluid::OtResult& ot, std::span<const Vec2> sites, double epsilon, double h) {
    Pressures result;
    double sum2 = 0.0, length = 0.0, floor_force = 0.0, mass = 0.0;
    const double scale = g * depth;
    for (std::size_t i = 0; i < sites.size(); ++i) {
        const otfluid::Cell& cell = ot.diagram.cells[i];
        mass += cell.area;
        const std::size_t m = cell.boundary.size();
        for (std::size_t k = 0; k < m; ++k) {
            const Vec2 p = cell.boundary[k].start, q = cell.boundary[(k + 1) % m].start;
            const int j = cell.boundary[k].neighbour;
            const double pressure = otfluid::face_pressure(sites[i], ot.weights[i], p, q, epsilon);
            if (j == otfluid::box_edge && std::max(p.y, q.y) < 1e-12) floor_force += pressure * otfluid::norm(q - p);
            // Interior faces only, once each; the edges of length ~1e-17 that CGAL leaves between diagonal
            // neighbours of a square lattice are points, where p_ε is the corner value, not a face mean.
            if (j < 0 || static_cast<std::size_t>(j) < i || otfluid::norm(q - p) < 1e-9 * h) continue;
            const double mid = 0.5 * (p.y + q.y);
            if (mid > depth - 2.0 * h) continue;  // the free-surface skin: below
            const double error = (pressure - g * (depth - mid)) / scale;
            sum2 += error * error * otfluid::norm(q - p);
            length += otfluid::norm(q - p);
            result.max = std::max(result.max, std::abs(error));
            ++result.faces;
        }
    }
    result.rms = std::sqrt(sum2 / std::max(length, 1e-300));
    result.floor = std::abs(floor_force - mass * g) / (mass * g);
    return result;
}

}  // namespace

void case_hydrostatic(const CaseOptions& options) {
    struct Run {
        long target;
        double softness;
        otfluid::LatticeKind lattice;
        SolveSettings solve;
    };
    std::vector<Run> runs;
    const auto hex = otfluid::LatticeKind::hexagonal;
    for (const long n : options.quick ? std::vector<long>{250} : std::vector<long>{250, 1000, 4000, 16000})
        runs.push_back({n, 0.1, hex, {}});
    if (!options.quick) {
        for (const double s : {0.05, 0.2, 0.4}) runs.push_back({1000, s, hex, {}});
        runs.push_back({1000, 0.1, otfluid::LatticeKind::square, {}});
        runs.push_back({1000, 0.1, hex, {1e-10}});
        runs.push_back({1000, 0.1, hex, {1e-6, otfluid::OtMethod::lbfgs}});
    }
    const long steps = options.quick ? 50 : 400;
    Table summary({"particles", "lattice", "softness", "epsilon", "tolerance", "method", "setup_seconds", "seconds",
                   "settle_iterations", "face_rms", "face_max", "floor_error", "faces", "kinetic_ratio", "status"});
    for (const Run& run : runs) {
        const long n = run.lattice == hex ? hexagonal_count(1.0, depth, run.target) : 1000;
        otfluid::SceneDef scene = tank_scene(n, run.softness, run.lattice);
        apply(run.solve, scene);
        double setup = 0.0;
        const otfluid::Simulation simulation = timed_simulation(scene, setup);
        const double h = std::sqrt(simulation.stepper.target_areas[0]);
        otfluid::OtDef def = otfluid::ot_def(simulation.stepper, true);
        def.solver.tolerance = 1e-11;
        def.solver.method = otfluid::OtMethod::newton;
        const otfluid::OtResult ot = otfluid::solve_ot(simulation.state.positions, simulation.stepper.target_areas, def,
                                                       simulation.state.weights);
        const Pressures pressures = measure(ot, simulation.state.positions, scene.simulation.epsilon, h);
        double kinetic_ratio = 0.0;
        const RunResult result = run_steps(simulation, steps, [&](const otfluid::Stepper& stepper) {
            const otfluid::Energies energies = stepper.energies();
            kinetic_ratio = energies.kinetic / energies.potential;
            return true;
        });
        summary.row().add(n).add(std::string(otfluid::to_string(run.lattice))).add(run.softness)
            .add(scene.simulation.epsilon).add(run.solve.tolerance).add(std::string(otfluid::to_string(run.solve.method)))
            .add(setup).add(result.seconds).add(simulation.setup.settle_iterations).add(pressures.rms).add(pressures.max)
            .add(pressures.floor).add(pressures.faces).add(kinetic_ratio).add(std::string(otfluid::to_string(result.status)));
        std::cout << "hydrostatic: N = " << n << " " << otfluid::to_string(run.lattice) << " S = " << run.softness
                  << " tol " << run.solve.tolerance << ": face pressures rms " << otfluid::rounded_text(pressures.rms, 3)
                  << ", max " << otfluid::rounded_text(pressures.max, 3) << ", floor "
                  << otfluid::rounded_text(pressures.floor, 3) << "; KE/PE after " << steps << " steps "
                  << otfluid::rounded_text(kinetic_ratio, 3) << " (" << otfluid::rounded_text(setup, 3) << " s set-up, "
                  << otfluid::rounded_text(result.seconds, 3) << " s)" << std::endl;
    }
    summary.write(options.out / "hydrostatic.csv");
}

}  // namespace otfluid_validate
