// libFuzzer target: `--set` overrides (the overrides of otfluid::parse_scene), one per line of the input,
// on the drop preset's text. The same properties as fuzz_scene.cpp.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_scene_checks.hpp"
#include "otfluid/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> overrides;
    for (std::size_t begin = 0; begin <= text.size() && overrides.size() < 16;) {
        const std::size_t end = std::min(text.find('\n', begin), text.size());
        overrides.emplace_back(text.substr(begin, end - begin));
        begin = end + 1;
    }
    otfluid::fuzz::check_scene_text(otfluid::preset_text("drop"), overrides);
    return 0;
}
