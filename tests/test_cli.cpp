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
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/csv.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/version.hpp"
#include "scene_flags.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

fs::path scratch_folder(const std::string& name) { return otfluid::test::scratch_folder("cli", name); }
using otfluid::test::read_text;
using otfluid::test::write_text;

#ifdef OTFLUID_RUN_EXE

struct Outcome {
    int code = -1;
    std::string out;
    std::string err;
};

// Runs otfluid-run with `arguments` (already shell-quoted where needed) from `folder`, stdout and stderr
// captured in files beside it.
Outcome run_app(const fs::path& folder, const std::string& arguments) {
    const fs::path out = folder / "_stdout.txt";
    const fs::path err = folder / "_stderr.txt";
    const std::string command = "cd '" + folder.string() + "' && '" OTFLUID_RUN_EXE "' " + arguments + " > '" +
                                out.string() + "' 2> '" + err.string() + "'";
    const int status = std::system(command.c_str());
    Outcome outcome;
    if (WIFEXITED(status)) outcome.code = WEXITSTATUS(status);
    outcome.out = read_text(out);
    outcome.err = read_text(err);
    INFO("otfluid-run " << arguments << "\nstdout: " << outcome.out << "\nstderr: " << outcome.err);
    return outcome;
}

// n random sites in the unit box, written as x,y in shortest round-trip form.
std::vector<otfluid::Vec2> write_sites(const fs::path& file, std::size_t n, std::uint64_t seed) {
    const std::vector<otfluid::Vec2> sites = otfluid::test::random_sites(n, seed);
    std::string text = "x,y\n";
    for (const otfluid::Vec2& p : sites) text += otfluid::format_double(p.x) + "," + otfluid::format_double(p.y) + "\n";
    write_text(file, text);
    return sites;
}

std::vector<std::string> split(const std::string& line, char separator) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, separator);) cells.push_back(cell);
    return cells;
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines = split(text, '\n');
    while (!lines.empty() && lines.back().empty()) lines.pop_back();
    return lines;
}

// metrics.csv: its header and rows, every cell a finite number except `solver` (newton / lbfgs).
struct Metrics {
    std::vector<std::string> columns;
    std::vector<std::vector<std::string>> rows;

    double number(std::size_t row, const std::string& column) const {
        const auto at = std::find(columns.begin(), columns.end(), column);
        REQUIRE(at != columns.end());
        const std::string& cell = rows[row][static_cast<std::size_t>(at - columns.begin())];
        double value = 0.0;
        const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
        REQUIRE((error == std::errc{} && end == cell.data() + cell.size()));
        return value;
    }
};

Metrics read_metrics(const fs::path& file) {
    const std::vector<std::string> lines = lines_of(read_text(file));
    REQUIRE_FALSE(lines.empty());
    Metrics metrics;
    metrics.columns = split(lines[0], ',');
    for (std::size_t k = 1; k < lines.size(); ++k) {
        metrics.rows.push_back(split(lines[k], ','));
        REQUIRE(metrics.rows.back().size() == metrics.columns.size());
    }
    for (std::size_t r = 0; r < metrics.rows.size(); ++r)
        for (const std::string& column : metrics.columns) {
            if (column == "solver") continue;
            const double value = metrics.number(r, column);
            REQUIRE(std::isfinite(value));
        }
    return metrics;
}

// The file without the columns whose names end in _ms (timings differ from run to run).
std::string without_timings(const std::string& text) {
    const std::vector<std::string> lines = lines_of(text);
    const std::vector<std::string> header = split(lines.at(0), ',');
    std::string out;
    for (const std::string& line : lines) {
        const std::vector<std::string> cells = split(line, ',');
        REQUIRE(cells.size() == header.size());
        for (std::size_t c = 0; c < cells.size(); ++c)
            if (header[c].size() < 3 || header[c].substr(header[c].size() - 3) != "_ms") out += cells[c] + ",";
        out += "\n";
    }
    return out;
}

struct PngSize {
    unsigned width = 0;
    unsigned height = 0;
};

PngSize decode_png(const fs::path& file) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_file(&png, file.c_str()) != 0);
    png.format = PNG_FORMAT_RGB;
    std::vector<png_byte> pixels(PNG_IMAGE_SIZE(png));
    REQUIRE(png_image_finish_read(&png, nullptr, pixels.data(), 0, nullptr) != 0);
    return {png.width, png.height};
}

struct CloseDecoder {
    void operator()(GifFileType* gif) const {
        int ignored = 0;
        DGifCloseFile(gif, &ignored);
    }
};

struct GifContents {
    int frames = 0;
    int width = 0;
    int height = 0;
    std::vector<int> delays;
};

