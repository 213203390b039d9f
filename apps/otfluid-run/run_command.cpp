// The run command: resolve a scene (file or preset, --set overrides, and the flags that stand for scene
// keys), check everything, then step it and write frames, the animation, metrics, state dumps, the
// resolved scene and a summary into the output folder. The loop, for k = 0 .. steps:
//   solve at x_k -> metrics row k, frame k / frame_every, dump k -> step k (x_k -> x_{k+1})
// so row k and dump k describe the state at the start of step k, and the last row is the final state.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "otfluid/atomic_file.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/threads.hpp"
#include "run_output.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;
using otfluid::Error;
using Clock = std::chrono::steady_clock;

constexpr const char* default_preset = "drop";

// Everything a run writes into its folder; an earlier run is recognised (and replaced with --overwrite)
// by these names only.
constexpr const char* frames_folder = "frames";
constexpr const char* state_folder = "state";
constexpr const char* metrics_name = "metrics.csv";
constexpr const char* gif_name = "animation.gif";
constexpr const char* scene_name = "scene.toml";
constexpr const char* summary_name = "summary.json";
constexpr const char* run_entries[] = {frames_folder, state_folder, metrics_name, gif_name, scene_name, summary_name};

double milliseconds_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// A double as a TOML float for an override: "0.5", "1e-08", "2.0", "nan".
std::string toml_float(double value) {
    if (!std::isfinite(value)) return number_text(value);
    std::string text = otfluid::format_double(value);
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
}

std::string frame_name(long index) {
    char name[48];
    std::snprintf(name, sizeof name, "frame_%05ld.png", index);
    return name;
}

// "--list-presets": each preset's name and the first comment line of its file.
void list_presets() {
    std::size_t width = 0;
    for (const std::string& name : otfluid::preset_names()) width = std::max(width, name.size());
    for (const std::string& name : otfluid::preset_names()) {
        const std::string_view text = otfluid::preset_text(name);
        std::string description;
        std::size_t begin = 0;
        while (begin < text.size()) {
            const std::size_t end = std::min(text.find('\n', begin), text.size());
            const std::string_view line = text.substr(begin, end - begin);
            const std::size_t first = line.find_first_not_of(" \t");
            if (first != std::string_view::npos && line[first] == '#') {
                const std::string_view rest = line.substr(first + 1);
                const std::size_t start = rest.find_first_not_of(" \t#");
                if (start != std::string_view::npos) {
                    description = rest.substr(start);
                    while (!description.empty() && (description.back() == '\r' || description.back() == ' '))
                        description.pop_back();
                    break;
                }
            }
            begin = end + 1;
        }
        std::cout << name << std::string(width + 2 - name.size(), ' ') << description << "\n";
    }
}

// The scene the options ask for; errors name the file / override, and the flag when a flag set the key.
otfluid::SceneDef resolve_scene(const RunOptions& o) {
    std::vector<std::string> overrides = o.sets;
    overrides.insert(overrides.end(), o.flag_overrides.begin(), o.flag_overrides.end());
    if (!o.scene_file.empty() && !o.preset.empty())
        throw Error("give a scene file (" + o.scene_file + ") or --preset " + o.preset + ", not both");
    try {
        if (!o.scene_file.empty()) return otfluid::load_scene(o.scene_file, overrides);
        return otfluid::preset_scene(o.preset.empty() ? default_preset : o.preset, overrides);
    } catch (const Error& e) {
        std::string message = e.what();
        for (std::size_t k = 0; k < o.flag_overrides.size(); ++k)
            if (message.find("--set " + o.flag_overrides[k]) != std::string::npos)
                message += " (" + o.flag_names[k] + " stands for --set " + o.flag_overrides[k] + ")";
        throw Error(message);
    }
}

// The entries of an earlier run in `folder`; throws if `folder` exists but is not a folder.
std::vector<std::string> earlier_run_entries(const fs::path& folder) {
    std::error_code error;
    const fs::file_status status = fs::status(folder, error);
    if (!fs::exists(status)) return {};
    if (!fs::is_directory(status)) throw Error("--out " + folder.string() + " exists and is not a folder");
    std::vector<std::string> found;
    for (const char* name : run_entries)
        if (fs::exists(fs::symlink_status(folder / name, error))) found.emplace_back(name);
    return found;
}

std::string joined(const std::vector<std::string>& names) {
    std::string text;
    for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
    return text;
}

// A speed drawn with the lightest shade, fixed for the whole run so that shades compare across frames:
// the speed of a free fall over the box height.
double shading_speed(const otfluid::SceneDef& scene) {
    const double speed = std::sqrt(2.0 * otfluid::norm(scene.gravity) * scene.box.height());
    return speed > 0.0 ? speed : 1.0;
}

