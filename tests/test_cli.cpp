// otfluid-run end to end: the binary run with std::system in a scratch folder, its exit codes and
// messages, and every file it writes read back (CSV with read_csv / read_state_dump, PNG with libpng, GIF
// with giflib, scene.toml with load_scene). Scenes are kept to 100-200 particles and a few steps.
#include <gif_lib.h>
#include <png.h>
#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/cell_outline.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/version.hpp"
#include "scene_flags.hpp"
#include "cli_support.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

using namespace otfluid::test::cli;
using otfluid::test::read_text;
using otfluid::test::write_text;


#ifdef OTFLUID_RUN_EXE

TEST_CASE("otfluid-run --help, --version and --list-presets exit 0", "[cli]") {
    const fs::path folder = scratch_folder("help");
    const Outcome help = run_app(folder, "--help");
    CHECK(help.code == 0);
    CHECK_THAT(help.out, Contains("--preset") && Contains("solve"));
    const Outcome version = run_app(folder, "--version");
    CHECK(version.code == 0);
    CHECK_THAT(version.out, Contains(otfluid::version_string));
    const Outcome presets = run_app(folder, "--list-presets");
    CHECK(presets.code == 0);
    // Each preset's whole description, not its first line cut mid-sentence.
    for (const std::string& name : otfluid::preset_names()) {
        CHECK_THAT(presets.out, Contains(name));
        const std::string description = otfluid::preset_description(name);
        CHECK(description.ends_with("."));
        CHECK_THAT(presets.out, Contains(description));
    }
    const Outcome keys = run_app(folder, "--list-keys");
    CHECK(keys.code == 0);
    for (const otfluid::SceneKey& key : otfluid::scene_keys()) CHECK_THAT(keys.out, Contains(key.key + "  ("));
    CHECK(run_app(folder, "solve --help").code == 0);
    CHECK(files_under(folder) == std::vector<std::string>{"_stderr.txt", "_stdout.txt"});
}

TEST_CASE("otfluid-run solve: every site gets its target area, rows in input order", "[cli]") {
    const fs::path folder = scratch_folder("solve");
    const std::vector<otfluid::Vec2> sites = write_sites(folder / "sites.csv", 150, 7);
    const double tolerance = 1e-8;

    SECTION("fluid filling the box, uniform targets") {
        const Outcome outcome = run_app(folder, "solve --sites sites.csv --tolerance 1e-8 --out result.csv");
        REQUIRE(outcome.code == 0);
        const otfluid::CsvTable table = otfluid::read_csv(folder / "result.csv");
        CHECK(table.columns ==
              std::vector<std::string>{"x", "y", "weight", "area", "centroid_x", "centroid_y", "target_area"});
        CHECK(table.comments.empty());
        CHECK(read_text(folder / "result.csv").rfind("x,y,", 0) == 0);
        REQUIRE(table.rows.size() == sites.size());
        for (std::size_t i = 0; i < sites.size(); ++i) {
            CHECK(table.rows[i][0] == sites[i].x);
            CHECK(table.rows[i][1] == sites[i].y);
            CHECK(table.rows[i][6] == 1.0 / 150.0);
            CHECK(std::abs(table.rows[i][3] - table.rows[i][6]) <= tolerance * table.rows[i][6]);
        }
    }

    SECTION("free surface: the air line, and targets from a file") {
        std::string targets = "target_area\n";
        for (std::size_t i = 0; i < sites.size(); ++i)
            targets += otfluid::format_double(i % 2 == 0 ? 0.003 : 0.001) + "\n";   // Σ = 75 · 0.004 = 0.3
        write_text(folder / "targets.csv", targets);
        const Outcome outcome = run_app(
            folder, "solve --sites sites.csv --targets targets.csv --fluid-volume 0.3 --tolerance 1e-8 --out air.csv");
        REQUIRE(outcome.code == 0);
        CHECK(read_text(folder / "air.csv").rfind("# free_surface=true\n", 0) == 0);
        const otfluid::CsvTable table = otfluid::read_csv(folder / "air.csv");
        CHECK(table.comments.at("free_surface") == "true");
        REQUIRE(table.rows.size() == sites.size());
        for (std::size_t i = 0; i < sites.size(); ++i) {
            CHECK(table.rows[i][0] == sites[i].x);
            CHECK(table.rows[i][6] == (i % 2 == 0 ? 0.003 : 0.001));
            CHECK(std::abs(table.rows[i][3] - table.rows[i][6]) <= tolerance * table.rows[i][6]);
        }

        // The result is a valid input: its weights are the starting weights of a second solve.
        const Outcome again_stdout = run_app(folder, "solve --sites air.csv --targets targets.csv --fluid-volume 0.3 "
                                                     "--out - --json again.json");
        CHECK(again_stdout.code == 0);
        CHECK(again_stdout.out.rfind("# free_surface=true\nx,y,", 0) == 0);
        CHECK_THAT(again_stdout.err, Contains("converged") && Contains("wrote standard output"));
        const std::string json = read_text(folder / "again.json");
        CHECK_THAT(json, Contains("\"status\": \"converged\"") && Contains("\"sites\": 150") &&
                             Contains("\"free_surface\": true") && Contains("\"linear_solve_ms\"") &&
                             Contains("\"out\": \"-\""));
        CHECK_FALSE(has_non_finite_token(json));
        const Outcome again = run_app(
            folder, "solve --sites air.csv --targets targets.csv --fluid-volume 0.3 --solver lbfgs --out again.csv");
        CHECK(again.code == 0);
    }
}

