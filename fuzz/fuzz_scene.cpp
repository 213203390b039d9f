// libFuzzer target: scene files (otfluid::parse_scene). Whatever the text, it parses to a scene or throws
// otfluid::Error; no crash, hang, sanitizer report or other exception. A scene that parses writes back
// (to_toml) to text that parses to the same scene, and a small one lays out and steps (with the solver
// capped, so that a slow case is not taken for a hang).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "fuzz_scene_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    otfluid::fuzz::check_scene_text(text, {});
    return 0;
}
