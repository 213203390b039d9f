// The shared pieces of otfluid-validate (validate.hpp).
#include "validate.hpp"

#include <chrono>
#include <cmath>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

Table& Table::row() {
    cells_.emplace_back();
    return *this;
}
Table& Table::add(double value) {
    cells_.back().push_back(otfluid::format_double(value));
    return *this;
}
Table& Table::add(long value) {
    cells_.back().push_back(std::to_string(value));
    return *this;
}
Table& Table::add(const std::string& text) {
    cells_.back().push_back(text);
    return *this;
}

void Table::write(const std::filesystem::path& file) const {
    std::string text;
    for (std::size_t c = 0; c < columns_.size(); ++c) text += (c ? "," : "") + columns_[c];
    text += '\n';
    for (const auto& row : cells_) {
        for (std::size_t c = 0; c < row.size(); ++c) text += (c ? "," : "") + row[c];
        text += '\n';
    }
    otfluid::write_file_atomically(file, text);
}

void apply(const SolveSettings& settings, otfluid::SceneDef& scene) {
    scene.solver.tolerance = settings.tolerance;
    scene.solver.method = settings.method;
    scene.solver.backend = settings.backend;
    if (settings.method == otfluid::OtMethod::lbfgs) scene.solver.max_evaluations = 5000;
}

RunResult run_steps(const otfluid::Simulation& simulation, long steps,
                    const std::function<bool(const otfluid::Stepper&)>& observe, bool keep_boundaries) {
    const auto start = std::chrono::steady_clock::now();
    RunResult result;
    otfluid::Stepper stepper(simulation.stepper, simulation.state, {.keep_boundaries = keep_boundaries});
    result.evaluations += stepper.solve().evaluations;
    if (!stepper.initial_report().ok()) {
        result.status = stepper.initial_report().status;
        result.message = stepper.initial_report().message;
    } else if (observe(stepper)) {
        for (long k = 0; k < steps; ++k) {
            const otfluid::StepReport report = stepper.step({.keep_boundaries = keep_boundaries});
            if (!report.ok()) {
                result.status = report.status;
                result.message = report.message;
                break;
            }
            result.evaluations += stepper.solve().evaluations;
            ++result.steps;
            if (!observe(stepper)) break;
        }
    }
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

void ZeroCrossings::add(double t, double v) {
    armed_ = armed_ || std::abs(v) > threshold_;
    if (armed_ && (v > 0.0) != (previous_v_ > 0.0)) {
        times_.push_back(previous_t_ + (t - previous_t_) * previous_v_ / (previous_v_ - v));
        armed_ = false;
    }
    previous_t_ = t;
    previous_v_ = v;
}

double ZeroCrossings::period() const {
    if (times_.size() == 1) return 4.0 * (times_[0] - start_);
    if (times_.size() < 2) return 0.0;
    std::vector<double> index(times_.size());
    for (std::size_t c = 0; c < index.size(); ++c) index[c] = static_cast<double>(c);
    return 2.0 * linear_fit(index, times_).first;
}

otfluid::State damped_steps(otfluid::StepperDef def, otfluid::State state, double dt, long steps, double factor) {
    def.dt = dt;
    for (long k = 0; k < steps; ++k) {
        otfluid::Stepper stepper(def, state);
        if (const otfluid::StepReport report = stepper.step(); !report.ok())
            throw otfluid::Error("relaxation: step " + std::to_string(k) + " failed: " + report.message);
        state = stepper.state();
        for (Vec2& v : state.velocities) v = factor * v;
    }
    return state;
}

otfluid::Simulation timed_simulation(const otfluid::SceneDef& scene, double& seconds) {
    const auto start = std::chrono::steady_clock::now();
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return simulation;
}

std::vector<Vec2> hexagonal_points(const otfluid::Box& box, double spacing) {
    const double row = spacing * std::sqrt(3.0) / 2.0;
    std::vector<Vec2> points;
    for (int k = 0;; ++k) {
        const double y = box.min.y + (k + 0.5) * row;
        if (y > box.max.y) break;
        for (int j = 0;; ++j) {
            const double x = box.min.x + (j + (k % 2 == 0 ? 0.25 : 0.75)) * spacing;
            if (x > box.max.x) break;
            points.push_back({x, y});
        }
    }
    return points;
}

otfluid::SceneDef stretching_drop_scene() {
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"elliptical-drop\"\n[box]\nmin = [-2.2, -2.2]\nmax = [2.2, 2.2]\n[simulation]\ngravity = [0.0, 0.0]\n"
        "epsilon = 0.001\n[[fluid]]\nlayout = \"lattice\"\nparticles = 1003\nvelocity = [\"-100 * x\", \"100 * y\"]\n"
        "region = [{ shape = \"disk\", centre = [0.0, 0.0], radius = 1.0 }]\n", "elliptical-drop");
    return scene;
}

