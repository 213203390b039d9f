// Files written once go through a temporary name in the same folder and a rename, so an interrupted
// run never leaves a torn file.
#pragma once

#include <filesystem>
#include <string_view>

namespace otfluid {

// Writes `content` to `file` atomically (temporary sibling, flush, rename). Throws otfluid::Error.
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

// The temporary sibling used for `file` (e.g. for writers that stream through a C library).
std::filesystem::path temporary_path_for(const std::filesystem::path& file);

}  // namespace otfluid
