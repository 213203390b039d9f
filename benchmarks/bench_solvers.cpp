// otfluid-bench-solvers: how fast the OT solvers reach each tolerance, the performance goals, and the
// warm-started solves inside a simulation. Writes CSV (docs/benchmarks.md explains every column).
//
//   otfluid-bench-solvers convergence --method newton --n 10000 --start cold --out conv.csv --history hist.csv
//   otfluid-bench-solvers goal --n 100000 --problem blob --tolerance 1e-6 --out goals.csv
//   otfluid-bench-solvers simulation --particles 10000 --steps 100 --tolerance 1e-8 --out steps.csv
//   otfluid-bench-solvers simulation --preset drop --particles 0 --steps 0 --warm-start previous --out drop.csv
//   otfluid-bench-solvers persistence --n 100000 --out persistence.csv     (what an incremental diagram could keep)
//
// Timing. OtResult's profile gives the phases of a whole solve, not each evaluation. `convergence` therefore
// runs one solve to the finest tolerance (its error history gives the evaluations to every tolerance)
// and then, in --timing per-tolerance mode (the default), one more solve *per tolerance reached*, with
// that tolerance: its evaluations and seconds are measured, not derived. In --timing proportional mode
// (used for L-BFGS at N = 10⁵, where reruns would cost minutes) the seconds to a tolerance are the full
// run's seconds times the fraction of its evaluations used by then. The history file always uses the
// proportional attribution: it is what the charts draw, and the per-tolerance rows check it. A wall-time
// cap (--time-cap) becomes an evaluation cap, OtDef having no clock.
//
// Evaluations of a Newton history entry. error_history has one entry per accepted Newton step, but a
// step may cost several diagrams (the damping halves α). The line search starts at min(1, 2 α_prev) and
// halves, so step k cost log2(start_k / α_k) + 1 diagrams: the count is rebuilt exactly from
// step_sizes and checked against OtResult::evaluations.
//
// Every input is seeded (tests/support.hpp), so reruns see the same problems.
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/threads.hpp"
#include "support.hpp"

namespace {

using namespace otfluid;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

double seconds_of(const OtResult& r) { return r.profile.total_ms / 1000.0; }

// Peak resident set of this process so far, in MiB (Linux reports ru_maxrss in KiB).
double peak_rss_mib() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

std::string number(double value) {
    char text[40];
    std::snprintf(text, sizeof text, "%.6g", value);
    return text;
}

std::string csv_text(std::string text) {
    std::replace(text.begin(), text.end(), '"', '\'');
    return "\"" + text + "\"";
}

// Appends rows to a CSV file (or stdout for "-"), writing the header only into a new or empty file.
class CsvOut {
public:
    CsvOut(const std::string& path, const std::string& header) {
        if (path == "-") {
            std::cout << header << "\n";
            return;
        }
        const bool fresh = !std::filesystem::is_regular_file(path) || std::filesystem::file_size(path) == 0;
        file_.emplace(path, std::ios::app);
        if (!*file_) throw Error("cannot open " + path + " for writing");
        if (fresh) *file_ << header << "\n";
    }
    void row(const std::vector<std::string>& fields) {
        std::ostream& out = file_ ? static_cast<std::ostream&>(*file_) : std::cout;
        for (std::size_t k = 0; k < fields.size(); ++k) out << (k ? "," : "") << fields[k];
        out << "\n";
        out.flush();
    }

private:
    std::optional<std::ofstream> file_;
};

// ---------------------------------------------------------------------------------------------------
// Problems

struct Problem {
    std::vector<Vec2> sites;
    std::vector<double> targets;
    std::vector<double> initial_weights;  // empty: the solver's cold start
    bool free_surface = false;
};

std::vector<double> uniform_targets(std::size_t n, double total) {
    return std::vector<double>(n, total / static_cast<double>(n));
}

// Moves every site by `fraction` of the mean spacing sqrt(|box| / N) in a random direction (seeded),
// mirrored back into the unit box at the walls.
void perturb(std::vector<Vec2>& sites, double fraction, std::uint64_t seed) {
    test::Random random(seed);
    const double step = fraction * std::sqrt(1.0 / static_cast<double>(sites.size()));
    for (Vec2& p : sites) {
        const double angle = random.uniform(0.0, 6.283185307179586);
        p += step * Vec2{std::cos(angle), std::sin(angle)};
        if (p.x < 0.0) p.x = -p.x;
        if (p.x > 1.0) p.x = 2.0 - p.x;
        if (p.y < 0.0) p.y = -p.y;
        if (p.y > 1.0) p.y = 2.0 - p.y;
    }
}

// cold:        uniform random sites, uniform targets, no air, the solver's cold start
// cold-air:    the same sites with a free surface, fluid volume 0.5
// warm-grid:   a jittered k × k grid (k = round(sqrt(N))) solved to 1e-9 by Newton, then every site moved
//              by 1% of the mean spacing and solved again from the previous weights
// warm-random: the same on uniform random sites
Problem make_problem(const std::string& start, std::size_t n) {
    Problem p;
    if (start == "cold" || start == "cold-air") {
        p.sites = test::random_sites(n, 1000 + n);
        p.free_surface = start == "cold-air";
        p.targets = uniform_targets(n, p.free_surface ? 0.5 : 1.0);
        return p;
    }
    if (start != "warm-grid" && start != "warm-random") throw Error("unknown start " + start);
    if (start == "warm-grid") {
        const auto k = static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(n))));
        p.sites = test::jittered_grid(k, 2000 + n);
    } else {
        p.sites = test::random_sites(n, 1000 + n);
    }
    p.targets = uniform_targets(p.sites.size(), 1.0);
    // 1e-9, not 1e-10: at N = 10⁵ Newton's damping stalls at ~2.5e-10 (docs/benchmarks.md).
    OtDef def;
    def.solver.tolerance = 1e-9;
    def.solver.max_evaluations = 500;
    const OtResult first = solve_ot(p.sites, p.targets, def);
    if (!first.converged())
        throw Error("warm start: the preliminary solve did not converge: " + std::string(to_string(first.status)) +
                    " " + first.reason);
    p.initial_weights = first.weights;
    perturb(p.sites, 0.01, 3000 + n);
    return p;
}

