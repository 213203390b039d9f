// Atomic whole-file writes: the content goes to a hidden sibling first and is renamed over the target,
// so readers (and a run killed half-way) see either the old file or the complete new one.
#include "otfluid/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "otfluid/error.hpp"

namespace otfluid {

std::filesystem::path temporary_path_for(const std::filesystem::path& file) {
    // Same folder as the target: rename() is only atomic within one file system. The process id keeps
    // two runs writing the same output from trampling on each other's temporary file.
    std::string name = ".";
    name += file.filename().string();
    name += ".tmp-";
    name += std::to_string(::getpid());
    return file.parent_path() / name;
}

void write_file_atomically(const std::filesystem::path& file, std::string_view content) {
    const std::filesystem::path temporary = temporary_path_for(file);
    const auto fail = [&](const std::string& why) {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        throw Error("cannot write " + file.string() + ": " + why);
    };

    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) fail(std::strerror(errno));
        out.write(content.data(), static_cast<std::streamsize>(content.size()));
        out.flush();
        out.close();
        // A full disk shows up here, on flush or close, not on write.
        if (!out) fail("write to " + temporary.string() + " failed");
    }

    std::error_code error;
    std::filesystem::rename(temporary, file, error);
    if (error) fail(error.message());
}

}  // namespace otfluid