GifContents decode_gif(const fs::path& file) {
    int error = 0;
    const std::unique_ptr<GifFileType, CloseDecoder> gif(DGifOpenFileName(file.c_str(), &error));
    REQUIRE(gif != nullptr);
    REQUIRE(DGifSlurp(gif.get()) == GIF_OK);
    GifContents contents;
    contents.frames = gif->ImageCount;
    contents.width = gif->SWidth;
    contents.height = gif->SHeight;
    for (int k = 0; k < gif->ImageCount; ++k) {
        GraphicsControlBlock control{};
        REQUIRE(DGifSavedExtensionToGCB(gif.get(), k, &control) == GIF_OK);
        contents.delays.push_back(control.DelayTime);
    }
    return contents;
}

// Every regular file under `folder`, relative paths, sorted.
std::vector<std::string> files_under(const fs::path& folder) {
    std::vector<std::string> files;
    for (const auto& entry : fs::recursive_directory_iterator(folder))
        if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), folder).generic_string());
    std::sort(files.begin(), files.end());
    return files;
}

// No number written as nan or inf (the failure message in summary.json is prose, but it has no such token).
bool has_non_finite_token(const std::string& text) {
    static const std::regex token(R"((^|[^A-Za-z_])[-+]?(nan|inf)([^A-Za-z_]|$))", std::regex::icase);
    return std::regex_search(text, token);
}

const std::string small_drop = "--preset drop --set fluid.0.particles=150 --quiet";

#endif  // OTFLUID_RUN_EXE

}  // namespace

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
          std::vector<std::string>{"step", "time", "solver", "diagram_evaluations", "max_relative_area_error",
                                   "fluid_volume", "kinetic_energy", "potential_energy", "spring_energy", "total_energy",
                                   "com_x", "com_y", "solve_ms", "integrate_ms", "walls_ms", "output_ms",
                                   "solve_start_ms", "solve_jacobian_ms", "solve_factorisation_ms",
                                   "solve_linear_solve_ms", "solve_line_search_ms", "solve_diagram_ms",
                                   "isolated_cells", "surface_cells", "air_pockets", "interior_air", "fluid_fraction"});
    REQUIRE(metrics.rows.size() == 4);
    for (std::size_t k = 0; k < 4; ++k) {
        CHECK(metrics.number(k, "step") == static_cast<double>(k));
        CHECK(metrics.number(k, "time") == otfluid::rounded(static_cast<double>(k) * expected.simulation.dt, 15));
        CHECK(metrics.rows[k][2] == "newton");
        CHECK(metrics.number(k, "max_relative_area_error") <= expected.solver.tolerance);
        CHECK(std::abs(metrics.number(k, "fluid_volume") - expected.fluid_volume()) <= 1e-5 * expected.fluid_volume());
        // The interior air (docs/cli.md): a settled drop starts at zero pressure, with pockets between cells.
        CHECK(metrics.number(k, "surface_cells") > 0.0);
        CHECK(metrics.number(k, "air_pockets") >= 0.0);
        CHECK(metrics.number(k, "fluid_fraction") > 0.9);
        CHECK(metrics.number(k, "fluid_fraction") <= 1.0);
        CHECK_THAT(metrics.number(k, "fluid_fraction"),
                   Catch::Matchers::WithinRel(metrics.number(k, "fluid_volume") /
                                                  (metrics.number(k, "fluid_volume") + metrics.number(k, "interior_air")),
                                              1e-12));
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

TEST_CASE("otfluid-run: the interior-air columns are the same whether the step drew a frame or not", "[cli]") {
    // With a frame the solve kept its cell boundaries; without, measure_interior_air builds them again.
    const fs::path folder = scratch_folder("interior-air");
    REQUIRE(run_app(folder, small_drop + " --steps 4 --frame-every 2 --image-size 32 --no-gif --out framed").code == 0);
    REQUIRE(run_app(folder, small_drop + " --steps 4 --no-frames --no-gif --out bare").code == 0);
    const Metrics framed = read_metrics(folder / "framed" / "metrics.csv");
    const Metrics bare = read_metrics(folder / "bare" / "metrics.csv");
    REQUIRE(framed.rows.size() == 5);
    REQUIRE(bare.rows.size() == 5);
    for (std::size_t k = 0; k < 5; ++k)
        for (const char* column : {"isolated_cells", "surface_cells", "air_pockets", "interior_air", "fluid_fraction"}) {
            INFO("step " << k << " " << column);
            CHECK(framed.number(k, column) == bare.number(k, column));
        }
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
    const auto dt = text.find("dt = 0.0025");
    REQUIRE(dt != std::string::npos);
    text.replace(dt, std::string("dt = 0.0025").size(), "dt = -0.5");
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
