// Plain-text data tables: a small CSV reader whose errors name the file, the line and the value, and the one
// CSV writer of otfluid (state dumps, metrics.csv, `solve`'s results). Numbers are written with format_double
// (otfluid/format.hpp), so a table written and read back holds the same doubles.
#pragma once

#include <concepts>
#include <initializer_list>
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

// CSV text built a line at a time: cells joined by commas, doubles in format_double's shortest round-trip
// form (what parse_csv reads back bit for bit), whole numbers as written. There is no quoting: a text cell
// holding a comma, a quote or a line break throws otfluid::Error (no file otfluid writes needs one).
class CsvWriter {
public:
    CsvWriter& comment(std::string_view key, std::string_view value);   // "# key=value", before the header
    CsvWriter& cell(std::string_view text);
    CsvWriter& cell(double value);
    template <std::integral Whole>
        requires(!std::same_as<Whole, bool>)
    CsvWriter& cell(Whole value) {
        return raw(std::to_string(value));
    }
    // Cells of a header or a row, in order.
    CsvWriter& cells(std::initializer_list<std::string_view> texts);
    CsvWriter& end_line();

    const std::string& text() const { return text_; }
    std::string take();   // the text so far; the writer starts again empty

private:
    CsvWriter& raw(std::string_view cell);
    std::string text_;
    bool line_started_ = false;
};

}  // namespace otfluid
