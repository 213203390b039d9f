// The run command: resolve a scene (file or preset, --set overrides, and the flags that stand for scene
// keys), check everything, then step it and write frames, the animation, metrics, state dumps, the
// resolved scene and a summary into the output folder. The loop, for k = 0 .. steps:
//   state k and its solve (the initial solve, or step k−1 → k) -> metrics row k, frame, dump
// so row k and dump k describe the state at step k, and the last row is the final state.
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
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/threads.hpp"
#include "run_output.hpp"
#include "scene_flags.hpp"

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

// Cells smaller than this many pixels across are drawn without their edges by `cell_edges = "auto"`:
// below it the 1-pixel edges cover most of the fluid and it reads as a dark mesh.
constexpr double min_cell_pixels_for_edges = 6.0;

double milliseconds_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string frame_name(long index) {
    char name[48];
    std::snprintf(name, sizeof name, "frame_%05ld.png", index);
    return name;
}

// "--list-presets": each preset's name and the leading comment of its file.
void list_presets() {
    std::size_t width = 0;
    for (const std::string& name : otfluid::preset_names()) width = std::max(width, name.size());
    for (const std::string& name : otfluid::preset_names())
        std::cout << name << std::string(width + 2 - name.size(), ' ') << otfluid::preset_description(name) << "\n";
}

// "--list-keys": every scene key with its type, default and limits (docs/scenes.md explains each).
void list_keys() {
    for (const otfluid::SceneKey& key : otfluid::scene_keys()) {
        std::cout << key.key << "  (" << key.type;
        if (!key.default_value.empty()) std::cout << ", default " << key.default_value;
        if (!key.limits.empty()) std::cout << ", " << key.limits;
        std::cout << ")\n";
    }
}

