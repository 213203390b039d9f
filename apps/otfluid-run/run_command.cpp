// The run command: resolve a scene (file or preset, --set overrides, and the flags that stand for scene
// keys), check everything, then step it and write frames, the animation, metrics, state dumps, the
// resolved scene and a summary into the output folder. The loop, for k = 0 .. steps:
//   state k and its solve (the initial solve, or step k−1 → k) -> each output sink in turn (output_sink.hpp):
//   frame k, animation frame k, VTK cells k, metrics row k, dump k
// so row k and dump k describe the state at step k, and the last row is the final state. A dump comes
// last, so a dump of step k means that everything up to step k is on disk: `--resume` goes on from there
// (resume.hpp). SIGINT or SIGTERM stop the loop between steps (interruption.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "interruption.hpp"
#include "output_sink.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/threads.hpp"
#include "resume.hpp"
#include "run_folder.hpp"
#include "run_output.hpp"
#include "scene_flags.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;
using otfluid::Error;
using Clock = std::chrono::steady_clock;

constexpr const char* default_preset = "drop";

// Cells smaller than this many pixels across are drawn without their edges by `cell_edges = "auto"`:
// below it the 1-pixel edges cover most of the fluid and it reads as a dark mesh.
constexpr double min_cell_pixels_for_edges = 6.0;

double milliseconds_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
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

// Adds the flag to a scene reader's message that names an override a flag stood for.
Error with_flag_names(const Error& e, const RunOptions& o) {
    return Error(add_flag_names(e.what(), o.flag_overrides, o.flag_names));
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
        throw with_flag_names(e, o);
    }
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

// Removes the named entries of an earlier run and the temporary files a killed one left (the sinks create
// their own files and folders when they open). Throws otfluid::Error.
void clear_run_folder(const fs::path& folder, const std::vector<std::string>& entries) {
    std::error_code error;
    for (const std::string& name : entries) {
        fs::remove_all(folder / name, error);
        if (error) throw Error("cannot remove " + (folder / name).string() + ": " + error.message());
    }
    remove_temporary_files(folder);
}

// Whether the option was given on the command line.
bool given(const RunOptions& options, std::string_view name) {
    return std::any_of(options.options.begin(), options.options.end(),
                       [&](const CLI::Option* option) { return option->get_name() == name && option->count() > 0; });
}

// Whether `folder` holds a run that ended as asked: its summary.json says "ok" and all its steps were done.
bool holds_finished_run(const fs::path& folder) {
    std::error_code error;
    if (!holds_run(folder) || !fs::is_regular_file(folder / run_entry::summary, error)) return false;
    std::string text;
    try {
        text = otfluid::read_text_file(folder / run_entry::summary, "summary file", otfluid::max_scene_file_bytes);
    } catch (const Error&) {
        return false;
    }
    const auto number_after = [&](const std::string& key) -> std::string {
        const std::size_t at = text.find("\"" + key + "\": ");
        if (at == std::string::npos) return {};
        const std::size_t from = at + key.size() + 4;
        return text.substr(from, text.find_first_of(",\n", from) - from);
    };
    const std::string requested = number_after("steps_requested");
    return text.find("\"status\": \"ok\"") != std::string::npos && !requested.empty() &&
           requested == number_after("steps_completed");
}

// Where the loop starts: a new run's initial state, or the point a resumed run goes on from.
struct RunStart {
    otfluid::StepperDef stepper;
    otfluid::State state;
    otfluid::SetupReport setup;
    std::optional<ResumePoint> resume;
};

// The frames' look, fixed for the whole run.
otfluid::RenderDef frame_look(const otfluid::SceneDef& scene) {
    otfluid::RenderDef render;
    render.image_size = scene.output.image_size;
    render.cell_edges = draws_cell_edges(scene);
    render.style = scene.output.render;
    render.obstacles = otfluid::computed_obstacles(scene);   // as the cells are cut
    render.shade_by_speed = scene.output.shade_by_speed;
    render.max_speed = shading_speed(scene);
    return render;
}