// ---------------------------------------------------------------------------------------------------
// convergence

// Diagrams built up to and including each error_history entry (see the file comment).
std::vector<int> evaluations_per_entry(const OtResult& r, OtMethod method, bool& consistent) {
    std::vector<int> count(r.error_history.size());
    consistent = true;
    if (method == OtMethod::lbfgs) {
        std::iota(count.begin(), count.end(), 1);
        consistent = static_cast<int>(count.size()) == r.evaluations;
        return count;
    }
    if (count.empty()) return count;
    int total = 1;  // the diagram at the starting weights
    if (r.start_had_empty_cells) consistent = false;  // the repairs and fallbacks cost 1-5 more: unknown
    count[0] = total;
    double last_alpha = 1.0;
    for (std::size_t k = 0; k < r.step_sizes.size() && k + 1 < count.size(); ++k) {
        const double start = std::min(1.0, 2.0 * last_alpha);
        total += static_cast<int>(std::lround(std::log2(start / r.step_sizes[k]))) + 1;
        count[k + 1] = total;
        last_alpha = r.step_sizes[k];
    }
    // A start with empty cells costs more diagrams before the first entry (up to three repairs of the
    // empty cells, then the fallback starts): when the solve converged the difference is known, and
    // every count is shifted by it.
    if (r.converged() && r.start_had_empty_cells && total < r.evaluations) {
        const int offset = r.evaluations - total;
        for (int& c : count) c += offset;
        total += offset;
        consistent = true;
    }
    if (r.converged() && total != r.evaluations) consistent = false;
    if (!r.converged() && total > r.evaluations) consistent = false;
    return count;
}

OtDef make_def(OtMethod method, bool free_surface, double tolerance, int max_evaluations) {
    OtDef def;
    def.solver.method = method;
    def.free_surface = free_surface;
    def.solver.tolerance = tolerance;
    def.solver.max_evaluations = max_evaluations;
    return def;
}

struct ConvergenceOptions {
    std::string method = "newton";
    std::size_t n = 1000;
    std::string start = "cold";
    std::string timing = "per-tolerance";
    int max_evaluations = 500;
    double time_cap = 0.0;  // seconds; > 0: max_evaluations lowered to fit (L-BFGS)
    double rerun_budget = 0.0;  // seconds; > 0: a per-tolerance rerun expected to take longer is not run
                                // and its row is attributed proportionally instead
    std::vector<double> tolerances{1e-2, 1e-4, 1e-6, 1e-8, 1e-10};
    std::string out = "-";
    std::string history;
};

