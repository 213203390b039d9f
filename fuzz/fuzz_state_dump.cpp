// libFuzzer target: state dumps (otfluid::parse_state_dump, what `--resume` reads). Whatever the text, it
// parses or throws otfluid::Error, and a dump that parses writes back to text that parses to the same
// dump, bit for bit.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "otfluid/error.hpp"
#include "otfluid/state_io.hpp"

namespace {

bool same(const otfluid::StateDump& a, const otfluid::StateDump& b) {
    return a.state == b.state && a.areas == b.areas && a.centroids == b.centroids && a.target_areas == b.target_areas &&
           a.free_surface == b.free_surface;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    otfluid::StateDump dump;
    try {
        dump = otfluid::parse_state_dump(text, "fuzz.csv");
    } catch (const otfluid::Error&) {
        return 0;
    }
    if (!dump.complete_and_finite()) std::abort();
    if (!same(otfluid::parse_state_dump(otfluid::format_state_dump(dump), "again.csv"), dump)) std::abort();
    return 0;
}