// One run, from a checked scene and a prepared (locked) folder to its files: the loop over the steps and,
// at each, over the output sinks (output_sink.hpp).
class SceneRun {
public:
    SceneRun(const RunOptions& options, otfluid::SceneDef scene, fs::path folder, Clock::time_point started, long first)
        : options_(options), scene_(std::move(scene)), folder_(std::move(folder)), started_(started),
          context_{scene_, folder_, OutputSchedule(scene_), frame_look(scene_)}, sinks_(make_output_sinks(context_)),
          progress_(scene_.simulation.steps, options.quiet, first) {
        summary_.scene = scene_.name;
        summary_.particles = scene_.particle_count();
        summary_.steps_requested = scene_.simulation.steps;
        summary_.threads = otfluid::thread_count();
        summary_.folder = folder_.string();
    }

    // A resumed run: each sink reads what it goes on from, before anything is written. Throws otfluid::Error.
    void prepare_resume(const ResumePoint& point) {
        for (const auto& sink : sinks_) sink->prepare_resume(point);
    }

    // Runs the loop and writes the summary; returns the exit code.
    int execute(RunStart start, const InterruptHandlers& signals) {
        summary_.setup = start.setup;
        summary_.warning = start.setup.warning;
        // What set_up printed (or, resumed, would have): the summary keeps every warning the run gave.
        if (const std::string unstable = otfluid::stability_warning(scene_); !unstable.empty()) add_warning(unstable);
        try {
            open_outputs(start);
            run(std::move(start), signals);
        } catch (const std::exception& e) {
            // A step's failure is a status (loop); what throws is the output (a full disk, a file that
            // cannot be written) or the memory. The step's files may be incomplete, so its state is not
            // dumped: `--resume` goes on from the last dump, as after a kill, once the cause is gone.
            fail(std::string("step ") + std::to_string(summary_.steps_completed) + ": " + e.what());
            summary_.resumable = true;
        }
        progress_.finish();
        for (const auto& sink : sinks_) sink->finish(summary_);
        summary_.wall_seconds = std::chrono::duration<double>(Clock::now() - started_).count();
        summary_.exit_code = summary_.status == RunStatus::ok       ? exit_ok
                             : summary_.status == RunStatus::failed ? exit_failed
                                                                    : exit_signal_base + interrupt_signal_;
        try {
            otfluid::write_file_atomically(folder_ / run_entry::summary, summary_json(summary_));
        } catch (const std::exception& e) {
            std::cerr << "otfluid-run: " << e.what() << "\n";
            if (summary_.exit_code == exit_ok) summary_.exit_code = exit_failed;
        }
        report_end();
        return summary_.exit_code;
    }

private:
    // scene.toml, then each sink opened (a new run) or continued (a resumed one).
    void open_outputs(RunStart& start) {
        otfluid::write_file_atomically(folder_ / run_entry::scene, fingerprinted_scene(otfluid::to_toml(scene_)));
        if (!start.resume || !start.resume->from_dump()) {
            for (const auto& sink : sinks_) sink->open(summary_);
            return;
        }
        const ResumePoint& point = *start.resume;
        summary_.resumed_from = point.step;
        for (const auto& sink : sinks_) sink->resume(point, summary_);
        // The killed run's temporary files, the animation's source among them, now that it is copied.
        remove_temporary_files(folder_, otfluid::temporary_path_for(folder_ / run_entry::gif));
    }

    void run(RunStart start, const InterruptHandlers& signals) {
        const bool resumed = start.resume && start.resume->from_dump();
        const long first = start.state.step;
        stepper_.emplace(std::move(start.stepper), std::move(start.state),
                         otfluid::StepOptions{.keep_boundaries = !resumed && keeps_boundaries(first)});
        const otfluid::StepReport& initial = stepper_->initial_report();
        summary_.steps_completed = first;
        if (initial.ok()) summary_.foaming = otfluid::foaming_regime(*stepper_);
        if (resumed) {
            // The solve at the dumped state must be the one the run had there, bit for bit.
            if (!initial.ok()) {
                fail("the solve at the resumed state (step " + std::to_string(first) + ") failed: " + initial.message);
                return;
            }
            check_resumed_solve(*start.resume);
        } else {
            // The initial state is recorded even when its solve failed: its row, frame and dump show how.
            if (initial.ok() || has_all_cells()) record(initial);
            if (!initial.ok()) {
                fail("the initial solve (step " + std::to_string(first) + ") failed: " +
                     std::string(otfluid::to_string(initial.status)) + ": " + initial.message);
                stop_sinks();
                return;
            }
        }
        loop(signals);
    }

