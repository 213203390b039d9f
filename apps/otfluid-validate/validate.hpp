// otfluid-validate: the reference cases of docs/validation.md ("The validation suite"), each run over a
// convergence study in N and ε and over solver settings (tolerance, method), written as CSV tables for
// plot.py. Shared here: the tables, running a simulation step by step, measurements on cells, and fits.
#pragma once

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "otfluid/scene.hpp"
#include "otfluid/stepper.hpp"

namespace otfluid_validate {

// A CSV table built row by row and written at once (write_file_atomically).
class Table {
public:
    explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}
    Table& row();
    Table& add(double value);   // shortest round-trip form
    Table& add(long value);
    Table& add(int value) { return add(static_cast<long>(value)); }
    Table& add(const std::string& text);
    Table& add(const char* text) { return add(std::string(text)); }
    void write(const std::filesystem::path& file) const;

private:
    std::vector<std::string> columns_;
    std::vector<std::vector<std::string>> cells_;
};

// What every case is given.
struct CaseOptions {
    std::filesystem::path out;   // the results folder
    bool quick = false;          // the smallest sizes only (the ctest smoke test)
};

// How one run was solved: the settings a speed-against-accuracy chart varies.
struct SolveSettings {
    double tolerance = 1e-6;
    otfluid::OtMethod method = otfluid::OtMethod::newton;
    otfluid::DiagramBackend backend = otfluid::DiagramBackend::cgal;
};
void apply(const SolveSettings& settings, otfluid::SceneDef& scene);

// Steps a simulation, calling `observe` on the state after the initial solve and after every step;
// `observe` returns false to stop. Returns the wall time (set-up excluded) and how the run ended.
struct RunResult {
    double seconds = 0.0;
    long steps = 0;
    otfluid::StepStatus status = otfluid::StepStatus::ok;
    std::string message;
    long evaluations = 0;
    bool ok() const { return status == otfluid::StepStatus::ok; }
};
RunResult run_steps(const otfluid::Simulation& simulation, long steps,
                    const std::function<bool(const otfluid::Stepper&)>& observe, bool keep_boundaries = false);

// `steps` steps of `dt`, each followed by v ← factor v: a relaxation towards rest. The stepper is rebuilt
// from the damped state each step (its constructor's solve starts from the converged weights).
otfluid::State damped_steps(otfluid::StepperDef def, otfluid::State state, double dt, long steps, double factor);

// Wall time of make_simulation, seconds.
otfluid::Simulation timed_simulation(const otfluid::SceneDef& scene, double& seconds);

// The hexagonal-lattice count nearest to `target` for a W × H rectangle (docs/scenes.md, "Hydrostatic
// layout"): c columns of rows √3/2 of a column high.
long hexagonal_count(double width, double height, long target);

// The points of a hexagonal lattice of this spacing in the box: rows √3/2 of a spacing apart, from half a
// row above the floor, alternate rows shifted by half a spacing.
std::vector<otfluid::Vec2> hexagonal_points(const otfluid::Box& box, double spacing);

// The drop of the free-fall case (V1): a disk of radius 0.15 at (0.5, 0.8), N particles, ε of softness S
// for its cell size, ω dt = 0.25.
otfluid::SceneDef free_fall_scene(long particles, double softness);

// Monaghan's drop as the remedy studies run it (V5): R = 1, A0 = 100 s⁻¹, 1003 lattice particles in a
// 4.4 × 4.4 box, no gravity, ε = 0.001 (dt is the scene's default: set it).
otfluid::SceneDef stretching_drop_scene();

// Martin & Moyce's column a × 2a, a = 0.25, in the unit box (V6): the hexagonal count nearest `target`,
// hydrostatic behind a gate, ε of softness S, ω dt = 0.25.
otfluid::SceneDef martin_moyce_scene(long target, double softness);

// When a front z(t), sampled step by step from z(0) = 1, first passes `level`: the time, linear between the
// samples on either side.
class FrontCrossing {
public:
    std::optional<double> at(double t, double z, double level);

private:
    double previous_t_ = 0.0;
    double previous_z_ = 1.0;
};