// One run, from a checked scene to its output folder.
class SceneRun {
public:
    SceneRun(const RunOptions& options, otfluid::SceneDef scene, otfluid::Simulation simulation)
        : options_(options),
          scene_(std::move(scene)),
          folder_(options.out),
          stepper_(std::move(simulation.stepper), std::move(simulation.state)),
          progress_(scene_.steps, options.quiet) {
        render_.image_size = scene_.output.image_size;
        render_.cell_edges = scene_.output.cell_edges;
        render_.shade_by_speed = scene_.output.shade_by_speed;
        render_.max_speed = shading_speed(scene_);
        gif_delay_ = otfluid::gif_delay_centiseconds(scene_.dt, scene_.output.frame_every);
        summary_.scene = scene_.name;
        summary_.particles = scene_.particle_count();
        summary_.steps_requested = scene_.steps;
        summary_.threads = otfluid::thread_count();
        summary_.folder = folder_.string();
        if (scene_.output.frames) summary_.frames = frames_folder;
        if (scene_.output.gif) summary_.gif = gif_name;
    }

    // Replaces an earlier run's entries (only those), creates the folders; throws otfluid::Error.
    void prepare(const std::vector<std::string>& earlier) {
        std::error_code error;
        for (const std::string& name : earlier) {
            fs::remove_all(folder_ / name, error);
            if (error) throw Error("cannot remove " + (folder_ / name).string() + ": " + error.message());
        }
        std::vector<fs::path> folders = {folder_ / state_folder};
        if (scene_.output.frames) folders.push_back(folder_ / frames_folder);
        for (const fs::path& folder : folders) {
            fs::create_directories(folder, error);
            if (error) throw Error("cannot create " + folder.string() + ": " + error.message());
        }
    }

    // Runs the loop and writes the summary; returns the exit code.
    int execute() {
        const auto start = Clock::now();
        try {
            otfluid::write_file_atomically(folder_ / scene_name, otfluid::to_toml(scene_));
            metrics_.emplace(folder_ / metrics_name);
            loop();
        } catch (const std::exception& e) {
            fail(std::string("step ") + std::to_string(stepper_.state().step) + ": " + e.what());
            dump_last_good_state();
        }
        progress_.finish();
        finish_gif();
        summary_.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
        summary_.exit_code = summary_.ok ? exit_ok : exit_failed;
        try {
            otfluid::write_file_atomically(folder_ / summary_name, summary_json(summary_));
        } catch (const std::exception& e) {
            std::cerr << "otfluid-run: " << e.what() << "\n";
            summary_.exit_code = exit_failed;
        }
        report_where();
        return summary_.exit_code;
    }

private:
    void loop() {
        const otfluid::OutputDef& output = scene_.output;
        const bool pictures = output.frames || output.gif;
        for (long k = 0;; ++k) {
            const bool draw = pictures && k % output.frame_every == 0;
            stepper_.set_keep_boundaries(draw);
            const auto solve_start = Clock::now();
            const otfluid::OtResult& ot = stepper_.solve();
            MetricsRow row = measure(ot);
            row.profile.solve_ms = milliseconds_since(solve_start);

            otfluid::StateDump dump = otfluid::make_state_dump(stepper_.state(), ot, stepper_.def().target_areas,
                                                               scene_.free_surface());
            const bool usable = dump.complete_and_finite();
            const auto output_start = Clock::now();
            if (draw && usable) draw_frame(k, ot);
            if (usable) {
                last_good_ = std::move(dump);
                last_good_step_ = k;
                if ((output.dump_every > 0 && k % output.dump_every == 0) || k == scene_.steps) write_dump(k);
            }
            row.output_ms = milliseconds_since(output_start);
            summary_.solver_evaluations += ot.evaluations;
            progress_.update(k, row.time, ot.evaluations, ot.max_relative_area_error);

            if (k == scene_.steps) {
                append(row);
                // No step follows to report it, but a final state without a converged solve is a failure too.
                if (!ot.converged()) {
                    fail("the solve at the final state (step " + std::to_string(k) + ") did not converge: " +
                         std::string(otfluid::to_string(ot.status)) + ": " + ot.reason);
                    if (!usable) dump_last_good_state();
                }
                return;
            }
            const otfluid::StepReport report = stepper_.step();
            row.profile.integrate_ms = report.profile.integrate_ms;
            row.profile.walls_ms = report.profile.walls_ms;
            append(row);
            if (!report.ok()) {
                fail("step " + std::to_string(report.step) + " (t = " + number_text(report.time) + ") failed: " +
                     std::string(otfluid::to_string(report.status)) + ": " + report.message);
                if (!usable)
                    std::cerr << "otfluid-run: the solve at step " << k
                              << " has non-finite values; the last good state is dumped instead\n";
                dump_last_good_state();
                return;
            }
            summary_.steps_completed = k + 1;
        }
    }