    void loop(const InterruptHandlers& signals) {
        const long steps = scene_.simulation.steps;
        for (;;) {
            const long k = stepper_->state().step;
            summary_.steps_completed = k;
            if (k == steps) return;
            if (const int signal = signals.received(); signal != 0) {
                interrupted(signal);
                return;
            }
            const otfluid::StepReport report = stepper_->step({.keep_boundaries = keeps_boundaries(k + 1)});
            if (!report.ok()) {
                const double dt = scene_.simulation.dt;
                fail("step " + std::to_string(k) + " → " + std::to_string(k + 1) + " (t = " +
                     otfluid::rounded_text(static_cast<double>(k) * dt, 15) + " → " +
                     otfluid::rounded_text(static_cast<double>(k + 1) * dt, 15) + ") failed: " +
                     std::string(otfluid::to_string(report.status)) + ": " + report.message);
                stop_sinks();
                return;
            }
            record(report);
        }
    }

    // A resumed run whose solve at the dumped state differs from the dump (another build of otfluid, or a
    // dump edited by hand) goes on, but cannot match the uninterrupted run: it says so.
    void check_resumed_solve(const ResumePoint& point) {
        const otfluid::StateDump& dump = *point.dump;
        const otfluid::OtResult& solve = stepper_->solve();
        bool same = solve.weights == dump.state.weights;
        for (std::size_t i = 0; same && i < dump.size(); ++i)
            same = solve.diagram.cells[i].area == dump.areas[i] && solve.diagram.cells[i].centroid == dump.centroids[i];
        if (!same) {
            const std::string warning = "the solve at the resumed state does not reproduce " + point.dump_name +
                                        " bit for bit (was it written by another build?); the run goes on from it, "
                                        "but will not match an uninterrupted run exactly";
            std::cerr << "otfluid-run: warning: " << warning << "\n";
            add_warning(warning);
        }
    }

    void add_warning(const std::string& warning) {
        summary_.warning += (summary_.warning.empty() ? "" : "; ") + warning;
    }

    // The solve at step k keeps its cells' boundaries when a sink needs them.
    bool keeps_boundaries(long k) const {
        return std::any_of(sinks_.begin(), sinks_.end(), [k](const auto& sink) { return sink->needs_boundaries(k); });
    }

    // Whether the stepper's solve has a cell per particle (a failed solve may have none to draw or measure).
    bool has_all_cells() const { return stepper_->solve().diagram.cells.size() == stepper_->state().positions.size(); }

    // The stepper's current state through every sink, in order (the dump last, so that it implies the rest).
    void record(const otfluid::StepReport& report) {
        StepOutput out(context_, *stepper_, report);
        for (const auto& sink : sinks_) {
            const auto start = Clock::now();
            sink->write(out, summary_);
            out.output_ms += milliseconds_since(start);
        }
        // What no metrics row holds (the sinks after it) still counts as output time.
        summary_.totals.output_ms += out.output_ms - out.recorded_output_ms;
        const otfluid::OtResult& ot = stepper_->solve();
        progress_.update(out.step(), otfluid::rounded(out.state().time, 15), report.profile.evaluations,
                         ot.max_relative_area_error);
    }

    void stop_sinks() {
        for (const auto& sink : sinks_) sink->stopped(stepper_ ? &*stepper_ : nullptr, summary_);
    }

    void interrupted(int signal) {
        progress_.finish();
        interrupt_signal_ = signal;
        summary_.status = RunStatus::interrupted;
        summary_.interrupted_by = signal_name(signal);
        stop_sinks();
    }

    void fail(const std::string& message) {
        progress_.finish();
        std::cerr << "otfluid-run: " << message << "\n";
        if (summary_.status != RunStatus::failed) {
            summary_.status = RunStatus::failed;
            summary_.failure = message;
        }
    }

