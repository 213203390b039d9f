// Plain-text data files: doubles in shortest round-trip form (they read back bit for bit) and a small
// CSV reader whose errors name the file, the line and the value.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace otfluid {

// Shortest decimal form that reads back to the same double (std::to_chars). Non-finite values throw.
std::string format_double(double value);

// `text` as a double-quoted string that reads back the same in TOML and in JSON: quote, backslash and
// control characters (and DEL) escaped, \n \t \r by name, the others as \u00XX.
std::string quoted_string(std::string_view text);

// A CSV file with a header line; lines starting with '#' before the header are comments kept as
// `comments` (e.g. "# air_weight=0.25" gives comments["air_weight"] = "0.25"). Every cell must be a finite
// number; a malformed file throws otfluid::Error naming the file, line and value. Cells are trimmed of
// spaces, CRLF line ends are accepted, blank lines may only trail and "#" lines after the header are skipped.
struct CsvTable {
    std::filesystem::path source;
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;        // rows[r][c]
    std::map<std::string, std::string> comments;  // "# key=value" lines
    std::vector<int> line_numbers;                // file line of each row (for messages)

    int column_index(std::string_view name) const;          // -1 when absent
    std::vector<double> column(std::string_view name) const;  // throws when absent
};
CsvTable read_csv(const std::filesystem::path& file);

}  // namespace otfluid
