// A run's output folder: the entries a run writes there (only those are replaced by --overwrite or taken up
// by --resume), the checks on the folder given, the lock that keeps two runs out of one folder, and the
// temporary files a killed run leaves behind.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace otfluid_run {

// What a run writes into its folder; an earlier run is recognised by these names (and by temporary files).
namespace run_entry {
inline constexpr const char* frames = "frames";
inline constexpr const char* state = "state";
inline constexpr const char* metrics = "metrics.csv";
inline constexpr const char* gif = "animation.gif";
inline constexpr const char* scene = "scene.toml";
inline constexpr const char* summary = "summary.json";
inline constexpr const char* vtk = "vtk";
inline constexpr const char* vtk_series = "cells.pvd";   // inside vtk/
inline constexpr const char* vtk_particle_series = "particles.pvd";   // inside vtk/
inline constexpr const char* all[] = {frames, state, metrics, gif, scene, summary, vtk};
}  // namespace run_entry

// Checks a folder for a new run (`flag` names it in messages, "--out"): not empty, not something other
// than a folder (a file, a device), not a symbolic link, not inside the folder of another run. Returns the
// entries of an earlier run in it, temporary files included (none if it does not exist). Throws
// otfluid::Error.
std::vector<std::string> check_run_folder(const std::filesystem::path& folder, std::string_view flag);

// Whether a folder holds a run another otfluid-run wrote: its scene.toml and metrics.csv, the first two
// files every run writes (symbolic links not followed). A summary.json alone is no run: `solve --json
// summary.json` writes one, and a second solve beside it must not be refused.
bool holds_run(const std::filesystem::path& folder);

// scene.toml as a run writes it: a first comment line holding a fingerprint (FNV-1a, 64 bits) of the scene
// text below it, so that --resume can tell a file edited since (docs/cli.md, "Resuming a run").
std::string fingerprinted_scene(std::string_view scene_text);
// Throws otfluid::Error when scene.toml's fingerprint does not match the text below it. A file without the
// line (written by an otfluid-run before it) passes, and is checked against the dump as before.
void check_scene_fingerprint(const std::filesystem::path& file);

// The nearest folder above `path` that holds a run (its scene.toml and metrics.csv, or its summary.json),
// if any: no output goes inside another run's folder, where it would be taken for part of that run (or
// replace one of its files) and be removed by its --overwrite.
std::optional<std::filesystem::path> enclosing_run(const std::filesystem::path& path);

// Whether a file name is that of a temporary file (".NAME.tmp-PID", files.hpp), left by a killed run.
bool is_temporary_name(std::string_view name);
// The temporary files in a run's folder, frames/, state/ and vtk/.
std::vector<std::filesystem::path> temporary_files(const std::filesystem::path& folder);
// Removes them (all but `keep`); throws otfluid::Error naming one that cannot be removed.
void remove_temporary_files(const std::filesystem::path& folder, const std::filesystem::path& keep = {});

// An exclusive lock on the folder for as long as it lives (flock on the folder itself: no lock file, and a
// killed run's lock goes with it). Throws otfluid::Error if another process holds it.
class FolderLock {
public:
    FolderLock(const std::filesystem::path& folder, std::string_view flag);
    ~FolderLock();
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

private:
    int handle_ = -1;
};

// The state dumps under state/ (state/step_NNNNN.csv), as (step, path) in step order.
std::vector<std::pair<long, std::filesystem::path>> state_dumps(const std::filesystem::path& folder);
// The frames under frames/ (frames/frame_NNNNN.png), as (index, path) in index order.
std::vector<std::pair<long, std::filesystem::path>> frame_files(const std::filesystem::path& folder);
// The frames' cells under vtk/ (vtk/cells_NNNNN.vtp), as (index, path) in index order.
std::vector<std::pair<long, std::filesystem::path>> vtk_cell_files(const std::filesystem::path& folder);

// The particle clouds under vtk/ (vtk/particles_NNNNN.vtp), as (index, path) in index order.
std::vector<std::pair<long, std::filesystem::path>> vtk_particle_files(const std::filesystem::path& folder);

// "frame_00042.png": frame k under frames/ (at least five digits).
std::string frame_name(long index);
// "cells_00042.vtp": frame k's cells under vtk/ (at least five digits).
std::string vtk_cells_name(long index);
// "particles_00042.vtp": frame k's particles under vtk/.
std::string vtk_particles_name(long index);

}  // namespace otfluid_run