TEST_CASE("otfluid-run solve: its options are a scene's [solver] table, with a scene's defaults", "[cli]") {
    const fs::path folder = scratch_folder("solve-solver-table");
    write_sites(folder / "sites.csv", 120, 5);
    const otfluid::SolverDef defaults;
    const auto json_of = [&](const std::string& options, const std::string& name) {
        const Outcome outcome = run_app(folder, "solve --sites sites.csv --fluid-volume 0.4 " + options + " --out " + name +
                                                    ".csv --json " + name + ".json");
        INFO(options << "\nstderr: " << outcome.err);
        REQUIRE(outcome.code == 0);
        return read_text(folder / (name + ".json"));
    };
    // No flag: a scene's default tolerance, not a solve-only one.
    CHECK_THAT(json_of("", "default"),
               Contains("\"tolerance\": " + otfluid::format_double(defaults.tolerance)) && Contains("\"converged\""));
    // A flag is the key it stands for: the same solve, byte for byte.
    json_of("--tolerance 1e-9", "flag");
    json_of("--set solver.tolerance=1e-9", "set");
    CHECK(read_text(folder / "flag.csv") == read_text(folder / "set.csv"));
    // Keys that have no flag of their own reach the solver: the KMT damping and L-BFGS's memory.
    const otfluid::CsvTable armijo = otfluid::read_csv(folder / "set.csv");
    CHECK_THAT(json_of("--tolerance 1e-9 --set solver.line_search=kmt", "kmt"), Contains("\"converged\""));
    const otfluid::CsvTable with_kmt = otfluid::read_csv(folder / "kmt.csv");
    REQUIRE(with_kmt.rows.size() == armijo.rows.size());
    for (std::size_t i = 0; i < armijo.rows.size(); ++i)
        CHECK(std::abs(with_kmt.rows[i][3] - armijo.rows[i][3]) <= 2e-9 * armijo.rows[i][6]);
    CHECK_THAT(json_of("--solver lbfgs --set solver.lbfgs_memory=7", "lbfgs"), Contains("\"solver\": \"lbfgs\""));
    // A key set with --set is the one the solve uses: two diagrams cannot reach 1e-12.
    const Outcome limited = run_app(folder, "solve --sites sites.csv --fluid-volume 0.4 --tolerance 1e-12 "
                                            "--set solver.max_evaluations=2 --out limited.csv --json limited.json");
    CHECK(limited.code == 1);
    CHECK_THAT(read_text(folder / "limited.json"), Contains("\"status\": \"limit_reached\"") && Contains("\"evaluations\": 2"));
    // Given twice, the later wins, as for scene overrides.
    CHECK_THAT(json_of("--tolerance 1e-3 --set solver.tolerance=1e-7", "later"), Contains("\"tolerance\": 1e-07"));
}

TEST_CASE("otfluid-run solve: bad input exits 2, names the problem and writes nothing", "[cli]") {
    const fs::path folder = scratch_folder("solve-bad");
    write_sites(folder / "sites.csv", 20, 3);
    write_text(folder / "outside.csv", "x,y\n0.5,0.5\n1.5,0.25\n");
    write_text(folder / "nan.csv", "x,y\n0.5,0.5\nnan,0.25\n");
    write_text(folder / "malformed.csv", "x,y\n0.5,0.5\n0.25\n");

    struct Case {
        std::string arguments;
        std::vector<std::string> message;
    };
    const std::vector<Case> cases = {
        {"--sites outside.csv", {"outside.csv:3", "1.5", "outside the box"}},
        {"--sites nan.csv", {"nan.csv:3", "nan"}},
        {"--sites malformed.csv", {"malformed.csv:3"}},
        {"--sites sites.csv --solver foo", {"--solver", "foo"}},
        {"--sites sites.csv --tolerance 0", {"--tolerance 0", "positive"}},
        {"--sites sites.csv --bogus", {"--bogus"}},
        {"--sites sites.csv --fluid-volume 1.5", {"--fluid-volume 1.5"}},
        {"--sites missing.csv", {"missing.csv"}},
        {"--sites .", {"is a folder"}},
        {"--sites /dev/zero", {"/dev/zero", "not a regular file"}},
        {"--sites sites.csv --backend voronoi", {"--backend", "voronoi"}},
        {"--sites sites.csv --set solver.bogus=1", {"--set solver.bogus=1", "unknown key solver.bogus"}},
        {"--sites sites.csv --set simulation.dt=1", {"--set simulation.dt=1", "unknown key simulation"}},
        {"--sites sites.csv --set solver.lbfgs_memory=0", {"solver.lbfgs_memory = 0"}},
        {"--sites sites.csv --max-evaluations 0", {"--max-evaluations 0 stands for --set solver.max_evaluations=0"}},
    };
    for (const Case& c : cases) {
        const Outcome outcome = run_app(folder, "solve " + c.arguments + " --out result.csv");
        INFO(c.arguments << "\nstderr: " << outcome.err);
        CHECK(outcome.code == 2);
        for (const std::string& part : c.message) CHECK_THAT(outcome.err, Contains(part));
        CHECK_FALSE(fs::exists(folder / "result.csv"));
    }
    // Output paths that are not a file to write.
    fs::create_directories(folder / "taken");
    fs::create_symlink("elsewhere.csv", folder / "link.csv");
    for (const auto& [out, message] : std::vector<std::pair<std::string, std::string>>{
             {"''", "must name a file"}, {"taken", "is a folder"}, {"link.csv", "symbolic link"},
             {"/dev/null", "not a regular file"}, {"no/such/folder/x.csv", "does not exist"}}) {
        const Outcome outcome = run_app(folder, "solve --sites sites.csv --out " + out);
        INFO(out << "\nstderr: " << outcome.err);
        CHECK(outcome.code == 2);
        CHECK_THAT(outcome.err, Contains(message));
    }
    CHECK_FALSE(fs::exists(folder / "elsewhere.csv"));
    CHECK(run_app(folder, "solve --sites sites.csv --out - --json -").code == 2);
}