    // The last line: how the run ended and what is in the folder, as found there.
    void report_end() {
        std::error_code error;
        if (!fs::is_directory(folder_, error)) {
            std::cerr << "otfluid-run: the output folder " << folder_.string()
                      << "/ is gone (removed while the run went on?); nothing of the run is left\n";
            if (summary_.exit_code == exit_ok) summary_.exit_code = exit_failed;
            return;
        }
        if (options_.quiet && summary_.ok()) return;
        std::vector<std::string> written;
        if (fs::exists(folder_ / run_entry::scene, error)) written.emplace_back(run_entry::scene);
        for (const auto& sink : sinks_)
            if (std::optional<std::string> files = sink->written(summary_)) written.push_back(std::move(*files));
        if (fs::exists(folder_ / run_entry::summary, error)) written.emplace_back(run_entry::summary);
        const std::string where = folder_.string() + "/ (" + joined(written) + ")";
        switch (summary_.status) {
            case RunStatus::ok:
                std::cout << "otfluid-run: " << scene_.name << ": "
                          << (summary_.resumed_from ? "steps " + std::to_string(*summary_.resumed_from) + "–" +
                                                          std::to_string(summary_.steps_completed) + " (resumed)"
                                                    : otfluid::count_text(summary_.steps_completed, "step"))
                          << " in " << duration_text(1000.0 * summary_.wall_seconds) << "; results in " << where << "\n";
                break;
            case RunStatus::failed: std::cerr << "otfluid-run: the run failed; what was written is in " << where << "\n"; break;
            case RunStatus::interrupted:
                std::cerr << "otfluid-run: interrupted by " << *summary_.interrupted_by << " at step "
                          << summary_.steps_completed << " of " << scene_.simulation.steps << "; " << where
                          << " holds steps 0–" << summary_.steps_completed << "; go on with: otfluid-run --resume "
                          << folder_.string() << "\n";
                break;
        }
    }

    const RunOptions& options_;
    otfluid::SceneDef scene_;
    fs::path folder_;
    Clock::time_point started_;
    SinkContext context_;
    std::vector<std::unique_ptr<OutputSink>> sinks_;
    std::optional<otfluid::Stepper> stepper_;
    Progress progress_;
    RunSummary summary_;
    int interrupt_signal_ = 0;
};

void print_setup(const otfluid::SceneDef& scene, const RunOptions& options) {
    if (!options.quiet)
        std::cerr << "otfluid-run: " << scene.name << ": " << otfluid::count_text(scene.particle_count(), "particle")
                  << ", " << otfluid::count_text(scene.simulation.steps, "step") << "; setting up the initial state\n";
}

otfluid::Simulation set_up(const otfluid::SceneDef& scene, const RunOptions& options) {
    print_setup(scene, options);
    otfluid::Simulation simulation = otfluid::make_simulation(scene);
    if (!options.quiet)
        std::cerr << "otfluid-run: set up in " << duration_text(simulation.setup.layout_ms + simulation.setup.settle_ms)
                  << " (layout " << duration_text(simulation.setup.layout_ms) << ", settling "
                  << duration_text(simulation.setup.settle_ms) << ")\n";
    if (!simulation.setup.warning.empty()) std::cerr << "otfluid-run: warning: " << simulation.setup.warning << "\n";
    if (const std::string unstable = otfluid::stability_warning(scene); !unstable.empty())
        std::cerr << "otfluid-run: warning: " << unstable << "\n";
    return simulation;
}

void apply_threads(const RunOptions& options) {
    if (!options.threads) return;
    // Results do not depend on it; far more threads than cores would only exhaust the machine.
    constexpr int max_threads = 256;
    if (*options.threads < 1 || *options.threads > max_threads)
        throw Error("--threads " + std::to_string(*options.threads) + ": must lie in [1, " + std::to_string(max_threads) + "]");
    otfluid::set_thread_count(*options.threads);
}

// `--resume DIR`: the run in DIR goes on from its last dump (resume.hpp). Only the number of steps, the
// threads and the progress report can be given: anything else would make it another run.
int resume_run(const RunOptions& options, Clock::time_point started) {
    for (const CLI::Option* option : options.options) {
        const std::string name = option->get_name();
        if (option->count() > 0 && name != "--resume" && name != "--steps" && name != "--threads" && name != "--quiet")
            throw Error((option->nonpositional() ? name : std::string("a scene file")) +
                        " cannot be given with --resume, which continues the run as its scene.toml says (only "
                        "--steps, --threads and --quiet can be)");
    }
    const fs::path folder = *options.resume;
    otfluid::SceneDef scene;
    try {
        scene = resumed_scene(folder, options.flag_overrides);
    } catch (const Error& e) {
        throw with_flag_names(e, options);
    }
    apply_threads(options);
    const FolderLock lock(folder, "--resume");
    ResumePoint point = find_resume_point(folder, scene);
    if (point.from_dump() && point.step == scene.simulation.steps) {
        std::cout << "otfluid-run: the run in " << folder.string() << "/ is complete at step " << point.step
                  << "; give --steps N (more than " << point.step << ") to go on\n";
        return exit_ok;
    }
    RunStart start;
    if (point.from_dump()) {
        if (!options.quiet)
            std::cerr << "otfluid-run: " << scene.name << ": going on from " << point.dump_name << " (step "
                      << point.step << " of " << scene.simulation.steps << ")\n";
        start.stepper = std::move(*point.stepper);
        start.state = otfluid::state_from_dump(*point.dump, scene.fluids.size());
    } else {
        if (!options.quiet) std::cerr << "otfluid-run: no state dump in " << folder.string() << "/: starting over\n";
        otfluid::Simulation simulation = set_up(scene, options);
        start.stepper = std::move(simulation.stepper);
        start.state = std::move(simulation.state);
        start.setup = simulation.setup;
        std::vector<std::string> entries;
        for (const char* name : run_entry::all) entries.emplace_back(name);
        clear_run_folder(folder, entries);
    }
    start.resume = std::move(point);
    const InterruptHandlers signals;
    SceneRun run(options, scene, folder, started, start.state.step);
    if (start.resume->from_dump()) run.prepare_resume(*start.resume);
    return run.execute(std::move(start), signals);
}

}  // namespace