// The zero crossings of an oscillation sampled step by step, for its period. A crossing counts once |v| has
// been above a third of |v(0)| since the last one, so that a faster ripple about zero adds none.
class ZeroCrossings {
public:
    ZeroCrossings(double t0, double v0) : start_(t0), threshold_(std::abs(v0) / 3.0), previous_t_(t0), previous_v_(v0) {}
    void add(double t, double v);
    std::size_t count() const { return times_.size(); }
    // Crossings are half a period apart: twice the slope of a fit of their times to their index; one
    // crossing: four times its time from the start (a quarter period); none: 0.
    double period() const;

private:
    double start_, threshold_, previous_t_, previous_v_;
    bool armed_ = true;
    std::vector<double> times_;
};

// The ε of softness S for cell size h and density ρ under |g|: S = ε²ρ|g|/h.
double epsilon_for(double softness, double cell, double density, double gravity);

// Second moments of the fluid cells about their common centroid (cells need their boundaries): the
// inertia tensor I = Σ ∫_C (x − x̄)(x − x̄)ᵀ / Σ|C| as {I_xx, I_yy, I_xy}, and the centroid.
struct Inertia {
    double xx = 0.0, yy = 0.0, xy = 0.0;
    otfluid::Vec2 centroid;
    double area = 0.0;
};
// With `fluid` (per cell) and `only` ≥ 0, the cells of that fluid alone.
Inertia fluid_inertia(const otfluid::PowerDiagram& diagram, std::span<const otfluid::Vec2> sites,
                      std::span<const double> weights, std::span<const int> fluid = {}, int only = -1);

// The semi-axes {a, b} (a ≤ b) of the uniform ellipse with this inertia tensor: 2 sqrt(eigenvalues) (V5).
std::pair<double, double> semi_axes(const Inertia& inertia);

// The largest x over the cells that touch the floor y = floor, arcs included (cells need their boundaries).
double floor_front(const otfluid::PowerDiagram& diagram, std::span<const otfluid::Vec2> sites,
                   std::span<const double> weights, double floor, std::span<const int> fluid = {}, int only = -1);

// The minimiser of a unimodal f on [lo, hi] by golden section: the middle of the bracket after `iterations`.
double golden_section_minimum(const std::function<double(double)>& f, double lo, double hi, int iterations);

// Least squares y ≈ a x + b: {a, b}.
std::pair<double, double> linear_fit(const std::vector<double>& x, const std::vector<double>& y);

// The cases; each writes its tables into options.out and prints one line per run.
void case_free_fall(const CaseOptions& options);
void case_hydrostatic(const CaseOptions& options);
void case_taylor_green(const CaseOptions& options);
void case_rayleigh_taylor(const CaseOptions& options);
void case_elliptical_drop(const CaseOptions& options);
void case_dam_break(const CaseOptions& options);
void case_stability(const CaseOptions& options);
void case_air_remedy(const CaseOptions& options);
void case_ghost_air(const CaseOptions& options);
void case_archimedes(const CaseOptions& options);
void case_sloshing(const CaseOptions& options);
void case_surface_tension(const CaseOptions& options);
void case_capillary_waves(const CaseOptions& options);
// A lattice scene's particle count: `target` when its lattice fills the region, else the count the
// scene's error suggests ("try N").
long nearest_lattice_count(const std::function<std::string(long)>& scene_text, const std::string& name, long target);
// A disk of radius 0.3 at the origin in [−0.9, 0.9]², ρ = 1, no gravity, on a lattice, with this velocity
// (a TOML pair) and initial.pressure: the pressurised-start cases' scene.
std::string disk_flow_text(const std::string& name, const std::string& velocity, long particles,
                           const std::string& pressure);
void case_pressurised_drop(const CaseOptions& options);
void case_rotating_disk(const CaseOptions& options);

}  // namespace otfluid_validate
