// otfluid-run: simulations from scene files or presets into an output folder, and single OT solves.
//   otfluid-run                          the default preset (drop) into ./otfluid-out
//   otfluid-run SCENE.toml --steps 100   a scene file, with overrides
//   otfluid-run solve --sites s.csv --out r.csv
// Every command, flag, file format and exit code: docs/cli.md.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "interruption.hpp"
#include "otfluid/error.hpp"
#include "otfluid/version.hpp"

int main(int argc, char** argv) {
    otfluid_run::watch_broken_pipes();
    using namespace otfluid_run;
    CLI::App app{"otfluid-run: 2D free-surface fluids by semi-discrete optimal transport (Gallouet-Merigot).\n"
                 "Without a subcommand, runs a scene (a TOML file or a preset; default: the drop preset) into an "
                 "output folder. See docs/cli.md.",
                 "otfluid-run"};
    app.set_version_flag("--version", otfluid::version_string, "Print otfluid's version and exit");
    app.require_subcommand(0, 1);

    RunOptions run;
    add_run_options(app, run);
    SolveOptions solve;
    CLI::App* solve_command = add_solve_command(app, solve);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // CLI11 uses 0 for --help / --version and 100-127 for its errors: every error is bad input here.
        return app.exit(e) == 0 ? exit_ok : exit_bad_input;
    }

    try {
        if (solve_command->parsed()) {
            for (const CLI::Option* option : run.options)
                if (option->count() > 0) {
                    std::cerr << "otfluid-run: " << option->get_name() << " belongs to the run command, not to solve\n"
                              << "Run with --help for more information.\n";
                    return exit_bad_input;
                }
            return run_solve(solve);
        }
        return run_scene(run);
    } catch (const otfluid::Error& e) {
        // The commands catch what happens once they have started writing; anything here is bad input.
        std::cerr << "otfluid-run: " << e.what() << "\n";
        return exit_bad_input;
    } catch (const std::bad_alloc&) {
        std::cerr << "otfluid-run: out of memory\n";
        return exit_failed;
    } catch (const std::exception& e) {
        std::cerr << "otfluid-run: internal error: " << e.what() << "\n";
        return exit_failed;
    }
}
