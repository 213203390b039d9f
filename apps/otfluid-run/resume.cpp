// Finding where a run goes on from, and checking that everything it keeps is there.
#include "resume.hpp"

#include <system_error>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/render.hpp"
#include "otfluid/state_io.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;
using otfluid::Error;

// A run that failed fails again at the same step: summary.json's status says so.
std::string failure_of(const fs::path& folder) {
    std::error_code error;
    if (!fs::is_regular_file(folder / run_entry::summary, error)) return {};
    const std::string text =
        otfluid::read_text_file(folder / run_entry::summary, "summary file", otfluid::max_scene_file_bytes);
    // A run that failed writing its output (a full disk) goes on once the cause is gone.
    if (text.find("\"status\": \"failed\"") == std::string::npos || text.find("\"resumable\": true") != std::string::npos)
        return {};
    // The message up to its first quote or escape: enough to say why.
    const std::string key = "\"failure\": \"";
    const std::size_t begin = text.find(key);
    if (begin == std::string::npos) return "see its summary.json";
    const std::size_t from = begin + key.size();
    return text.substr(from, text.find_first_of("\"\\", from) - from);
}

// The dump must be of this scene: its particles, fluids, target areas (bit for bit, as the scene makes
// them), free surface, step and time.
void check_dump_fits(const otfluid::StateDump& dump, const otfluid::StepperDef& def, const otfluid::SceneDef& scene,
                     long step, const std::string& name) {
    const auto refuse = [&](const std::string& why) { throw Error("cannot resume from " + name + ": " + why); };
    if (dump.size() != def.target_areas.size())
        refuse("it has " + std::to_string(dump.size()) + " particles, the scene " +
               std::to_string(def.target_areas.size()));
    if (dump.target_areas != def.target_areas) refuse("its target areas are not those of the scene");
    if (dump.free_surface != def.free_surface) refuse("its free_surface line does not match the scene");
    std::size_t i = 0;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f)
        for (int p = 0; p < scene.fluids[f].particles; ++p, ++i)
            if (dump.state.fluid[i] != static_cast<int>(f))
                refuse("particle " + std::to_string(i) + " is of fluid " + std::to_string(dump.state.fluid[i]) +
                       ", the scene's fluid " + std::to_string(f));
    if (dump.state.step != step) refuse("its step line says " + std::to_string(dump.state.step));
    if (dump.state.time != static_cast<double>(step) * def.dt)
        refuse("its time " + otfluid::format_double(dump.state.time) + " is not step × dt");
}

}  // namespace

otfluid::SceneDef resumed_scene(const fs::path& folder, const std::vector<std::string>& overrides) {
    const std::string named = "--resume " + folder.string();
    if (folder.empty()) throw Error("--resume must name the folder of a run");
    std::error_code error;
    const fs::file_status link = fs::symlink_status(folder, error);
    if (!fs::exists(link)) throw Error(named + ": no such folder");
    if (fs::is_symlink(link)) throw Error(named + " is a symbolic link; give the folder itself");
    if (!fs::is_directory(link)) throw Error(named + " is not a folder");
    for (const char* name : run_entry::all) {
        const fs::file_status status = fs::symlink_status(folder / name, error);
        const bool folder_entry = std::string_view(name) == run_entry::frames || std::string_view(name) == run_entry::state ||
                                  std::string_view(name) == run_entry::vtk;
        if (fs::exists(status) && (folder_entry ? !fs::is_directory(status) : !fs::is_regular_file(status)))
            throw Error(named + ": " + name + " is not a " + (folder_entry ? "folder" : "regular file") +
                        " (a symbolic link?): not a run otfluid-run wrote");
    }
    if (!holds_run(folder))
        throw Error(named + " holds no run to resume (no scene.toml or no metrics.csv)");
    // Checking the scene reads no layout file (a `layout = "file"` input may be gone): the positions
    // come from the dump, and only a run that starts over (no dump yet) makes its layout again.
    check_scene_fingerprint(folder / run_entry::scene);
    return otfluid::load_scene(folder / run_entry::scene, overrides);
}

ResumePoint find_resume_point(const fs::path& folder, const otfluid::SceneDef& scene) {
    const std::string named = "--resume " + folder.string();
    if (const std::string failure = failure_of(folder); !failure.empty())
        throw Error(named + ": the run failed (" + failure + "); resuming it would fail the same way");
    ResumePoint point;
    const auto dumps = state_dumps(folder);
    if (dumps.empty()) return point;   // killed before its first dump: it starts over
    point.step = dumps.back().first;
    const fs::path& dump_file = dumps.back().second;
    point.dump_name = std::string(run_entry::state) + "/" + dump_file.filename().string();
    const long steps = scene.simulation.steps;
    if (point.step > steps)
        throw Error(named + ": the run is at step " + std::to_string(point.step) + ", beyond --steps " +
                    std::to_string(steps) + " (a run cannot go back; give --steps " + std::to_string(point.step) +
                    " or more)");
    point.dump = otfluid::read_state_dump(dump_file);
    point.stepper = otfluid::make_stepper_def(scene);
    check_dump_fits(*point.dump, *point.stepper, scene, point.step, dump_file.string());

    point.metrics = read_metrics_prefix(folder / run_entry::metrics, point.step, scene);
    if (point.metrics.rows.empty() || point.metrics.rows.back().step != point.step)
        throw Error(named + ": metrics.csv has no row for step " + std::to_string(point.step) + " of " + point.dump_name +
                    " (rows up to step " +
                    (point.metrics.rows.empty() ? std::string("none") : std::to_string(point.metrics.rows.back().step)) + ")");

    if (point.step == steps) return point;   // complete: nothing to run
    const OutputSchedule schedule(scene);
    point.frames = schedule.frames_before_end(point.step);
    // Every picture the run drew up to the resumed step, numbered from 0: the PNG frames and the VTK cells.
    const auto require_first = [&](const std::vector<std::pair<long, fs::path>>& files, const std::string& folder_name,
                                   std::string (*name_of)(long)) {
        for (int k = 0; k < point.frames; ++k)
            if (static_cast<int>(files.size()) <= k || files[static_cast<std::size_t>(k)].first != k)
                throw Error(named + ": " + folder_name + "/" + name_of(k) + " is missing (the run at step " +
                            std::to_string(point.step) + " drew " + std::to_string(point.frames) + " frames)");
    };
    if (scene.output.frames) require_first(frame_files(folder), run_entry::frames, frame_name);
    if (scene.output.vtk) require_first(vtk_cell_files(folder), run_entry::vtk, vtk_cells_name);
    if (scene.output.gif) {
        // The finished animation, or the temporary file a killed run was writing: any with enough frames.
        std::vector<fs::path> candidates;
        std::error_code error;
        if (fs::is_regular_file(folder / run_entry::gif, error)) candidates.push_back(folder / run_entry::gif);
        for (const fs::path& file : temporary_files(folder))
            if (file.parent_path() == folder && file.filename().string().starts_with(std::string(".") + run_entry::gif))
                candidates.push_back(file);
        int best = -1;
        for (const fs::path& candidate : candidates) {
            int complete = 0;
            try {
                complete = otfluid::gif_complete_frames(candidate);
            } catch (const Error&) {
                continue;
            }
            if (complete >= point.frames && !point.gif_source) point.gif_source = candidate;
            best = std::max(best, complete);
        }
        if (!point.gif_source)
            throw Error(named + ": animation.gif is missing or has " + (best < 0 ? "no" : std::to_string(best)) +
                        " of the " + std::to_string(point.frames) + " frames up to step " + std::to_string(point.step));
    }
    return point;
}

}  // namespace otfluid_run