otfluid::SceneDef martin_moyce_scene(long target, double softness) {
    const long n = hexagonal_count(0.25, 0.5, target);
    const double h = std::sqrt(0.125 / static_cast<double>(n));
    const double epsilon = epsilon_for(softness, h, 1.0, 9.81);
    otfluid::SceneDef scene = otfluid::parse_scene(
        "name = \"martin-moyce\"\n[simulation]\nepsilon = " + otfluid::format_double(epsilon) +
            "\n[[fluid]]\nlayout = \"hydrostatic\"\nparticles = " + std::to_string(n) +
            "\nregion = [{ shape = \"rectangle\", min = [0.0, 0.0], max = [0.25, 0.5] }]\n",
        "martin-moyce");
    scene.simulation.dt = 0.25 * epsilon;
    return scene;
}

std::optional<double> FrontCrossing::at(double t, double z, double level) {
    std::optional<double> crossed;
    if (z >= level && previous_z_ < level) crossed = previous_t_ + (level - previous_z_) / (z - previous_z_) * (t - previous_t_);
    previous_t_ = t;
    previous_z_ = z;
    return crossed;
}

long hexagonal_count(double width, double height, long target) {
    const double q = std::sqrt(3.0) / 2.0;
    const long columns = std::max(1L, std::lround(std::sqrt(static_cast<double>(target) * q * width / height)));
    const long rows = std::max(1L, std::lround(height / (q * width / static_cast<double>(columns))));
    return columns * rows;
}

double epsilon_for(double softness, double cell, double density, double gravity) {
    return std::sqrt(softness * cell / (density * gravity));
}

Inertia fluid_inertia(const otfluid::PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                      std::span<const int> fluid, int only) {
    // Moments about the origin, each cell by its fan from its own site o: a straight piece p → q adds the
    // triangle (o, p, q), an arc of the cell's disk the sector (docs/math.md, (V5)); then shifted to the
    // common centroid (parallel axes).
    double area = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
    for (std::size_t i = 0; i < diagram.cells.size(); ++i) {
        const otfluid::Cell& cell = diagram.cells[i];
        if (cell.empty() || (only >= 0 && fluid[i] != only)) continue;
        const Vec2 o = sites[i];
        const double r = std::sqrt(std::max(weights[i], 0.0));
        double axx = 0.0, ayy = 0.0, axy = 0.0;  // about o
        const std::size_t m = cell.boundary.size();
        for (std::size_t k = 0; k < m; ++k) {
            const Vec2 p = cell.boundary[k].start - o;
            const Vec2 q = cell.boundary[(k + 1) % m].start - o;
            if (cell.boundary[k].neighbour == otfluid::arc_edge) {
                const double alpha = std::atan2(p.y, p.x);
                double delta = std::atan2(otfluid::cross(p, q), otfluid::dot(p, q));
                if (delta < 0.0) delta += 2.0 * M_PI;
                if (m == 1) delta = 2.0 * M_PI;
                const double beta = alpha + delta;
                const double r4 = r * r * r * r / 4.0;
                const double s2 = (std::sin(2.0 * beta) - std::sin(2.0 * alpha)) / 4.0;
                axx += r4 * (delta / 2.0 + s2);
                ayy += r4 * (delta / 2.0 - s2);
                axy += r4 * (std::cos(2.0 * alpha) - std::cos(2.0 * beta)) / 4.0;
            } else {
                const double c = otfluid::cross(p, q) / 12.0;
                axx += c * (p.x * p.x + q.x * q.x + p.x * q.x);
                ayy += c * (p.y * p.y + q.y * q.y + p.y * q.y);
                axy += c * (p.x * p.y + q.x * q.y + 0.5 * (p.x * q.y + q.x * p.y));
            }
        }
        // About the origin: ∫ (o + u)(o + u)ᵀ = ∫ uuᵀ + o (∫u)ᵀ + (∫u) oᵀ + |C| o oᵀ, ∫u = |C| (c − o).
        const Vec2 u = cell.area * (cell.centroid - o);
        sxx += axx + 2.0 * o.x * u.x + cell.area * o.x * o.x;
        syy += ayy + 2.0 * o.y * u.y + cell.area * o.y * o.y;
        sxy += axy + o.x * u.y + o.y * u.x + cell.area * o.x * o.y;
        area += cell.area;
        sx += cell.area * cell.centroid.x;
        sy += cell.area * cell.centroid.y;
    }
    Inertia inertia;
    inertia.area = area;
    inertia.centroid = {sx / area, sy / area};
    inertia.xx = sxx / area - inertia.centroid.x * inertia.centroid.x;
    inertia.yy = syy / area - inertia.centroid.y * inertia.centroid.y;
    inertia.xy = sxy / area - inertia.centroid.x * inertia.centroid.y;
    return inertia;
}