void add_run_options(CLI::App& app, RunOptions& o) {
    const auto add = [&o](CLI::Option* option) { o.options.push_back(option); };

    add(app.add_option("scene", o.scene_file, "Scene file (TOML, docs/scenes.md); default: --preset drop"));
    add(app.add_option_function<std::string>(
               "--preset", [&o](const std::string& name) { o.preset = name; }, "Run a built-in preset (see --list-presets)")
            ->type_name("NAME"));
    add(app.add_flag("--list-presets", o.list_presets, "List the presets with what each shows, and exit"));
    add(app.add_option_function<std::string>(
               "--print-preset", [&o](const std::string& name) { o.print_preset = name; },
               "Print a preset's scene file (to start a scene of your own from), and exit")
            ->type_name("NAME"));
    add(app.add_flag("--list-keys", o.list_keys, "List every scene key with its type, default and limits, and exit"));
    add(app.add_option("--out", o.out, "Output folder")->capture_default_str());
    add(app.add_option_function<std::string>(
               "--resume", [&o](const std::string& folder) { o.resume = folder; },
               "Continue the run in DIR from its last state dump (with --steps N: up to step N)")
            ->type_name("DIR"));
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
    if (options.print_preset) {
        std::cout << otfluid::preset_text(*options.print_preset);
        return exit_ok;
    }
    if (options.list_keys) {
        list_keys();
        return exit_ok;
    }
    if (options.resume) return resume_run(options, started);
    // Everything is checked before the output folder is touched.
    const fs::path folder = options.out;
    const otfluid::SceneDef scene = resolve_scene(options);
    apply_threads(options);
    // Without --out, a finished run in the default folder is replaced: running `otfluid-run` again is the
    // obvious thing to do, and nothing of a finished run is lost that running it again would not give back.
    // An interrupted, failed or killed run there is kept for --resume.
    const bool replaces_finished = !given(options, "--out") && holds_finished_run(folder);
    const auto refuse_earlier = [&](const std::vector<std::string>& earlier) {
        if (!earlier.empty() && !options.overwrite && !replaces_finished)
            throw Error("--out " + options.out + " already holds a run (" + joined(earlier) +
                        "); pass --overwrite to replace it, --resume " + options.out +
                        " to continue it, or choose another folder");
    };
    refuse_earlier(check_run_folder(folder, "--out"));
    otfluid::Simulation simulation = set_up(scene, options);

    std::error_code error;
    fs::create_directories(folder, error);
    if (error) throw Error("cannot create --out " + options.out + ": " + error.message());
    const FolderLock lock(folder, "--out");
    // Checked again under the lock: another run may have started there meanwhile.
    const std::vector<std::string> earlier = check_run_folder(folder, "--out");
    refuse_earlier(earlier);
    if (replaces_finished && !earlier.empty() && !options.quiet)
        std::cerr << "otfluid-run: replacing the finished run in " << options.out
                  << "/ (the default folder; give --out to keep runs apart)\n";
    clear_run_folder(folder, earlier);
    RunStart start;
    start.stepper = std::move(simulation.stepper);
    start.state = std::move(simulation.state);
    start.setup = simulation.setup;
    const InterruptHandlers signals;
    SceneRun run(options, scene, folder, started, 0);
    return run.execute(std::move(start), signals);
}

}  // namespace otfluid_run