TEST_CASE("otfluid-run: a short run writes metrics, frames, the animation, dumps, scene and summary", "[cli]") {
    const fs::path folder = scratch_folder("run");
    const Outcome outcome = run_app(folder, small_drop + " --steps 3 --image-size 64 --frame-every 1 --out out");
    REQUIRE(outcome.code == 0);
    const fs::path out = folder / "out";

    const std::vector<std::string> overrides = {"fluid.0.particles=150", "simulation.steps=3", "output.frame_every=1",
                                                "output.image_size=64"};
    const otfluid::SceneDef expected = otfluid::preset_scene("drop", overrides);
    const otfluid::SceneDef resolved = otfluid::load_scene(out / "scene.toml");
    CHECK(resolved == expected);
    CHECK(resolved.simulation.steps == 3);

    const Metrics metrics = read_metrics(out / "metrics.csv");
    CHECK(metrics.columns ==
          std::vector<std::string>{"step", "time", "solver", "diagram_evaluations", "substeps", "rejected_substeps",
                                   "max_relative_move", "max_relative_area_error", "fluid_volume", "kinetic_energy", "potential_energy", "spring_energy", "total_energy",
                                   "com_x", "com_y", "solve_ms", "integrate_ms", "walls_ms", "predict_ms", "output_ms",
                                   "solve_start_ms", "solve_jacobian_ms", "solve_factorisation_ms",
                                   "solve_linear_solve_ms", "solve_line_search_ms", "solve_diagram_ms"});
    REQUIRE(metrics.rows.size() == 4);
    for (std::size_t k = 0; k < 4; ++k) {
        CHECK(metrics.number(k, "step") == static_cast<double>(k));
        CHECK(metrics.number(k, "time") == otfluid::rounded(static_cast<double>(k) * expected.simulation.dt, 15));
        CHECK(metrics.rows[k][2] == "newton");
        CHECK(metrics.number(k, "max_relative_area_error") <= expected.solver.tolerance);
        CHECK(std::abs(metrics.number(k, "fluid_volume") - expected.fluid_volume()) <= 1e-5 * expected.fluid_volume());
    }
    CHECK(metrics.number(0, "kinetic_energy") == 0.0);
    CHECK(metrics.number(3, "kinetic_energy") > 0.0);
    // Row k carries the timings of the step that led to state k: none led to state 0.
    CHECK(metrics.number(0, "integrate_ms") == 0.0);

    for (int f = 0; f < 4; ++f) {
        const fs::path png = out / "frames" / ("frame_0000" + std::to_string(f) + ".png");
        REQUIRE(fs::exists(png));
        const PngSize size = decode_png(png);
        CHECK(size.width == 64);
        CHECK(size.height == 64);
    }
    const GifContents gif = decode_gif(out / "animation.gif");
    CHECK(gif.frames == 4);
    CHECK(gif.width == 64);
    CHECK(gif.height == 64);
    for (const int delay : gif.delays) CHECK(delay == otfluid::gif_delay_centiseconds(expected.simulation.dt, 1));

    // dump_every = 0: the final state only.
    CHECK(files_under(out / "state") == std::vector<std::string>{"step_00003.csv"});
    const otfluid::StateDump dump = otfluid::read_state_dump(out / "state" / "step_00003.csv");
    CHECK(dump.size() == 150);
    CHECK(dump.free_surface);
    CHECK(read_text(out / "state" / "step_00003.csv").rfind("# free_surface=true\n", 0) == 0);
    for (std::size_t i = 0; i < dump.size(); ++i)
        CHECK(std::abs(dump.areas[i] - dump.target_areas[i]) <= expected.solver.tolerance * dump.target_areas[i]);

    const std::string summary = read_text(out / "summary.json");
    CHECK_THAT(summary, Contains("\"status\": \"ok\"") && Contains("\"exit_code\": 0") &&
                            Contains("\"steps_completed\": 3") && Contains("\"particles\": 150") &&
                            Contains(std::string("\"otfluid_version\": \"") + otfluid::version_string + "\""));
    CHECK_FALSE(has_non_finite_token(summary));
    CHECK(files_under(out) == std::vector<std::string>{"animation.gif", "frames/frame_00000.png",
                                                       "frames/frame_00001.png", "frames/frame_00002.png",
                                                       "frames/frame_00003.png", "metrics.csv", "scene.toml",
                                                       "state/step_00003.csv", "summary.json"});

    // The resolved scene runs again as it is, to the same metrics.
    const Outcome rerun = run_app(folder, "out/scene.toml --quiet --out again");
    REQUIRE(rerun.code == 0);
    CHECK(without_timings(read_text(folder / "again" / "metrics.csv")) ==
          without_timings(read_text(out / "metrics.csv")));
}

