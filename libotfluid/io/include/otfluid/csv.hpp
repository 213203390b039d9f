// Plain-text data tables: a small CSV reader whose errors name the file, the line and the value. Numbers are
// written with format_double (otfluid/format.hpp), so a table written and read back holds the same doubles.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/format.hpp"

namespace otfluid {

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
// Reads `file` (a regular file of at most max_data_file_bytes, otfluid/files.hpp).
CsvTable read_csv(const std::filesystem::path& file);
// The same from text already in memory; `source` names it in messages and in CsvTable::source.
CsvTable parse_csv(std::string_view text, const std::filesystem::path& source);

}  // namespace otfluid