// The scene the options ask for; errors name the file / override, and the flag when a flag set the key.
otfluid::SceneDef resolve_scene(const RunOptions& o) {
    std::vector<std::string> overrides = o.sets;
    overrides.insert(overrides.end(), o.flag_overrides.begin(), o.flag_overrides.end());
    if (!o.scene_file.empty() && o.preset)
        throw Error("give a scene file (" + o.scene_file + ") or --preset " + *o.preset + ", not both");
    try {
        if (!o.scene_file.empty()) return otfluid::load_scene(o.scene_file, overrides);
        return otfluid::preset_scene(o.preset.value_or(default_preset), overrides);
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
    const double speed = std::sqrt(2.0 * otfluid::norm(scene.simulation.gravity) * scene.box.height());
    return speed > 0.0 ? speed : 1.0;
}

// Whether the frames draw cell edges: `auto` draws them when the mean cell is at least
// min_cell_pixels_for_edges across at the image size.
bool draws_cell_edges(const otfluid::SceneDef& scene) {
    switch (scene.output.cell_edges) {
        case otfluid::CellEdges::always: return true;
        case otfluid::CellEdges::never: return false;
        case otfluid::CellEdges::automatic: break;
    }
    const double cell_size = std::sqrt(scene.fluid_volume() / static_cast<double>(scene.particle_count()));
    const double pixels_per_unit = scene.output.image_size / std::max(scene.box.width(), scene.box.height());
    return cell_size * pixels_per_unit >= min_cell_pixels_for_edges;
}

// One run, from a checked scene to its output folder.
class SceneRun {
public:
    SceneRun(const RunOptions& options, otfluid::SceneDef scene, Clock::time_point started)
        : options_(options), scene_(std::move(scene)), folder_(options.out), started_(started),
          progress_(scene_.simulation.steps, options.quiet) {
        render_.image_size = scene_.output.image_size;
        render_.cell_edges = draws_cell_edges(scene_);
        render_.shade_by_speed = scene_.output.shade_by_speed;
        render_.max_speed = shading_speed(scene_);
        gif_delay_ = otfluid::gif_delay_centiseconds(scene_.simulation.dt, scene_.output.frame_every);
        summary_.scene = scene_.name;
        summary_.particles = scene_.particle_count();
        summary_.steps_requested = scene_.simulation.steps;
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

    // Runs the loop from the simulation's initial state and writes the summary; returns the exit code.
    int execute(otfluid::Simulation simulation) {
        summary_.setup = simulation.setup;
        summary_.warning = simulation.setup.warning;
        try {
            otfluid::write_file_atomically(folder_ / scene_name, otfluid::to_toml(scene_));
            metrics_.emplace(folder_ / metrics_name);
            loop(std::move(simulation));
        } catch (const std::exception& e) {
            fail(std::string("step ") + std::to_string(summary_.steps_completed) + ": " + e.what());
            dump_last_state();
        }
        progress_.finish();
        finish_gif();
        summary_.wall_seconds = std::chrono::duration<double>(Clock::now() - started_).count();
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
    bool draws(long k) const {
        const otfluid::OutputDef& output = scene_.output;
        return (output.frames || output.gif) && (k % output.frame_every == 0 || k == scene_.simulation.steps);
    }
    bool dumps(long k) const {
        const int every = scene_.output.dump_every;
        return (every > 0 && k % every == 0) || k == scene_.simulation.steps;
    }

    void loop(otfluid::Simulation simulation) {
        const long steps = scene_.simulation.steps;
        stepper_.emplace(std::move(simulation.stepper), std::move(simulation.state),
                         otfluid::StepOptions{.keep_boundaries = draws(0)});
        otfluid::StepReport report = stepper_->initial_report();
        for (long k = 0;; ++k) {
            // The initial state is recorded even when its solve failed: its row, frame and dump show how.
            if (report.ok() || (k == 0 && has_all_cells())) record(report);
            if (!report.ok()) {
                const double dt = scene_.simulation.dt;
                const std::string what =
                    k == 0 ? "the initial solve (step 0)"
                           : "step " + std::to_string(k - 1) + " → " + std::to_string(k) + " (t = " +
                                 otfluid::rounded_text((k - 1) * dt, 15) + " → " + otfluid::rounded_text(k * dt, 15) + ")";
                fail(what + " failed: " + std::string(otfluid::to_string(report.status)) + ": " + report.message);
                dump_last_state();
                return;
            }
            summary_.steps_completed = k;
            if (k == steps) return;
            report = stepper_->step({.keep_boundaries = draws(k + 1)});
        }
    }

    // Whether the stepper's solve has a cell per particle (a failed solve may have none to draw or measure).
    bool has_all_cells() const { return stepper_->solve().diagram.cells.size() == stepper_->state().positions.size(); }

    // Row, frame and dump of the stepper's current state.
    void record(const otfluid::StepReport& report) {
        const otfluid::OtResult& ot = stepper_->solve();
        MetricsRow row = measure(*stepper_, report, scene_);
        const long k = row.step;
        const auto output_start = Clock::now();
        if (draws(k)) draw_frame(ot);
        if (dumps(k) && stepper_->solve().converged()) write_dump(k);
        row.output_ms = milliseconds_since(output_start);
        summary_.solver_evaluations += ot.evaluations;
        progress_.update(k, row.time, ot.evaluations, ot.max_relative_area_error);
        append(row);
    }

    // Rows with a non-finite value are left out: every row written is numbers only.
    void append(const MetricsRow& row) {
        if (!row.finite()) {
            std::cerr << "otfluid-run: metrics row " << row.step << " has non-finite values and is not written\n";
            return;
        }
        metrics_->append(row);
        ++summary_.metrics_rows;
        summary_.max_relative_area_error = std::max(summary_.max_relative_area_error, row.max_relative_area_error);
        PhaseTotals& t = summary_.totals;
        t.solve_ms += row.profile.solve_ms;
        t.integrate_ms += row.profile.integrate_ms;
        t.walls_ms += row.profile.walls_ms;
        t.output_ms += row.output_ms;
        const otfluid::OtProfile& p = row.profile.solve;
        t.solve.start_ms += p.start_ms;
        t.solve.jacobian_ms += p.jacobian_ms;
        t.solve.factorisation_ms += p.factorisation_ms;
        t.solve.linear_solve_ms += p.linear_solve_ms;
        t.solve.line_search_ms += p.line_search_ms;
        t.solve.diagram_ms += p.diagram_ms;
    }

    void draw_frame(const otfluid::OtResult& ot) {
        const otfluid::State& state = stepper_->state();
        std::vector<double> speed;
        if (render_.shade_by_speed)
            for (const otfluid::Vec2& v : state.velocities) speed.push_back(otfluid::norm(v));
        otfluid::RenderDef def = render_;
        def.label = "t = " + otfluid::rounded_text(state.time, 4) + " s   step " + std::to_string(state.step);
        const otfluid::Image image = otfluid::render_diagram(ot.diagram, scene_.box, state.positions, state.fluid, speed, def);
        if (scene_.output.frames) {
            otfluid::write_png(image, folder_ / frames_folder / frame_name(summary_.frame_count));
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
        otfluid::write_state_dump(folder_ / name, otfluid::make_state_dump(*stepper_));
        if (summary_.dumps.empty() || summary_.dumps.back() != name) summary_.dumps.push_back(name);
        summary_.final_state = name;
    }

    // After a failure: the stepper's state is the last good one, or the initial state whose solve failed;
    // its dump is written (again) unless it has non-finite values.
    void dump_last_state() {
        if (!stepper_ || !otfluid::make_state_dump(*stepper_).complete_and_finite()) {
            std::cerr << "otfluid-run: no state with a finite solve to dump\n";
            return;
        }
        try {
            write_dump(stepper_->state().step);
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
            summary_.gif_frames = 0;
        }
    }

    void report_where() {
        if (options_.quiet && summary_.ok) return;
        std::string written = std::string(scene_name) + ", " + metrics_name + ", " + state_folder + "/";
        if (summary_.frame_count > 0) written += ", " + std::string(frames_folder) + "/";
        if (summary_.gif && gif_) written += ", " + std::string(gif_name);
        written += ", " + std::string(summary_name);
        std::ostream& out = summary_.ok ? std::cout : std::cerr;
        out << (summary_.ok ? "otfluid-run: " + scene_.name + ": " + otfluid::count_text(summary_.steps_completed, "step") +
                                  " in " + duration_text(1000.0 * summary_.wall_seconds) + "; results in "
                            : "otfluid-run: the run failed; what was written is in ")
            << folder_.string() << "/ (" << written << ")\n";
    }

    const RunOptions& options_;
    otfluid::SceneDef scene_;
    fs::path folder_;
    Clock::time_point started_;
    std::optional<otfluid::Stepper> stepper_;
    Progress progress_;
    otfluid::RenderDef render_;
    int gif_delay_ = 0;
    std::unique_ptr<otfluid::GifWriter> gif_;
    std::optional<MetricsFile> metrics_;
    RunSummary summary_;
};

}  // namespace

void add_run_options(CLI::App& app, RunOptions& o) {
    const auto add = [&o](CLI::Option* option) { o.options.push_back(option); };

    add(app.add_option("scene", o.scene_file, "Scene file (TOML, docs/scenes.md); default: --preset drop"));
    add(app.add_option_function<std::string>(
               "--preset", [&o](const std::string& name) { o.preset = name; }, "Run a built-in preset (see --list-presets)")
            ->type_name("NAME"));
    add(app.add_flag("--list-presets", o.list_presets, "List the presets with what each shows, and exit"));
    add(app.add_flag("--list-keys", o.list_keys, "List every scene key with its type, default and limits, and exit"));
    add(app.add_option("--out", o.out, "Output folder")->capture_default_str());
    add(app.add_option("--set", o.sets, "Override a scene key, e.g. --set simulation.dt=0.001 (repeatable)")
            ->type_name("KEY=VALUE")
            ->allow_extra_args(false));
    // Each flag that stands for a scene key becomes an override; its value is checked by the scene reader,
    // so `--seed -1` is reported like `--set simulation.seed=-1`.
    const std::vector<otfluid::SceneKey> keys = otfluid::scene_keys();
    for (const SceneFlag& flag : scene_flags) {
        std::string help = std::string(flag.help) + " (" + std::string(flag.key);
        for (const otfluid::SceneKey& key : keys)
            if (key.key == flag.key && !key.limits.empty() && key.type == "string") help += ": " + key.limits;
        help += ")";
        const std::string name(flag.flag);
        const std::string key(flag.key);
        if (flag.value_name.empty()) {
            const std::string value(flag.switch_value);
            add(app.add_flag_callback(
                name,
                [&o, name, key, value] {
                    o.flag_names.push_back(name);
                    o.flag_overrides.push_back(key + "=" + value);
                },
                help));
        } else {
            add(app.add_option_function<std::string>(
                       name,
                       [&o, name, key](const std::string& value) {
                           o.flag_names.push_back(name + " " + value);
                           o.flag_overrides.push_back(key + "=" + value);
                       },
                       help)
                    ->type_name(std::string(flag.value_name)));
        }
    }
    add(app.add_option_function<int>(
        "--threads", [&o](const int& v) { o.threads = v; },
        "Threads of the per-cell loops (results do not depend on it); default: OpenMP's"));
    add(app.add_flag("--overwrite", o.overwrite, "Replace the earlier run in the output folder"));
    add(app.add_flag("--quiet", o.quiet, "No progress report (errors still print)"));
}

int run_scene(const RunOptions& options) {
    const auto started = Clock::now();
    if (options.list_presets) {
        list_presets();
        return exit_ok;
    }
    if (options.list_keys) {
        list_keys();
        return exit_ok;
    }
    // Everything is checked before the output folder is touched.
    if (options.out.empty()) throw Error("--out must name a folder");
    const otfluid::SceneDef scene = resolve_scene(options);
    if (options.threads) {
        if (*options.threads < 1) throw Error("--threads " + std::to_string(*options.threads) + ": must be at least 1");
        otfluid::set_thread_count(*options.threads);
    }
    const std::vector<std::string> earlier = earlier_run_entries(options.out);
    if (!earlier.empty() && !options.overwrite)
        throw Error("--out " + options.out + " already holds a run (" + joined(earlier) +
                    "); pass --overwrite to replace it, or choose another folder");
    if (!options.quiet)
        std::cerr << "otfluid-run: " << scene.name << ": " << otfluid::count_text(scene.particle_count(), "particle")
                  << ", " << otfluid::count_text(scene.simulation.steps, "step") << "; setting up the initial state\n";
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    if (!options.quiet)
        std::cerr << "otfluid-run: set up in " << duration_text(simulation.setup.layout_ms + simulation.setup.settle_ms)
                  << " (layout " << duration_text(simulation.setup.layout_ms) << ", settling "
                  << duration_text(simulation.setup.settle_ms) << ")\n";
    if (!simulation.setup.warning.empty()) std::cerr << "otfluid-run: warning: " << simulation.setup.warning << "\n";
    if (const std::string unstable = otfluid::stability_warning(scene); !unstable.empty())
        std::cerr << "otfluid-run: warning: " << unstable << "\n";
    SceneRun run(options, scene, started);
    run.prepare(earlier);
    return run.execute(std::move(simulation));
}

}  // namespace otfluid_run