std::pair<double, double> semi_axes(const Inertia& inertia) {
    const double mean = 0.5 * (inertia.xx + inertia.yy);
    const double spread = std::sqrt(0.25 * (inertia.xx - inertia.yy) * (inertia.xx - inertia.yy) + inertia.xy * inertia.xy);
    return {2.0 * std::sqrt(mean - spread), 2.0 * std::sqrt(mean + spread)};
}

double floor_front(const otfluid::PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                   double floor, std::span<const int> fluid, int only) {
    double front = -1e300;
    for (std::size_t i = 0; i < diagram.cells.size(); ++i) {
        const otfluid::Cell& cell = diagram.cells[i];
        if (only >= 0 && fluid[i] != only) continue;
        bool on_floor = false;
        for (const otfluid::CellVertex& v : cell.boundary) on_floor = on_floor || v.start.y <= floor + 1e-9;
        if (!on_floor) continue;
        const std::size_t m = cell.boundary.size();
        for (std::size_t k = 0; k < m; ++k) {
            front = std::max(front, cell.boundary[k].start.x);
            if (cell.boundary[k].neighbour != otfluid::arc_edge) continue;
            // An arc reaches x_site + r if it sweeps through the direction +x.
            const Vec2 p = cell.boundary[k].start - sites[i];
            const Vec2 q = cell.boundary[(k + 1) % m].start - sites[i];
            const double from = std::atan2(p.y, p.x);
            double sweep = std::atan2(otfluid::cross(p, q), otfluid::dot(p, q));
            if (sweep < 0.0) sweep += 2.0 * M_PI;
            double to_zero = -from;
            if (to_zero < 0.0) to_zero += 2.0 * M_PI;
            if (to_zero <= sweep || m == 1) front = std::max(front, sites[i].x + std::sqrt(std::max(weights[i], 0.0)));
        }
    }
    return front;
}

double golden_section_minimum(const std::function<double(double)>& f, double lo, double hi, int iterations) {
    const double golden = (std::sqrt(5.0) - 1.0) / 2.0;
    double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    for (int i = 0; i < iterations; ++i) {
        if (f1 < f2) {
            hi = x2, x2 = x1, f2 = f1, x1 = hi - golden * (hi - lo), f1 = f(x1);
        } else {
            lo = x1, x1 = x2, f1 = f2, x2 = lo + golden * (hi - lo), f2 = f(x2);
        }
    }
    return 0.5 * (lo + hi);
}

std::pair<double, double> linear_fit(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = static_cast<double>(x.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sx += x[i];
        sy += y[i];
        sxx += x[i] * x[i];
        sxy += x[i] * y[i];
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    return {slope, (sy - slope * sx) / n};
}

}  // namespace otfluid_validate
