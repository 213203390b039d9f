// otfluid-run's two commands. main.cpp owns the CLI11 app and maps what the commands return (or throw) to
// the exit codes below; each command registers its own options.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace otfluid_run {

// The process exit codes (docs/cli.md, "Exit codes").
enum ExitCode : int {
    exit_ok = 0,          // success (also --help, --version, --list-presets, --list-keys)
    exit_failed = 1,      // the solve did not converge / the simulation failed; results written so far kept
    exit_bad_input = 2,   // bad flags, scene or input file; nothing written
    exit_signal_base = 128,   // a run stopped by SIGINT (130) or SIGTERM (143): 128 + the signal
};

// `otfluid-run solve ...`: one OT solve from a CSV file of sites (solve_command.cpp).
struct SolveOptions {
    std::string sites;
    std::string targets;
    std::optional<double> fluid_volume;  // set: free surface
    std::string box = "0,0,1,1";
    // [solver] keys as overrides (--set solver.KEY=VALUE, and the flags that stand for one), read by the scene
    // schema on SolverDef's defaults; flag_names[k] is the flag that gave solver_overrides[k], or empty.
    std::vector<std::string> solver_overrides;
    std::vector<std::string> flag_names;
    std::string out;                     // "-": standard output
    std::string json;                    // a JSON summary: a file, "-" for standard output, empty for none
    std::string cells;                   // the cells' polygons as VTK PolyData (.vtp); empty for none
};
CLI::App* add_solve_command(CLI::App& app, SolveOptions& options);
int run_solve(const SolveOptions& options);

// `otfluid-run [SCENE.toml] [--preset NAME] ...`: a simulation run into an output folder (run_command.cpp).
struct RunOptions {
    std::string scene_file;
    std::optional<std::string> preset;   // set by --preset, even to "" (which is no preset)
    bool list_presets = false;
    std::optional<std::string> print_preset;   // --print-preset NAME: its scene file on stdout
    bool list_keys = false;
    std::string out = "otfluid-out";
    std::optional<std::string> resume;   // --resume DIR: continue the run in DIR (set even to "")
    std::vector<std::string> sets;       // --set KEY=VALUE, in order
    std::optional<int> threads;          // unset: OpenMP's default
    bool overwrite = false;
    bool quiet = false;
    // The flags that stand for a scene key (scene_flags.hpp), as overrides in the order given.
    std::vector<std::string> flag_overrides;
    std::vector<std::string> flag_names;  // the flag of each flag_overrides entry, for messages
    std::vector<CLI::Option*> options;    // every option of the run command, to refuse them with `solve`
};
void add_run_options(CLI::App& app, RunOptions& options);
int run_scene(const RunOptions& options);

}  // namespace otfluid_run