TEST_CASE("otfluid-run: the probe tables are metrics.csv's last columns, measured on each step's state", "[cli]") {
    const fs::path folder = scratch_folder("probes");
    std::string scene(otfluid::preset_text("drop"));
    scene += "\n[[probe]]\nkind = \"front\"\nname = \"right_front\"\n"
             "\n[[probe]]\nkind = \"wall_force\"\nname = \"floor\"\nwall = \"floor\"\n";
    write_text(folder / "probes.toml", scene);
    const Outcome outcome = run_app(folder, "probes.toml --set fluid.0.particles=150 --steps 4 --no-frames --no-gif --quiet --out out");
    INFO(outcome.err);
    REQUIRE(outcome.code == 0);
    const Metrics metrics = read_metrics(folder / "out" / "metrics.csv");
    const std::vector<std::string> last(metrics.columns.end() - 3, metrics.columns.end());
    CHECK(last == std::vector<std::string>{"right_front", "floor_x", "floor_y"});
    REQUIRE(metrics.rows.size() == 5);
    // The front of the final row is max_i (x_i + h/2) over the final dump's particles, h = sqrt(λ_i).
    const otfluid::StateDump dump = otfluid::read_state_dump(folder / "out" / "state" / "step_00004.csv");
    double front = -1.0;
    for (std::size_t i = 0; i < dump.size(); ++i)
        front = std::max(front, dump.state.positions[i].x + 0.5 * std::sqrt(dump.target_areas[i]));
    CHECK(metrics.number(4, "right_front") == front);
    // A falling drop does not touch the floor: no force on it.
    for (std::size_t k = 0; k < metrics.rows.size(); ++k) {
        CHECK(metrics.number(k, "floor_x") == 0.0);
        CHECK(metrics.number(k, "floor_y") == 0.0);
    }
    // A scene without probes has none of these columns.
    const Outcome plain = run_app(folder, small_drop + " --steps 1 --no-frames --no-gif --out plain");
    REQUIRE(plain.code == 0);
    const Metrics without = read_metrics(folder / "plain" / "metrics.csv");
    CHECK(without.columns.size() + 3 == metrics.columns.size());
}

TEST_CASE("otfluid-run: dumps every N steps, frames only to the GIF", "[cli]") {
    const fs::path folder = scratch_folder("dumps");
    const Outcome outcome =
        run_app(folder, small_drop + " --steps 5 --dump-every 2 --no-frames --image-size 32 --frame-every 2 --out out");
    REQUIRE(outcome.code == 0);
    CHECK(files_under(folder / "out") ==
          std::vector<std::string>{"animation.gif", "metrics.csv", "scene.toml", "state/step_00000.csv",
                                   "state/step_00002.csv", "state/step_00004.csv", "state/step_00005.csv",
                                   "summary.json"});
    CHECK(decode_gif(folder / "out" / "animation.gif").frames == 4);   // steps 0, 2, 4 and the final state 5
    CHECK(read_metrics(folder / "out" / "metrics.csv").rows.size() == 6);
}

TEST_CASE("otfluid-run: output intervals in seconds give the frames and dumps of their counts of steps", "[cli]") {
    // drop: dt = 0.005, so 0.01 s is 2 steps, as in the test above.
    const fs::path folder = scratch_folder("intervals");
    const Outcome outcome = run_app(folder, small_drop + " --steps 5 --set output.dump_interval=0.01 --no-frames "
                                                         "--image-size 32 --set output.frame_interval=0.01 --out out");
    REQUIRE(outcome.code == 0);
    CHECK(files_under(folder / "out") ==
          std::vector<std::string>{"animation.gif", "metrics.csv", "scene.toml", "state/step_00000.csv",
                                   "state/step_00002.csv", "state/step_00004.csv", "state/step_00005.csv",
                                   "summary.json"});
    CHECK(decode_gif(folder / "out" / "animation.gif").frames == 4);
    const otfluid::SceneDef written = otfluid::load_scene(folder / "out" / "scene.toml");
    CHECK(written.output.dump_every == 2);
    CHECK(written.output.dump_interval == 0.01);
    // --frame-every wins over the interval of the scene file; an interval that is not whole steps exits 2.
    const Outcome counted = run_app(folder, "out/scene.toml --frame-every 5 --quiet --out counted");
    REQUIRE(counted.code == 0);
    CHECK(decode_gif(folder / "counted" / "animation.gif").frames == 2);
    const Outcome bad = run_app(folder, small_drop + " --steps 5 --set output.frame_interval=0.012 --out bad");
    CHECK(bad.code == 2);
    CHECK_THAT(bad.err, Contains("output.frame_interval = 0.012 s is not a whole number of steps") &&
                            Contains("frame_interval / dt = 2.4"));
    CHECK_FALSE(fs::exists(folder / "bad"));
}

