// Whole files in and out. Reads are bounded and accept regular files only, so /dev/zero or a FIFO given as
// a scene or a CSV file is refused instead of read until memory runs out or blocking forever. Files written
// once go through a temporary name in the same folder and a rename, so an interrupted run never leaves a
// torn file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace otfluid {

// Limits of read_text_file (docs/output-formats.md, "Limits on what is read").
inline constexpr std::uintmax_t max_scene_file_bytes = 16u << 20;   // 16 MiB
inline constexpr std::uintmax_t max_data_file_bytes = 4ull << 30;   // 4 GiB: a state dump of 10⁷ particles

// The content of `file`, a regular file of at most `max_bytes`. Throws otfluid::Error naming the file and
// saying why (missing, a folder, a device or FIFO, too large, unreadable); `what` names its role ("scene file").
std::string read_text_file(const std::filesystem::path& file, std::string_view what, std::uintmax_t max_bytes);

// Writes `content` to `file` atomically (temporary sibling, flush, rename). Throws otfluid::Error.
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

// The temporary sibling used for `file` (e.g. for writers that stream through a C library).
std::filesystem::path temporary_path_for(const std::filesystem::path& file);

}  // namespace otfluid
