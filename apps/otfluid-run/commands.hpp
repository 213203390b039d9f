// otfluid-run's two commands. main.cpp owns the CLI11 app and maps what the commands return (or throw) to
// the exit codes below; each command registers its own options.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "otfluid/csv.hpp"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace otfluid_run {

// The process exit codes (docs/cli.md, "Exit codes").
enum ExitCode : int {
    exit_ok = 0,          // success (also --help, --version, --list-presets)
    exit_failed = 1,      // the solve did not converge / the simulation failed; results written so far kept
    exit_bad_input = 2,   // bad flags, scene or input file; nothing written
};

// A number for a message: shortest round-trip form, or nan / inf / -inf.
inline std::string number_text(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0.0 ? "inf" : "-inf";
    return otfluid::format_double(value);
}

// `otfluid-run solve ...`: one OT solve from a CSV file of sites (solve_command.cpp).
struct SolveOptions {
    std::string sites;
    std::string targets;
    std::optional<double> fluid_volume;  // set: free surface
    std::string box = "0,0,1,1";
    std::string solver = "newton";
    std::string diagram = "cgal";
    double tolerance = 1e-6;
    int max_evaluations = 500;
    std::string out;
};
CLI::App* add_solve_command(CLI::App& app, SolveOptions& options);
int run_solve(const SolveOptions& options);

// `otfluid-run [SCENE.toml] [--preset NAME] ...`: a simulation run into an output folder (run_command.cpp).
struct RunOptions {
    std::string scene_file;
    std::string preset;
    bool list_presets = false;
    std::string out = "otfluid-out";
    std::vector<std::string> sets;       // --set KEY=VALUE, in order
    std::optional<int> threads;          // unset: OpenMP's default
    bool overwrite = false;
    bool quiet = false;
    // The flags that stand for a scene key (--steps 10 = --set simulation.steps=10), in the order given.
    std::vector<std::string> flag_overrides;
    std::vector<std::string> flag_names;  // the flag of each flag_overrides entry, for messages
    std::vector<CLI::Option*> options;    // every option of the run command, to refuse them with `solve`
};
void add_run_options(CLI::App& app, RunOptions& options);
int run_scene(const RunOptions& options);

}  // namespace otfluid_run