TEST_CASE("otfluid-run: metrics.csv reports each step's sub-steps, kept and rejected, and its largest relative move", "[cli][substeps]") {
    // The adaptive drop at 200 particles rejects sub-steps after its impact (steps 74 and 77 here); each row
    // must be the StepProfile of the stepper's own step, which the library run recomputes.
    const fs::path folder = scratch_folder("substeps");
    const std::vector<std::string> keys = {"fluid.0.particles=200", "simulation.adaptive=true", "simulation.steps=78"};
    std::string run = "--preset drop --no-frames --no-gif --quiet --out out";
    for (const std::string& key : keys) run += " --set " + key;
    const Outcome outcome = run_app(folder, run);
    REQUIRE(outcome.code == 0);
    const Metrics metrics = read_metrics(folder / "out" / "metrics.csv");
    REQUIRE(metrics.rows.size() == 79);
    const otfluid::Simulation simulation = otfluid::make_simulation(otfluid::preset_scene("drop", keys));
    otfluid::Stepper stepper(simulation.stepper, simulation.state);
    CHECK(metrics.number(0, "rejected_substeps") == 0.0);
    CHECK(metrics.number(0, "max_relative_move") == 0.0);
    int rejected = 0, split = 0;
    for (std::size_t k = 1; k < metrics.rows.size(); ++k) {
        INFO("step " << k);
        const otfluid::StepReport report = stepper.step();
        REQUIRE(report.ok());
        CHECK(metrics.number(k, "substeps") == report.profile.substeps);
        CHECK(metrics.number(k, "rejected_substeps") == report.profile.rejected_substeps);
        CHECK(metrics.number(k, "max_relative_move") == report.profile.max_relative_move);
        if (k > 1) CHECK(report.profile.max_relative_move > 0.0);
        rejected += report.profile.rejected_substeps;
        split += report.profile.substeps > 1;
    }
    CHECK(rejected > 0);
    CHECK(split > 0);
}

TEST_CASE("otfluid-run: output.interior_air adds the interior-air columns and changes nothing else", "[cli]") {
    // Without the key nothing of it is computed; with it every solve keeps its boundaries to trace the
    // free surface, which must not change the solves (the same diagrams, the same numbers).
    const fs::path folder = scratch_folder("interior-air");
    const std::string run = small_drop + " --steps 4 --frame-every 2 --image-size 32 --no-gif";
    REQUIRE(run_app(folder, run + " --out plain").code == 0);
    REQUIRE(run_app(folder, run + " --set output.interior_air=true --out air").code == 0);
    const Metrics plain = read_metrics(folder / "plain" / "metrics.csv");
    const Metrics air = read_metrics(folder / "air" / "metrics.csv");
    REQUIRE(plain.rows.size() == 5);
    REQUIRE(air.rows.size() == 5);
    const std::vector<std::string> extra = {"isolated_cells", "surface_cells", "air_pockets", "interior_air", "fluid_fraction"};
    std::vector<std::string> expected = plain.columns;
    expected.insert(expected.end(), extra.begin(), extra.end());
    CHECK(air.columns == expected);
    for (const std::string& column : extra)
        CHECK(std::find(plain.columns.begin(), plain.columns.end(), column) == plain.columns.end());
    for (std::size_t k = 0; k < 5; ++k) {
        INFO("step " << k);
        for (const std::string& column : plain.columns)
            if (!column.ends_with("_ms") && column != "solver") CHECK(plain.number(k, column) == air.number(k, column));
        // A settled drop starts at zero pressure, with pockets between its cells (docs/cli.md).
        CHECK(air.number(k, "surface_cells") > 0.0);
        CHECK(air.number(k, "air_pockets") >= 0.0);
        CHECK(air.number(k, "fluid_fraction") > 0.9);
        CHECK(air.number(k, "fluid_fraction") <= 1.0);
        CHECK_THAT(air.number(k, "fluid_fraction"),
                   Catch::Matchers::WithinRel(air.number(k, "fluid_volume") /
                                                  (air.number(k, "fluid_volume") + air.number(k, "interior_air")),
                                              1e-12));
    }
}