    // The metrics of the current state and its solve, timings apart.
    MetricsRow measure(const otfluid::OtResult& ot) {
        MetricsRow row;
        row.step = stepper_.state().step;
        row.time = stepper_.state().time;
        row.solver = otfluid::to_string(scene_.solver);
        row.diagram_evaluations = ot.evaluations;
        row.max_relative_area_error = ot.max_relative_area_error;
        row.fluid_volume = ot.diagram.fluid_area();
        row.energies = stepper_.energies();
        row.centre_of_mass = centre_of_mass(stepper_);
        return row;
    }

    // Rows with a non-finite value (a failed solve) are left out: every row written is numbers only.
    void append(const MetricsRow& row) {
        if (!row.finite()) {
            std::cerr << "otfluid-run: metrics row " << row.step << " has non-finite values and is not written\n";
            return;
        }
        metrics_->append(row);
        ++summary_.metrics_rows;
        summary_.max_relative_area_error = std::max(summary_.max_relative_area_error, row.max_relative_area_error);
        summary_.totals.solve_ms += row.profile.solve_ms;
        summary_.totals.integrate_ms += row.profile.integrate_ms;
        summary_.totals.walls_ms += row.profile.walls_ms;
        summary_.totals.output_ms += row.output_ms;
    }

    void draw_frame(long k, const otfluid::OtResult& ot) {
        const otfluid::State& state = stepper_.state();
        std::vector<double> speed;
        if (render_.shade_by_speed)
            for (const otfluid::Vec2& v : state.velocities) speed.push_back(otfluid::norm(v));
        const otfluid::Image image =
            otfluid::render_diagram(ot.diagram, scene_.box, state.positions, state.fluid, speed, render_);
        if (scene_.output.frames) {
            otfluid::write_png(image, folder_ / frames_folder / frame_name(k / scene_.output.frame_every));
            ++summary_.frame_count;
        }
        if (scene_.output.gif) {
            // Opened at the first frame, whose size the writer takes; the frames stream into it.
            if (!gif_) gif_ = std::make_unique<otfluid::GifWriter>(folder_ / gif_name, image.width, image.height, gif_delay_);
            gif_->add_frame(image);
        }
    }

    void write_dump(long step) {
        const std::string name = std::string(state_folder) + "/" + otfluid::state_dump_name(step);
        otfluid::write_state_dump(folder_ / name, *last_good_);
        if (summary_.dumps.empty() || summary_.dumps.back() != name) summary_.dumps.push_back(name);
        summary_.final_state = name;
    }

    void dump_last_good_state() {
        if (!last_good_) {
            std::cerr << "otfluid-run: no state with a finite solve to dump\n";
            return;
        }
        try {
            write_dump(last_good_step_);
        } catch (const std::exception& e) {
            std::cerr << "otfluid-run: " << e.what() << "\n";
        }
    }

    void fail(const std::string& message) {
        progress_.finish();
        std::cerr << "otfluid-run: " << message << "\n";
        if (summary_.ok) {
            summary_.ok = false;
            summary_.failure = message;
        }
    }

    void finish_gif() {
        if (!gif_) return;
        try {
            summary_.gif_frames = gif_->frame_count();
            gif_->finish();
        } catch (const std::exception& e) {
            std::cerr << "otfluid-run: " << e.what() << "\n";
            summary_.gif.reset();
        }
    }

    void report_where() {
        if (options_.quiet && summary_.ok) return;
        std::string written = std::string(scene_name) + ", " + metrics_name + ", " + state_folder + "/";
        if (summary_.frame_count > 0) written += ", " + std::string(frames_folder) + "/";
        if (summary_.gif && gif_) written += ", " + std::string(gif_name);
        written += ", " + std::string(summary_name);
        std::ostream& out = summary_.ok ? std::cout : std::cerr;
        out << (summary_.ok ? "otfluid-run: " + scene_.name + ": " + std::to_string(summary_.steps_completed) +
                                  " steps; results in "
                            : "otfluid-run: the run failed; what was written is in ")
            << folder_.string() << "/ (" << written << ")\n";
    }

    const RunOptions& options_;
    otfluid::SceneDef scene_;
    fs::path folder_;
    otfluid::Stepper stepper_;
    Progress progress_;
    otfluid::RenderDef render_;
    int gif_delay_ = 0;
    std::unique_ptr<otfluid::GifWriter> gif_;
    std::optional<MetricsFile> metrics_;
    std::optional<otfluid::StateDump> last_good_;
    long last_good_step_ = 0;
    RunSummary summary_;
};

}  // namespace