int run_convergence(const ConvergenceOptions& o) {
    const OtMethod method = parse_name<OtMethod>(o.method);
    if (o.timing != "per-tolerance" && o.timing != "proportional") throw Error("--timing: per-tolerance or proportional");
    const Problem p = make_problem(o.start, o.n);
    const double finest = *std::min_element(o.tolerances.begin(), o.tolerances.end());

    // A wall-time cap becomes an evaluation cap: OtDef has no clock, so one diagram at the starting
    // weights is timed and the cap is what fits in time_cap with 15% to spare for the optimiser itself.
    int max_evaluations = o.max_evaluations;
    double diagram_seconds = 0.0;
    std::size_t start_empty_cells = 0;
    {
        DiagramDef d;
        d.keep_boundaries = false;
        if (p.free_surface) d.air_weight = 0.0;
        const std::vector<double> w =
            p.initial_weights.empty() ? cold_start_weights(p.targets, p.free_surface) : p.initial_weights;
        const auto start = Clock::now();
        const PowerDiagram diagram = compute_power_diagram(p.sites, w, d);
        diagram_seconds = seconds_since(start);
        start_empty_cells = static_cast<std::size_t>(
            std::count_if(diagram.cells.begin(), diagram.cells.end(), [](const Cell& cell) { return cell.empty(); }));
        if (o.time_cap > 0.0)
            max_evaluations = std::max(1, std::min(max_evaluations, static_cast<int>(o.time_cap / (1.15 * diagram_seconds))));
    }

    const OtResult full = solve_ot(p.sites, p.targets, make_def(method, p.free_surface, finest, max_evaluations), p.initial_weights);
    bool consistent = true;
    std::vector<int> evaluations = evaluations_per_entry(full, method, consistent);
    // A Newton run that started with empty cells and did not converge leaves the cost of its repair
    // attempts unknown (see evaluations_per_entry); a measured rerun to a coarser tolerance tells it.
    std::optional<int> learnt_offset;
    std::string evaluations_offset_note;
    std::cerr << "convergence " << o.method << " N=" << p.sites.size() << " " << o.start << ": "
              << to_string(full.status) << ", " << full.evaluations << " evaluations, " << number(seconds_of(full))
              << " s, error " << number(full.max_relative_area_error)
              << (start_empty_cells ? ", " + std::to_string(start_empty_cells) + " empty cells at the start" : "") << (full.reason.empty() ? "" : " (" + full.reason + ")")
              << "\n";

    CsvOut out(o.out,
               "method,start,n,tolerance,reached,evaluations,seconds,timing,status,reason,final_error,"
               "run_evaluations,run_seconds,max_evaluations,diagram_seconds,threads,history_consistent,start_empty_cells");
    for (const double tolerance : o.tolerances) {
        std::size_t entry = 0;
        while (entry < full.error_history.size() && full.error_history[entry] > tolerance) ++entry;
        const bool reached = entry < full.error_history.size();
        std::string evals, seconds, timing, status = std::string(to_string(full.status)), reason = full.reason;
        double final_error = full.max_relative_area_error;
        if (reached) {
            const double estimate = static_cast<double>(evaluations[entry]) /
                                     static_cast<double>(std::max(1, full.evaluations)) * seconds_of(full);
            const bool rerun = o.timing == "per-tolerance" && tolerance != finest &&
                               !(o.rerun_budget > 0.0 && estimate > o.rerun_budget);
            if (!rerun) {
                evals = std::to_string(evaluations[entry]);
                const double fraction = static_cast<double>(evaluations[entry]) / static_cast<double>(std::max(1, full.evaluations));
                seconds = number(fraction * seconds_of(full));
                // The finest tolerance's run is the full run itself when it converged there.
                timing = tolerance == finest && o.timing == "per-tolerance" && full.converged() ? "measured" : "proportional";
                if (tolerance > finest || full.converged()) status = "converged", reason.clear();
                final_error = full.error_history[entry];
            } else {
                const OtResult r = solve_ot(p.sites, p.targets, make_def(method, p.free_surface, tolerance, max_evaluations),
                                            p.initial_weights);
                evals = std::to_string(r.evaluations);
                seconds = number(seconds_of(r));
                timing = "measured";
                status = std::string(to_string(r.status));
                reason = r.reason;
                final_error = r.max_relative_area_error;
                if (!consistent && !learnt_offset && r.converged()) {
                    learnt_offset = r.evaluations - evaluations[entry];
                    evaluations_offset_note = " (repair cost learnt from the rerun to " + number(tolerance) + ")";
                }
            }
        } else {
            timing = "not_reached";
        }
        out.row({o.method, o.start, std::to_string(p.sites.size()), number(tolerance), reached ? "1" : "0", evals, seconds,
                 timing, status, csv_text(reason), number(final_error), std::to_string(full.evaluations),
                 number(seconds_of(full)), std::to_string(max_evaluations), number(diagram_seconds),
                 std::to_string(thread_count()), consistent ? "1" : "0", std::to_string(start_empty_cells)});
    }
    if (learnt_offset && *learnt_offset > 0) {
        for (int& e : evaluations) e += *learnt_offset;
        std::cerr << "  history shifted by " << *learnt_offset << " evaluations" << evaluations_offset_note << "\n";
    }

    if (!o.history.empty()) {  // after the reruns: they may have fixed the evaluation counts
        CsvOut history(o.history, "method,start,n,entry,evaluations,seconds_proportional,error,step_size");
        for (std::size_t k = 0; k < full.error_history.size(); ++k) {
            const double fraction = static_cast<double>(evaluations[k]) / static_cast<double>(std::max(1, full.evaluations));
            const std::string alpha = method == OtMethod::newton && k > 0 ? number(full.step_sizes[k - 1]) : "";
            history.row({o.method, o.start, std::to_string(p.sites.size()), std::to_string(k), std::to_string(evaluations[k]),
                         number(fraction * seconds_of(full)), number(full.error_history[k]), alpha});
        }
    }

    return 0;
}