TEST_CASE("the README's solve command runs as written on the shipped scenes/sites.csv, and its cells add up", "[cli]") {
    const fs::path source = OTFLUID_SOURCE_DIR;
    const fs::path folder = scratch_folder("readme-solve");
    fs::create_directories(folder / "scenes");
    fs::copy_file(source / "scenes" / "sites.csv", folder / "scenes" / "sites.csv", fs::copy_options::overwrite_existing);
    std::string command;
    for (const std::string& line : lines_of(read_text(source / "README.md")))
        if (line.starts_with("otfluid-run solve ")) command = line.substr(line.find(' ') + 1, line.find('#') - line.find(' ') - 1);
    REQUIRE_THAT(command, Contains("--sites scenes/sites.csv") && Contains("--cells cells.vtp"));
    const Outcome solved = run_app(folder, command);
    REQUIRE(solved.code == 0);
    const otfluid::CsvTable sites = otfluid::read_csv(folder / "scenes" / "sites.csv");
    const otfluid::CsvTable cells = otfluid::read_csv(folder / "cells.csv");
    REQUIRE(cells.rows.size() == sites.rows.size());
    // The free surface's volume (--fluid-volume 0.3) shared equally, cell by cell.
    const std::vector<double> areas = cells.column("area");
    double total = 0.0;
    for (const double a : areas) {
        CHECK(a == Approx(0.3 / static_cast<double>(sites.rows.size())).epsilon(1e-6));
        total += a;
    }
    CHECK(total == Approx(0.3).epsilon(1e-6));
    // One polygon per cell, and the same solve with and without the polygons kept.
    const std::string vtp = read_text(folder / "cells.vtp");
    CHECK_THAT(vtp, Contains("NumberOfPolys=\"" + std::to_string(sites.rows.size()) + "\""));
    const std::string with_cells = read_text(folder / "cells.csv");
    REQUIRE(run_app(folder, "solve --sites scenes/sites.csv --fluid-volume 0.3 --out plain.csv").code == 0);
    CHECK(read_text(folder / "plain.csv") == with_cells);
    const Outcome bad = run_app(folder, "solve --sites scenes/sites.csv --out r.csv --cells cells.txt");
    CHECK(bad.code == 2);
    CHECK_THAT(bad.err, Contains("--cells cells.txt") && Contains(".vtp") && Contains(".csv"));
    CHECK_FALSE(fs::exists(folder / "r.csv"));
    // The same polygons as a CSV table: one per cell, each with the cell's area up to what the arcs' chords
    // lose, at most r L θ²/12 ≤ π w θ²/6 for arcs of the disk of radius r = √w (L ≤ 2πr).
    REQUIRE(run_app(folder, "solve --sites scenes/sites.csv --fluid-volume 0.3 --out c.csv --cells polygons.csv").code == 0);
    const otfluid::CsvTable polygons = otfluid::read_csv(folder / "polygons.csv");
    const std::vector<double> particle = polygons.column("particle"), x = polygons.column("x"), y = polygons.column("y");
    std::vector<double> twice_area(sites.rows.size(), 0.0);
    for (std::size_t first = 0, last = 0; first < particle.size(); first = last) {
        while (last < particle.size() && particle[last] == particle[first]) ++last;
        for (std::size_t k = first + 1; k + 1 < last; ++k)   // a fan from the first vertex
            twice_area.at(static_cast<std::size_t>(particle[first])) +=
                (x[k] - x[first]) * (y[k + 1] - y[first]) - (x[k + 1] - x[first]) * (y[k] - y[first]);
    }
    const std::vector<double> weights = cells.column("weight");
    for (std::size_t i = 0; i < areas.size(); ++i) {
        const double chords = std::numbers::pi * weights[i] * otfluid::outline_max_arc_angle * otfluid::outline_max_arc_angle / 6.0;
        CHECK(0.5 * twice_area[i] <= areas[i] * (1.0 + 1e-9));
        CHECK(0.5 * twice_area[i] >= areas[i] - chords);
    }
}

TEST_CASE("otfluid-run: the stability warning printed on stderr is summary.json's warning", "[cli]") {
    const fs::path folder = scratch_folder("stability-warning");
    // ω dt = dt / (ε √ρ) = 0.03 / 0.0093 = 3.2, far above the stable ω dt = 1.
    const Outcome unstable = run_app(folder, small_drop + " --steps 2 --no-frames --no-gif --set simulation.dt=0.03 --out fast");
    const std::string prefix = "otfluid-run: warning: ";
    std::string printed;
    for (const std::string& line : lines_of(unstable.err))
        if (line.starts_with(prefix) && line.find("ω dt") != std::string::npos) printed = line.substr(prefix.size());
    REQUIRE_FALSE(printed.empty());
    CHECK_THAT(read_text(folder / "fast" / "summary.json"), Contains("\"warning\": " + otfluid::quoted_string(printed)));
    REQUIRE(run_app(folder, small_drop + " --steps 2 --no-frames --no-gif --out slow").code == 0);
    CHECK_THAT(read_text(folder / "slow" / "summary.json"), Contains("\"warning\": null"));
}

TEST_CASE("otfluid-run --print-preset prints a scene file that runs as the preset does", "[cli]") {
    const fs::path folder = scratch_folder("print-preset");
    for (const std::string& name : otfluid::preset_names()) {
        INFO(name);
        const Outcome printed = run_app(folder, "--print-preset " + name);
        REQUIRE(printed.code == 0);
        write_text(folder / (name + ".toml"), printed.out);
        CHECK(otfluid::to_toml(otfluid::load_scene(folder / (name + ".toml"))) == otfluid::to_toml(otfluid::preset_scene(name)));
    }
    const Outcome unknown = run_app(folder, "--print-preset nope");
    CHECK(unknown.code == 2);
    CHECK_THAT(unknown.err, Contains("unknown preset \"nope\""));
}

TEST_CASE("otfluid-run: a folder name that is not UTF-8 gives valid JSON, its bad bytes as U+FFFD", "[cli]") {
    const fs::path folder = scratch_folder("not-utf8");
    write_sites(folder / "sites.csv", 30, 4);
    // printf's octal escapes: the bytes 0xFF and 0xC3 (a lead byte without its continuation).
    const std::string name = "\"$(printf 'run\\377\\303x')\"";
    REQUIRE(run_app(folder, small_drop + " --steps 1 --no-frames --no-gif --out " + name).code == 0);
    REQUIRE(run_app(folder, "solve --sites sites.csv --out " + name + ".csv --json summary.json").code == 0);
    for (const fs::path& json : {folder / "run\xFF\xC3x" / "summary.json", folder / "summary.json"}) {
        INFO(json);
        const std::string text = read_text(json);
        CHECK(text.find('\xFF') == std::string::npos);
        CHECK_THAT(text, Contains("run\xEF\xBF\xBD\xEF\xBF\xBDx"));
    }
}

