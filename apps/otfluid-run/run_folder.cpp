// The output folder's checks, lock and listings.
#include "run_folder.hpp"

#include <cstdint>
#include <cstdio>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "otfluid/error.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;
using otfluid::Error;

bool exists_no_follow(const fs::path& path) {
    std::error_code error;
    return fs::exists(fs::symlink_status(path, error));
}

}  // namespace

namespace {

constexpr std::string_view fingerprint_prefix = "# otfluid-run scene fingerprint ";

std::string fingerprint_of(std::string_view text) {
    std::uint64_t hash = 14695981039346656037ull;   // FNV-1a, 64 bits
    for (const unsigned char c : text) {
        hash ^= c;
        hash *= 1099511628211ull;
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
    return hex;
}

}  // namespace

std::string fingerprinted_scene(std::string_view scene_text) {
    return std::string(fingerprint_prefix) + fingerprint_of(scene_text) +
           " (--resume refuses this file once edited)\n" + std::string(scene_text);
}

void check_scene_fingerprint(const fs::path& file) {
    const std::string text = otfluid::read_text_file(file, "scene file", otfluid::max_scene_file_bytes);
    if (!text.starts_with(fingerprint_prefix)) return;
    const std::size_t end = text.find('\n');
    if (end == std::string::npos) throw otfluid::Error(file.string() + ":1: a fingerprint line and no scene");
    const std::string recorded = text.substr(fingerprint_prefix.size(), 16);
    const std::string found = fingerprint_of(std::string_view(text).substr(end + 1));
    if (recorded != found)
        throw otfluid::Error(file.string() + " was edited since the run wrote it (fingerprint " + found + ", written " +
                             recorded + "): --resume goes on with the run as it was. To run the edited scene, start "
                             "a new run from it: otfluid-run " + file.string() + " --out NEW_FOLDER");
}

bool holds_run(const fs::path& folder) {
    return exists_no_follow(folder / run_entry::scene) && exists_no_follow(folder / run_entry::metrics);
}

namespace {

// The numbered files of a run: frames/frame_00042.png and vtk/cells_00042.vtp, written and found by the
// same two names.
struct NumberedName {
    std::string_view prefix;
    std::string_view suffix;
};
constexpr NumberedName frame_file{"frame_", ".png"};
constexpr NumberedName vtk_cell_file{"cells_", ".vtp"};
constexpr NumberedName vtk_particle_file{"particles_", ".vtp"};

// "prefix00042suffix": index k with at least five digits.
std::string numbered_name(NumberedName kind, long index) {
    char digits[24];
    std::snprintf(digits, sizeof digits, "%05ld", index);
    std::string name(kind.prefix);
    name += digits;
    name += kind.suffix;
    return name;
}

// "prefix_00042.suffix" → 42; -1 if the name is not of that form.
long numbered(std::string_view name, std::string_view prefix, std::string_view suffix) {
    if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) || !name.ends_with(suffix)) return -1;
    const std::string_view digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    long value = -1;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (error != std::errc{} || end != digits.data() + digits.size() || digits.size() < 5 || value < 0) return -1;
    return value;
}

std::vector<std::pair<long, fs::path>> numbered_files(const fs::path& folder, std::string_view prefix,
                                                      std::string_view suffix) {
    std::vector<std::pair<long, fs::path>> files;
    std::error_code error;
    for (fs::directory_iterator entry(folder, error), end; !error && entry != end; entry.increment(error)) {
        const long k = numbered(entry->path().filename().string(), prefix, suffix);
        if (k >= 0) files.emplace_back(k, entry->path());
    }
    std::sort(files.begin(), files.end());
    return files;
}

}  // namespace

std::string frame_name(long index) { return numbered_name(frame_file, index); }
std::string vtk_cells_name(long index) { return numbered_name(vtk_cell_file, index); }
std::string vtk_particles_name(long index) { return numbered_name(vtk_particle_file, index); }

bool is_temporary_name(std::string_view name) {
    return name.size() > 1 && name.front() == '.' && name.find(".tmp-") != std::string_view::npos;
}