void add_run_options(CLI::App& app, RunOptions& o) {
    // A flag that stands for a scene key: recorded as an override, so it lands in the resolved scene.toml.
    const auto record = [&o](const std::string& flag, const std::string& value, const std::string& key) {
        o.flag_names.push_back(flag + (value.empty() ? "" : " " + value));
        o.flag_overrides.push_back(key + "=" + (value.empty() ? "false" : value));
    };
    const auto add = [&o](CLI::Option* option) { o.options.push_back(option); };

    add(app.add_option("scene", o.scene_file, "Scene file (TOML, docs/scenes.md); default: --preset drop"));
    add(app.add_option("--preset", o.preset, "Run a built-in preset (see --list-presets)"));
    add(app.add_flag("--list-presets", o.list_presets, "List the presets with a line about each and exit"));
    add(app.add_option("--out", o.out, "Output folder")->capture_default_str());
    add(app.add_option("--set", o.sets, "Override a scene key, e.g. --set simulation.dt=0.001 (repeatable)")
            ->type_name("KEY=VALUE")
            ->allow_extra_args(false));
    add(app.add_option_function<long>(
        "--steps", [record](const long& v) { record("--steps", std::to_string(v), "simulation.steps"); },
        "Number of steps (simulation.steps)"));
    add(app.add_option_function<std::string>(
               "--solver", [record](const std::string& v) { record("--solver", v, "solver.method"); },
               "OT method (solver.method)")
            ->check(CLI::IsMember({"newton", "lbfgs"})));
    add(app.add_option_function<std::string>(
               "--diagram", [record](const std::string& v) { record("--diagram", v, "solver.diagram"); },
               "Power diagram backend (solver.diagram)")
            ->check(CLI::IsMember({"cgal", "clipper"})));
    add(app.add_option_function<double>(
        "--tolerance",
        [record](const double& v) {
            const std::string text = toml_float(v);
            record("--tolerance", text, "solver.tolerance");
        },
        "Max relative area error of the OT solves (solver.tolerance)"));
    add(app.add_option_function<int>(
        "--threads",
        [&o](const int& v) { o.threads = v; },
        "Threads of the per-cell loops (results do not depend on it); default: OpenMP's"));
    add(app.add_option_function<std::uint64_t>(
        "--seed", [record](const std::uint64_t& v) { record("--seed", std::to_string(v), "simulation.seed"); },
        "Random seed of the initial layout (simulation.seed)"));
    add(app.add_option_function<int>(
        "--frame-every",
        [record](const int& v) { record("--frame-every", std::to_string(v), "output.frame_every"); },
        "A frame every N steps; frame 0 is the initial state (output.frame_every)"));
    add(app.add_option_function<int>(
        "--image-size", [record](const int& v) { record("--image-size", std::to_string(v), "output.image_size"); },
        "Longer image side in pixels (output.image_size)"));
    add(app.add_flag_callback("--no-frames", [record] { record("--no-frames", "", "output.frames"); },
                              "Write no PNG frames (output.frames = false)"));
    add(app.add_flag_callback("--no-gif", [record] { record("--no-gif", "", "output.gif"); },
                              "Write no animation.gif (output.gif = false)"));
    add(app.add_option_function<int>(
        "--dump-every", [record](const int& v) { record("--dump-every", std::to_string(v), "output.dump_every"); },
        "A state dump every N steps; 0: only the final state (output.dump_every)"));
    add(app.add_flag("--overwrite", o.overwrite, "Replace the earlier run in the output folder"));
    add(app.add_flag("--quiet", o.quiet, "No progress report (errors still print)"));
}

int run_scene(const RunOptions& options) {
    if (options.list_presets) {
        list_presets();
        return exit_ok;
    }
    // Everything is checked before the output folder is touched.
    const otfluid::SceneDef scene = resolve_scene(options);
    if (options.threads) {
        if (*options.threads < 1) throw Error("--threads " + std::to_string(*options.threads) + ": must be at least 1");
        otfluid::set_thread_count(*options.threads);
    }
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    const std::vector<std::string> earlier = earlier_run_entries(options.out);
    if (!earlier.empty() && !options.overwrite)
        throw Error("--out " + options.out + " already holds a run (" + joined(earlier) +
                    "); pass --overwrite to replace it, or choose another folder");
    SceneRun run(options, scene, std::move(simulation));
    run.prepare(earlier);
    return run.execute();
}

}  // namespace otfluid_run