// ---------------------------------------------------------------------------------------------------
// goal: Newton cold starts on the two problems of docs/benchmarks.md, each solve in this process
//   uniform: uniform random sites in the unit box, no air (the sites of `convergence --start cold`)
//   blob:    sites uniform in a disk of area 0.5 centred in the box, free surface, fluid volume 0.5
// --start balls passes the cold start λ_i/π as initial weights, so that Newton starts there as it did
// before the fluid-volume fit (N8) that a cold start with air now begins with.

struct GoalOptions {
    std::size_t n = 10000;
    std::string problem = "uniform";
    std::string start = "cold";
    std::vector<double> tolerances{1e-6};
    std::string linear_solver = std::string(to_string(SolverDef{}.linear_solver));
    std::string line_search = std::string(to_string(SolverDef{}.line_search));
    int max_evaluations = 500;
    int repeat = 1;
    std::string out = "-";
    std::string split;          // CSV: where the solve's time went (OtResult::profile), per phase
    std::string write_sites;    // CSV x,y of the problem's sites (shortest round-trip numbers), then exit
    std::string history;        // CSV: the error after each accepted step and its α, of the last solve
    bool no_diagram_update = false;  // OtDef::update_diagrams off: every diagram a fresh insertion
};

Problem make_goal_problem(const GoalOptions& o) {
    if (o.problem == "uniform") return make_problem("cold", o.n);
    if (o.problem != "blob") throw Error("--problem " + o.problem + ": uniform or blob");
    Problem p;
    p.sites = test::disk_sites(o.n, 1000 + o.n);
    p.free_surface = true;
    p.targets = uniform_targets(o.n, 0.5);
    return p;
}

// Where the solve's time went, from the library's own profile (OtProfile): no re-implementation of the
// solver's linear algebra here.
void write_split(const GoalOptions& o, const Problem& p, const OtResult& r) {
    const OtProfile& f = r.profile;
    // The profile's columns come from its own field list (visit_ot_profile_fields, ot_solver.hpp).
    std::string header = "n,problem,linear_solver,line_search,start,evaluations,newton_steps";
    std::vector<std::string> row{std::to_string(p.sites.size()), o.problem, o.linear_solver, o.line_search, o.start,
                                 std::to_string(r.evaluations), std::to_string(r.newton_steps)};
    visit_ot_profile_fields([&](std::string_view name, auto member) {
        header += "," + std::string(name);
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(f.*member)>, int>) row.push_back(std::to_string(f.*member));
        else row.push_back(number(f.*member));
    });
    header += ",ms_per_diagram,threads";
    row.push_back(number(f.diagram_ms / std::max(1, r.evaluations)));
    row.push_back(std::to_string(thread_count()));
    CsvOut out(o.split, header);
    out.row(row);
    std::cerr << "split N=" << p.sites.size() << ": diagrams " << number(f.diagram_ms) << " ms, jacobian "
              << number(f.jacobian_ms) << " ms, factorisation " << number(f.factorisation_ms) << " ms, solves "
              << number(f.linear_solve_ms) << " ms of " << number(f.total_ms) << " ms\n";
}

