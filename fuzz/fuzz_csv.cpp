// libFuzzer target: CSV tables (otfluid::parse_csv, read by `solve --sites` and `--targets`). Whatever the
// text, it parses or throws otfluid::Error, and every cell of a table that parses is a finite number in a
// row of the header's width.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const otfluid::CsvTable table = otfluid::parse_csv(text, "fuzz.csv");
        if (table.rows.size() != table.line_numbers.size()) std::abort();
        for (const auto& row : table.rows) {
            if (row.size() != table.columns.size()) std::abort();
            for (const double value : row)
                if (!std::isfinite(value)) std::abort();
        }
    } catch (const otfluid::Error&) {
    }
    return 0;
}