TEST_CASE("otfluid-run: plain runs into the default folder replace a finished run, never an unfinished one", "[cli]") {
    const fs::path folder = scratch_folder("default-folder");
    const std::string run = small_drop + " --no-frames --no-gif";
    REQUIRE(run_app(folder, run + " --steps 2").code == 0);
    const Outcome again = run_app(folder, run + " --steps 3");
    REQUIRE(again.code == 0);
    CHECK(read_metrics(folder / "otfluid-out" / "metrics.csv").rows.size() == 4);
    // Given --out, the same folder is refused as before.
    CHECK(run_app(folder, run + " --steps 3 --out otfluid-out").code == 2);
    // A run that did not reach its last step (here: failed) is kept.
    REQUIRE(run_app(folder, run + " --steps 5 --set simulation.dt=0.5 --overwrite").code == 1);
    const std::string failed = read_text(folder / "otfluid-out" / "metrics.csv");
    const Outcome refused = run_app(folder, run + " --steps 2");
    CHECK(refused.code == 2);
    CHECK_THAT(refused.err, Contains("already holds a run"));
    CHECK(read_text(folder / "otfluid-out" / "metrics.csv") == failed);
}

TEST_CASE("otfluid-run: an output folder holding a run is refused unless --overwrite", "[cli]") {
    const fs::path folder = scratch_folder("overwrite");
    REQUIRE(run_app(folder, small_drop + " --steps 1 --image-size 32 --out out").code == 0);
    write_text(folder / "out" / "notes.txt", "mine\n");
    const std::vector<std::string> before = files_under(folder / "out");
    const std::string metrics = read_text(folder / "out" / "metrics.csv");
    const auto written = fs::last_write_time(folder / "out" / "metrics.csv");

    const Outcome refused = run_app(folder, small_drop + " --steps 2 --out out");
    CHECK(refused.code == 2);
    CHECK_THAT(refused.err, Contains("already holds a run") && Contains("--overwrite"));
    CHECK(files_under(folder / "out") == before);
    CHECK(read_text(folder / "out" / "metrics.csv") == metrics);
    CHECK(fs::last_write_time(folder / "out" / "metrics.csv") == written);

    // --overwrite replaces the run's own files (frames/ goes with --no-frames) and nothing else.
    const Outcome replaced = run_app(folder, small_drop + " --steps 2 --no-frames --no-gif --out out --overwrite");
    REQUIRE(replaced.code == 0);
    CHECK(files_under(folder / "out") == std::vector<std::string>{"metrics.csv", "notes.txt", "scene.toml",
                                                                  "state/step_00002.csv", "summary.json"});
    CHECK(read_text(folder / "out" / "notes.txt") == "mine\n");
    CHECK(read_metrics(folder / "out" / "metrics.csv").rows.size() == 3);
}

TEST_CASE("otfluid-run: a bad scene or flag exits 2, names the problem and creates nothing", "[cli]") {
    const fs::path folder = scratch_folder("bad-scene");
    std::string text(otfluid::preset_text("drop"));
    const auto dt = text.find("\ndt = ");
    REQUIRE(dt != std::string::npos);
    text.replace(dt, text.find('\n', dt + 1) - dt, "\ndt = -0.5");
    write_text(folder / "bad.toml", text);

    struct Case {
        std::string arguments;
        std::vector<std::string> message;
    };
    const std::vector<Case> cases = {
        {"bad.toml", {"bad.toml:", "simulation.dt", "-0.5"}},
        {"missing.toml", {"missing.toml"}},
        {"--preset nope", {"nope"}},
        {"--preset drop --set simulation.nope=1", {"simulation.nope"}},
        {"--preset drop --steps -1", {"--steps -1", "simulation.steps"}},
        {"--preset drop --threads 0", {"--threads 0"}},
        {"--preset drop --solver foo", {"--solver", "foo"}},
        {"--preset drop --image-size 4", {"--image-size 4", "output.image_size"}},
        {"--preset drop --seed -1", {"--seed -1", "simulation.seed = -1", "out of range"}},
        {"--preset drop --steps 1.5", {"--steps 1.5", "expected an integer"}},
        {"--preset drop --steps 99999999999999999999", {"--steps 99999999999999999999"}},
        {"--preset drop --solver simplex", {"solver.method", "newton or lbfgs"}},
        {"--preset ''", {"unknown preset"}},
        {"--preset drop --bogus", {"--bogus"}},
        {"bad.toml --preset drop", {"not both"}},
    };
    for (const Case& c : cases) {
        const Outcome outcome = run_app(folder, c.arguments + " --out out");
        INFO(c.arguments << "\nstderr: " << outcome.err);
        CHECK(outcome.code == 2);
        for (const std::string& part : c.message) CHECK_THAT(outcome.err, Contains(part));
        CHECK_FALSE(fs::exists(folder / "out"));
    }
    // An empty --out would write into the current folder past the "already holds a run" guard.
    const Outcome empty_out = run_app(folder, "--preset drop --out ''");
    CHECK(empty_out.code == 2);
    CHECK_THAT(empty_out.err, Contains("--out must name a folder"));
    CHECK_FALSE(fs::exists(folder / "metrics.csv"));
}