int run_goal(const GoalOptions& o) {
    const Problem p = make_goal_problem(o);
    if (!o.write_sites.empty()) {
        std::ofstream file(o.write_sites);
        file << "x,y\n";
        for (const Vec2& s : p.sites) file << format_double(s.x) << "," << format_double(s.y) << "\n";
        if (!file) throw Error("cannot write " + o.write_sites);
        return 0;
    }
    if (o.start != "cold" && o.start != "balls") throw Error("--start " + o.start + ": cold or balls");
    const std::vector<double> balls = o.start == "balls" ? cold_start_weights(p.targets, p.free_surface) : std::vector<double>{};
    CsvOut out(o.out, "n,problem,linear_solver,line_search,start,tolerance,repeat,status,reason,evaluations,newton_steps,"
                      "rejected_steps,seconds,diagram_seconds,factorisation_seconds,final_error,peak_rss_mib,threads");
    for (const double tolerance : o.tolerances) {
        for (int k = 1; k <= o.repeat; ++k) {
            OtDef def = make_def(OtMethod::newton, p.free_surface, tolerance, o.max_evaluations);
            def.solver.linear_solver = parse_name<NewtonLinearSolver>(o.linear_solver);
            def.solver.line_search = parse_name<NewtonLineSearch>(o.line_search);
            def.update_diagrams = !o.no_diagram_update;
            OtSolver solver;   // a fresh one per solve: a cold solve keeps no triangulation from the last
            const OtResult r = solver.solve(p.sites, p.targets, def, balls);
            const DiagramBuildCounts counts = solver.diagram_counts();
            std::cerr << "goal " << o.problem << " N=" << o.n << " " << o.linear_solver << " " << o.line_search << " "
                      << o.start << " tol " << number(tolerance) << ": " << to_string(r.status) << ", " << r.evaluations
                      << " evaluations, " << number(seconds_of(r)) << " s, peak " << number(peak_rss_mib()) << " MiB"
                      << (r.reason.empty() ? "" : " (" + r.reason + ")") << "; diagrams: " << counts.rebuilds << " inserted, "
                      << counts.updates << " updated (" << counts.flips << " flips), " << counts.fallbacks << " updates given up, "
                      << number(counts.triangulation_ms) << " ms in triangulations\n";
            out.row({std::to_string(o.n), o.problem, o.linear_solver, o.line_search, o.start, number(tolerance), std::to_string(k),
                     std::string(to_string(r.status)), csv_text(r.reason), std::to_string(r.evaluations),
                     std::to_string(r.newton_steps), std::to_string(r.profile.rejected_steps), number(seconds_of(r)),
                     number(r.profile.diagram_ms / 1000.0), number(r.profile.factorisation_ms / 1000.0),
                     number(r.max_relative_area_error), number(peak_rss_mib()), std::to_string(thread_count())});
            const bool last = tolerance == o.tolerances.back() && k == o.repeat;
            if (!o.split.empty() && last && !r.weights.empty()) write_split(o, p, r);
            if (!o.history.empty() && last) {
                CsvOut history(o.history, "n,problem,line_search,start,entry,error,step_size");
                for (std::size_t e = 0; e < r.error_history.size(); ++e)
                    history.row({std::to_string(o.n), o.problem, o.line_search, o.start, std::to_string(e),
                                 number(r.error_history[e]), e > 0 ? number(r.step_sizes[e - 1]) : ""});
            }
        }
    }
    return 0;
}

// ---------------------------------------------------------------------------------------------------
// simulation: a preset stepped with the Stepper; one row per step

struct SimulationOptions {
    std::string preset = "dam-break";
    int particles = 10000;          // fluid.0.particles; 0: the preset's own count(s)
    long steps = 100;
    double tolerance = 0.0;         // the stepper's solver tolerance; 0: the preset's (the layout always uses the preset's)
    std::string warm_start = "predicted";
    double max_cfl = -1.0;          // < 0: the preset's simulation.max_cfl
    std::string method;             // empty: the preset's solver.method
    std::vector<std::string> overrides;  // more scene overrides, "key=value"
    int refine = 1;                 // > 1: dt / refine and steps × refine, a row every `refine` steps (a reference run)
    std::string out = "-";
};