std::vector<fs::path> temporary_files(const fs::path& folder) {
    std::vector<fs::path> found;
    for (const fs::path& place : {folder, folder / run_entry::frames, folder / run_entry::state, folder / run_entry::vtk}) {
        std::error_code error;
        for (fs::directory_iterator entry(place, error), end; !error && entry != end; entry.increment(error))
            if (is_temporary_name(entry->path().filename().string())) found.push_back(entry->path());
    }
    std::sort(found.begin(), found.end());
    return found;
}

void remove_temporary_files(const fs::path& folder, const fs::path& keep) {
    for (const fs::path& file : temporary_files(folder)) {
        if (!keep.empty() && file == keep) continue;
        std::error_code error;
        fs::remove(file, error);
        if (error) throw Error("cannot remove " + file.string() + ", left by an earlier run: " + error.message());
    }
}

std::optional<fs::path> enclosing_run(const fs::path& path) {
    std::error_code error;
    const fs::path absolute = fs::absolute(path, error).lexically_normal();
    if (error) return std::nullopt;
    for (fs::path above = absolute.parent_path(); !above.empty(); above = above.parent_path()) {
        if (holds_run(above)) return above;
        if (above == above.root_path()) break;
    }
    return std::nullopt;
}

std::vector<std::string> check_run_folder(const fs::path& folder, std::string_view flag) {
    const std::string named = std::string(flag) + " " + folder.string();
    if (folder.empty()) throw Error(std::string(flag) + " must name a folder");
    std::error_code error;
    const fs::file_status link = fs::symlink_status(folder, error);
    if (fs::is_symlink(link)) {
        const fs::path target = fs::read_symlink(folder, error);
        throw Error(named + " is a symbolic link" + (error ? "" : " (to " + target.string() + ")") +
                    "; give the folder itself");
    }
    if (fs::exists(link) && !fs::is_directory(link))
        throw Error(named + " exists and is not a folder (a file, a device or a socket)");
    if (const auto run = enclosing_run(folder)) throw Error(named + " is inside the folder of another run, " + run->string());
    std::vector<std::string> found;
    if (!fs::exists(link)) return found;
    for (const char* name : run_entry::all)
        if (exists_no_follow(folder / name)) found.emplace_back(name);
    for (const fs::path& file : temporary_files(folder))
        if (file.parent_path() == folder) found.push_back(file.filename().string());
    return found;
}

FolderLock::FolderLock(const fs::path& folder, std::string_view flag) {
    handle_ = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (handle_ < 0) {
        const int why = errno;
        throw Error("cannot open " + std::string(flag) + " " + folder.string() + ": " + std::strerror(why));
    }
    if (::flock(handle_, LOCK_EX | LOCK_NB) != 0) {
        const int why = errno;
        ::close(handle_);
        handle_ = -1;
        if (why == EWOULDBLOCK)
            throw Error(std::string(flag) + " " + folder.string() + " is in use by another otfluid-run");
        throw Error("cannot lock " + std::string(flag) + " " + folder.string() + ": " + std::strerror(why));
    }
}

FolderLock::~FolderLock() {
    if (handle_ >= 0) ::close(handle_);
}

std::vector<std::pair<long, fs::path>> state_dumps(const fs::path& folder) {
    return numbered_files(folder / run_entry::state, "step_", ".csv");
}

std::vector<std::pair<long, fs::path>> frame_files(const fs::path& folder) {
    return numbered_files(folder / run_entry::frames, frame_file.prefix, frame_file.suffix);
}

std::vector<std::pair<long, fs::path>> vtk_cell_files(const fs::path& folder) {
    return numbered_files(folder / run_entry::vtk, vtk_cell_file.prefix, vtk_cell_file.suffix);
}

std::vector<std::pair<long, fs::path>> vtk_particle_files(const fs::path& folder) {
    return numbered_files(folder / run_entry::vtk, vtk_particle_file.prefix, vtk_particle_file.suffix);
}

}  // namespace otfluid_run