TEST_CASE("otfluid-run: a run that fails exits 1, says where and why, and writes only finite files", "[cli]") {
    const fs::path folder = scratch_folder("blow-up");
    REQUIRE(has_non_finite_token("0,nan,1"));
    REQUIRE(has_non_finite_token("x = -inf\n"));
    REQUIRE_FALSE(has_non_finite_token("initial, finite, info"));
    struct Case {
        std::string overrides;
        std::string reason;
    };
    // dt = 0.5: gravity alone carries a particle past the floor and back out in the first step; a single
    // diagram evaluation cannot converge the first solve.
    const std::vector<Case> cases = {{"--set simulation.dt=0.5", "left_box"},
                                     {"--set solver.max_evaluations=1", "solve_failed"}};
    for (const Case& c : cases) {
        fs::remove_all(folder / "out");
        const Outcome outcome = run_app(folder, small_drop + " " + c.overrides + " --steps 5 --image-size 32 --out out");
        INFO(c.overrides << "\nstderr: " << outcome.err);
        CHECK(outcome.code == 1);
        CHECK_THAT(outcome.err, Contains("step 0") && Contains(c.reason) && Contains("out/"));
        const fs::path out = folder / "out";
        for (const std::string& file : files_under(out)) {
            INFO(file);
            const std::string text = read_text(out / file);
            if (file.ends_with(".csv") || file.ends_with(".json") || file.ends_with(".toml"))
                CHECK_FALSE(has_non_finite_token(text));
        }
        CHECK(read_metrics(out / "metrics.csv").rows.size() == 1);
        const otfluid::StateDump dump = otfluid::read_state_dump(out / "state" / "step_00000.csv");
        CHECK(dump.size() == 150);
        CHECK(decode_png(out / "frames" / "frame_00000.png").width == 32);
        CHECK(decode_gif(out / "animation.gif").frames == 1);
        CHECK(otfluid::load_scene(out / "scene.toml").name == "drop");
        const std::string summary = read_text(out / "summary.json");
        CHECK_THAT(summary, Contains("\"status\": \"failed\"") && Contains("\"exit_code\": 1") &&
                                Contains("\"steps_completed\": 0") && Contains(c.reason));
    }
}

TEST_CASE("otfluid-run: results do not depend on the thread count", "[cli]") {
    const fs::path folder = scratch_folder("threads");
    const std::string run = "--preset drop --set fluid.0.particles=200 --quiet --steps 4 --no-frames --no-gif";
    REQUIRE(run_app(folder, run + " --threads 1 --out one").code == 0);
    REQUIRE(run_app(folder, run + " --threads 2 --out two").code == 0);
    CHECK(without_timings(read_text(folder / "one" / "metrics.csv")) ==
          without_timings(read_text(folder / "two" / "metrics.csv")));
    CHECK(read_text(folder / "one" / "state" / "step_00004.csv") ==
          read_text(folder / "two" / "state" / "step_00004.csv"));
    CHECK(read_text(folder / "one" / "scene.toml") == read_text(folder / "two" / "scene.toml"));
}

TEST_CASE("otfluid-run: every preset runs a few steps at small N and its outputs parse", "[cli]") {
    for (const std::string& name : otfluid::preset_names()) {
        DYNAMIC_SECTION(name) {
            const fs::path folder = scratch_folder("preset-" + name);
            std::string arguments = "--preset " + name + " --steps 2 --frame-every 1 --image-size 48 --quiet --out out";
            const otfluid::SceneDef scene = otfluid::preset_scene(name);
            // Shrunk to keep the test fast (lattices to a count that fills their regions).
            for (const std::string& set : otfluid::test::small_preset_overrides(name, 120)) arguments += " --set " + set;
            const Outcome outcome = run_app(folder, arguments);
            INFO(outcome.err);
            REQUIRE(outcome.code == 0);
            const fs::path out = folder / "out";
            CHECK(read_metrics(out / "metrics.csv").rows.size() == 3);
            for (int f = 0; f < 3; ++f) {
                const PngSize size = decode_png(out / "frames" / ("frame_0000" + std::to_string(f) + ".png"));
                CHECK(size.width == 48);
                CHECK(size.height == 48);
            }
            CHECK(decode_gif(out / "animation.gif").frames == 3);
            const otfluid::StateDump dump = otfluid::read_state_dump(out / "state" / "step_00002.csv");
            CHECK(dump.free_surface == scene.free_surface());
            CHECK(otfluid::load_scene(out / "scene.toml").name == scene.name);
        }
    }
}

#endif  // OTFLUID_RUN_EXE

TEST_CASE("every flag that stands for a scene key names a key of the schema", "[cli]") {
    const std::vector<otfluid::SceneKey> keys = otfluid::scene_keys();
    for (const otfluid_run::SceneFlag& flag : otfluid_run::scene_flags) {
        INFO(flag.flag);
        CHECK(std::any_of(keys.begin(), keys.end(), [&](const otfluid::SceneKey& k) { return k.key == flag.key; }));
    }
}