int run_simulation(const SimulationOptions& o) {
    std::vector<std::string> overrides = o.overrides;
    if (o.particles > 0) overrides.push_back("fluid.0.particles=" + std::to_string(o.particles));
    if (!o.method.empty()) overrides.push_back("solver.method=" + o.method);
    auto start = Clock::now();
    if (o.refine < 1) throw Error("--refine must be at least 1");
    const SceneDef preset = preset_scene(o.preset, overrides);
    if (o.refine > 1) overrides.push_back("simulation.dt=" + format_double(preset.simulation.dt / o.refine));
    const SceneDef scene = preset_scene(o.preset, overrides);
    const long steps = (o.steps > 0 ? o.steps : preset.simulation.steps) * o.refine;
    Simulation sim = make_simulation(scene);
    std::cerr << "simulation " << o.preset << ": " << sim.state.positions.size() << " particles, layout in "
              << number(seconds_since(start)) << " s\n";
    if (o.tolerance > 0.0) sim.stepper.solver.tolerance = o.tolerance;
    if (o.max_cfl >= 0.0) sim.stepper.max_cfl = o.max_cfl;
    sim.stepper.warm_start = parse_name<WarmStart>(o.warm_start);
    Stepper stepper(sim.stepper, sim.state);
    if (!stepper.initial_report().ok()) {
        std::cerr << "simulation: the initial solve failed: " << stepper.initial_report().message << "\n";
        return 1;
    }
    // How far particles move per step, in cell sizes h = sqrt(mean target area): what makes the previous
    // weights a good or a bad warm start.
    const double h = std::sqrt(std::accumulate(sim.stepper.target_areas.begin(), sim.stepper.target_areas.end(), 0.0) /
                               static_cast<double>(sim.stepper.target_areas.size()));
    const std::vector<Vec2> initial = stepper.state().positions;
    CsvOut out(o.out, "particles,step,status,evaluations,newton_steps,solve_ms,error,step_ms,threads,"
                      "start_had_empty_cells,start_error,step_sizes,mean_move_h,max_move_h,"
                      "preset,tolerance,warm_start,max_cfl,method,substeps,predict_ms,rejected_steps,com_x,com_y,"
                      "kinetic_energy,potential_energy,front_x,max_drift_h,refine,dt,integrator,adaptive,"
                      "max_relative_move,rejected_substeps,spring_energy,time");
    std::vector<Vec2> before = stepper.state().positions;
    int evaluations = 0, substeps = 0, rejected = 0, rejected_substeps = 0;
    double solve_ms = 0.0, predict_ms = 0.0, step_ms = 0.0, relative_move = 0.0;
    for (long k = 1; k <= steps; ++k) {
        start = Clock::now();
        const StepReport report = stepper.step();   // one dt (in sub-steps with max_cfl), then the solve there
        step_ms += 1e3 * seconds_since(start);
        if (!report.ok()) {
            std::cerr << "simulation: step " << k << " failed: " << report.message << "\n";
            return 1;
        }
        evaluations += report.profile.evaluations;
        substeps += report.profile.substeps;
        rejected += report.profile.solve.rejected_steps;
        solve_ms += report.profile.solve_ms;
        predict_ms += report.profile.predict_ms;
        rejected_substeps += report.profile.rejected_substeps;
        relative_move = std::max(relative_move, report.profile.max_relative_move);
        if (k % o.refine != 0) continue;
        const OtResult& r = stepper.solve();
        std::string alphas;
        for (double a : r.step_sizes) {
            if (!alphas.empty()) alphas += ' ';
            alphas += number(a);
        }
        double mean_move = 0.0, max_move = 0.0, front = -1e300, drift = 0.0;
        for (std::size_t i = 0; i < before.size(); ++i) {
            const Vec2 p = stepper.state().positions[i];
            const double move = norm(p - before[i]) / h;
            mean_move += move / static_cast<double>(before.size());
            max_move = std::max(max_move, move);
            front = std::max(front, p.x);
            drift = std::max(drift, norm(p - initial[i]) / h);
        }
        const Energies e = stepper.energies();
        const Vec2 com = stepper.centre_of_mass();
        out.row({std::to_string(before.size()), std::to_string(k / o.refine), std::string(to_string(r.status)),
                 std::to_string(evaluations), std::to_string(r.newton_steps), number(solve_ms),
                 number(r.max_relative_area_error), number(step_ms), std::to_string(thread_count()),
                 r.start_had_empty_cells ? "1" : "0", r.error_history.empty() ? "" : number(r.error_history.front()),
                 alphas, number(mean_move), number(max_move), o.preset, number(sim.stepper.solver.tolerance),
                 o.warm_start, number(sim.stepper.max_cfl), std::string(to_string(sim.stepper.solver.method)),
                 std::to_string(substeps), number(predict_ms), std::to_string(rejected), format_double(com.x),
                 format_double(com.y), format_double(e.kinetic), format_double(e.potential), format_double(front),
                 number(drift), std::to_string(o.refine), format_double(sim.stepper.dt * o.refine),
                 std::string(to_string(sim.stepper.integrator)), sim.stepper.adaptive ? "1" : "0",
                 number(relative_move), std::to_string(rejected_substeps), format_double(e.spring),
                 format_double(stepper.state().time)});
        before = stepper.state().positions;
        evaluations = substeps = rejected = rejected_substeps = 0;
        solve_ms = predict_ms = step_ms = relative_move = 0.0;
    }
    return 0;
}

// ---------------------------------------------------------------------------------------------------
// persistence: how much of a power diagram survives from one Newton iterate to the next (a cold solve of
// `goal`'s problem) and from one time step's solution to the next (a preset), which is what an
// incremental diagram (issue 18) could keep instead of rebuilding. One row per pair of diagrams.

struct PersistenceOptions {
    std::size_t n = 10000;
    std::string problem = "uniform";
    std::string preset;          // non-empty: the time steps of this preset instead of a cold solve
    int particles = 0;           // fluid.0.particles (0: the preset's)
    long steps = 20;
    std::string out = "-";
};

// Of b's edges (pairs of cells sharing a boundary of positive length), how many a had too; and how many
// cells are empty in exactly one of the two (a site hidden or shown again).
struct Overlap {
    std::size_t edges = 0, kept = 0, toggled = 0;
};

Overlap overlap(const PowerDiagram& a, const PowerDiagram& b) {
    Overlap o;
    o.edges = b.edges.size();
    std::size_t k = 0;
    for (const SharedEdge& e : b.edges) {
        while (k < a.edges.size() && (a.edges[k].i < e.i || (a.edges[k].i == e.i && a.edges[k].j < e.j))) ++k;
        if (k < a.edges.size() && a.edges[k].i == e.i && a.edges[k].j == e.j) ++o.kept;
    }
    for (std::size_t i = 0; i < std::min(a.cells.size(), b.cells.size()); ++i)
        if (a.cells[i].empty() != b.cells[i].empty()) ++o.toggled;
    return o;
}

int run_persistence(const PersistenceOptions& o) {
    CsvOut out(o.out, "source,n,pair,error_before,error_after,edges,kept_edges,kept_fraction,cells_shown_or_hidden");
    const auto row = [&](const std::string& source, std::size_t n, long pair, double before, double after,
                         const Overlap& v) {
        out.row({source, std::to_string(n), std::to_string(pair), number(before), number(after), std::to_string(v.edges),
                 std::to_string(v.kept), number(static_cast<double>(v.kept) / static_cast<double>(std::max<std::size_t>(1, v.edges))),
                 std::to_string(v.toggled)});
    };
    if (o.preset.empty()) {
        // A solve stopped after k diagrams returns its last accepted iterate: k = 1, 2, … shows them all.
        GoalOptions g;
        g.n = o.n;
        g.problem = o.problem;
        const Problem p = make_goal_problem(g);
        std::optional<OtResult> previous;
        long pair = 0;
        for (int k = 1; k <= 200; ++k) {
            const OtDef def = make_def(OtMethod::newton, p.free_surface, 1e-6, k);
            OtResult r = solve_ot(p.sites, p.targets, def);
            if (previous && r.newton_steps == previous->newton_steps) continue;   // a rejected trial
            if (previous) row(o.problem + " newton", p.sites.size(), ++pair, previous->max_relative_area_error,
                              r.max_relative_area_error, overlap(previous->diagram, r.diagram));
            const bool done = r.converged();
            previous = std::move(r);
            if (done) break;
        }
        return 0;
    }
    std::vector<std::string> overrides;
    if (o.particles > 0) overrides.push_back("fluid.0.particles=" + std::to_string(o.particles));
    const SceneDef scene = preset_scene(o.preset, overrides);
    Simulation sim = make_simulation(scene);
    Stepper stepper(sim.stepper, sim.state);
    if (!stepper.initial_report().ok()) throw Error("the initial solve failed: " + stepper.initial_report().message);
    PowerDiagram before = stepper.solve().diagram;
    double error = stepper.solve().max_relative_area_error;
    for (long k = 1; k <= o.steps; ++k) {
        const StepReport report = stepper.step();
        if (!report.ok()) throw Error("step " + std::to_string(k) + " failed: " + report.message);
        const OtResult& r = stepper.solve();
        row(o.preset + " steps", r.diagram.cells.size(), k, error, r.max_relative_area_error, overlap(before, r.diagram));
        before = r.diagram;
        error = r.max_relative_area_error;
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"otfluid-bench-solvers: OT solver benchmarks writing CSV (docs/benchmarks.md)", "otfluid-bench-solvers"};
    app.require_subcommand(1);
    int threads = 0;
    app.add_option("--threads", threads, "OpenMP threads (default: OpenMP's)");

    ConvergenceOptions conv;
    CLI::App* c = app.add_subcommand("convergence", "evaluations and seconds to each tolerance, one (method, N, start)");
    c->add_option("--method", conv.method, "newton | lbfgs");
    c->add_option("--n", conv.n, "sites (warm-grid: rounded to a square)");
    c->add_option("--start", conv.start, "cold | cold-air | warm-grid | warm-random");
    c->add_option("--timing", conv.timing, "per-tolerance (a solve per tolerance) | proportional (time ∝ evaluations)");
    c->add_option("--max-evaluations", conv.max_evaluations, "cap on diagrams per solve");
    c->add_option("--time-cap", conv.time_cap, "seconds per solve, turned into an evaluation cap (0: none)");
    c->add_option("--rerun-budget", conv.rerun_budget, "seconds: longer per-tolerance reruns are attributed proportionally");
    c->add_option("--tolerance", conv.tolerances, "tolerances (repeat)");
    c->add_option("--out", conv.out, "CSV to append to (- for stdout)");
    c->add_option("--history", conv.history, "CSV of the full run's error history to append to");

    GoalOptions goal;
    CLI::App* g = app.add_subcommand("goal", "Newton cold starts, uniform sites or a free-surface blob: time, evaluations, peak RSS");
    g->add_option("--n", goal.n, "sites");
    g->add_option("--problem", goal.problem, "uniform (no air) | blob (a disk of fluid, free surface)");
    g->add_option("--start", goal.start, "cold (the solver's own) | balls (λ/π passed as initial weights: no volume fit)");
    g->add_option("--tolerance", goal.tolerances, "tolerances (repeat); one solve each");
    g->add_option("--linear-solver", goal.linear_solver, names_text<NewtonLinearSolver>());
    g->add_option("--line-search", goal.line_search, names_text<NewtonLineSearch>());
    g->add_option("--max-evaluations", goal.max_evaluations, "cap on diagrams per solve");
    g->add_option("--repeat", goal.repeat, "solves per tolerance, one row each");
    g->add_option("--out", goal.out, "CSV to append to (- for stdout)");
    g->add_option("--split", goal.split, "CSV to append the last solve's time per phase to (OtResult::profile)");
    g->add_option("--write-sites", goal.write_sites, "write the problem's sites as CSV x,y to this file and exit");
    g->add_option("--history", goal.history, "CSV to append the last solve's errors and step sizes to");
    g->add_flag("--no-diagram-update", goal.no_diagram_update, "every diagram a fresh insertion (OtDef::update_diagrams off)");

    SimulationOptions sim;
    CLI::App* s = app.add_subcommand("simulation", "warm-started solves of a preset stepped with the Stepper");
    s->add_option("--preset", sim.preset, "preset scene");
    s->add_option("--particles", sim.particles, "fluid.0.particles (0: the preset's)");
    s->add_option("--steps", sim.steps, "steps (0: the preset's)");
    s->add_option("--refine", sim.refine, "dt / refine, steps × refine, a row every refine steps (a reference run)");
    s->add_option("--tolerance", sim.tolerance, "the stepper's solver tolerance (0: the preset's)");
    s->add_option("--warm-start", sim.warm_start, "previous | extrapolated | predicted");
    s->add_option("--max-cfl", sim.max_cfl, "simulation.max_cfl (default: the preset's)");
    s->add_option("--method", sim.method, "solver.method (default: the preset's)");
    s->add_option("--set", sim.overrides, "more scene overrides key=value (repeat)");
    s->add_option("--out", sim.out, "CSV to append to (- for stdout)");

    PersistenceOptions persistence;
    CLI::App* q = app.add_subcommand("persistence", "edges kept from one Newton iterate (or time step) to the next");
    q->add_option("--n", persistence.n, "sites (a cold solve of goal's problem)");
    q->add_option("--problem", persistence.problem, "uniform | blob");
    q->add_option("--preset", persistence.preset, "a preset's time steps instead of a cold solve");
    q->add_option("--particles", persistence.particles, "fluid.0.particles (0: the preset's)");
    q->add_option("--steps", persistence.steps, "time steps (with --preset)");
    q->add_option("--out", persistence.out, "CSV to append to (- for stdout)");

    CLI11_PARSE(app, argc, argv);
    try {
        if (threads > 0) set_thread_count(threads);
        if (c->parsed()) return run_convergence(conv);
        if (g->parsed()) return run_goal(goal);
        if (q->parsed()) return run_persistence(persistence);
        return run_simulation(sim);
    } catch (const std::exception& e) {
        std::cerr << "otfluid-bench-solvers: " << e.what() << "\n";
        return 2;
    }
}
