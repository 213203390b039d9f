// The CSV reader and writer. Numbers are read with std::from_chars (locale-independent, no silent partial parses);
// written by format_double in the shortest form that reads back bit for bit, a state dumped to CSV and read
// again is the same state.
#include "otfluid/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>
#include <system_error>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"

namespace otfluid {

namespace {

std::string_view trim(std::string_view text) {
    constexpr std::string_view blanks = " \t";
    const auto first = text.find_first_not_of(blanks);
    if (first == std::string_view::npos) return {};
    const auto last = text.find_last_not_of(blanks);
    return text.substr(first, last - first + 1);
}

std::vector<std::string_view> split_cells(std::string_view line) {
    std::vector<std::string_view> cells;
    std::size_t begin = 0;
    while (true) {
        const auto comma = line.find(',', begin);
        cells.push_back(trim(line.substr(begin, comma == std::string_view::npos ? comma : comma - begin)));
        if (comma == std::string_view::npos) return cells;
        begin = comma + 1;
    }
}

// Lines without their terminator; a trailing '\r' (CRLF files) is dropped too.
std::vector<std::string_view> split_lines(std::string_view text) {
    std::vector<std::string_view> lines;
    std::size_t begin = 0;
    while (begin < text.size()) {
        auto end = text.find('\n', begin);
        if (end == std::string_view::npos) end = text.size();
        std::string_view line = text.substr(begin, end - begin);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines.push_back(line);
        begin = end + 1;
    }
    return lines;
}

// A cell or column name quoted for a message, cut after 24 characters: enough to see what is wrong, and
// little of a file that was never a table (a path to a system file quotes only its first few characters).
std::string in_quotes(std::string_view text) {
    std::size_t shown = std::min<std::size_t>(24, text.size());
    // Not inside a UTF-8 sequence: back to the start of the character cut.
    while (shown < text.size() && shown > 0 && (static_cast<unsigned char>(text[shown]) & 0xC0u) == 0x80u) --shown;
    std::string out = "\"";
    out += text.substr(0, shown);
    out += shown < text.size() ? "…\"" : "\"";
    return out;
}

// Accepts exactly a finite decimal number: no trailing text, no nan/inf, no out-of-range exponent.
// A leading '+' is allowed since spreadsheets write it; from_chars alone rejects it.
bool parse_finite(std::string_view cell, double& value) {
    std::string_view digits = cell;
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+') digits.remove_prefix(1);
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    return error == std::errc{} && end == digits.data() + digits.size() && std::isfinite(value);
}

}  // namespace

int CsvTable::column_index(std::string_view name) const {
    for (std::size_t c = 0; c < columns.size(); ++c)
        if (columns[c] == name) return static_cast<int>(c);
    return -1;
}

std::vector<double> CsvTable::column(std::string_view name) const {
    const int c = column_index(name);
    if (c < 0) throw Error(source.string() + ": no column " + in_quotes(name));
    std::vector<double> values;
    values.reserve(rows.size());
    for (const auto& row : rows) values.push_back(row[static_cast<std::size_t>(c)]);
    return values;
}

CsvTable read_csv(const std::filesystem::path& file) {
    return parse_csv(read_text_file(file, "CSV file", max_data_file_bytes), file);
}

CsvTable parse_csv(std::string_view text, const std::filesystem::path& file) {
    CsvTable table;
    table.source = file;
    const std::string name = file.string();
    const auto fail = [&](std::size_t line_index, const std::string& why) {
        throw Error(name + ":" + std::to_string(line_index + 1) + ": " + why);
    };

    std::string_view body = text;
    // Spreadsheets often save UTF-8 with a byte-order mark, which would otherwise stick to the first name.
    if (body.starts_with("\xEF\xBB\xBF")) body.remove_prefix(3);
    const std::vector<std::string_view> lines = split_lines(body);
    std::size_t index = 0;
    for (; index < lines.size(); ++index) {
        const std::string_view line = trim(lines[index]);
        if (line.empty()) continue;
        if (line.front() != '#') break;
        const std::string_view comment = line.substr(1);
        const auto equals = comment.find('=');
        // Free-text comments (no '=') are for people, not for the program.
        if (equals == std::string_view::npos) continue;
        const std::string_view key = trim(comment.substr(0, equals));
        if (key.empty()) fail(index, "comment " + in_quotes(line) + " has no key before '='");
        table.comments[std::string(key)] = std::string(trim(comment.substr(equals + 1)));
    }
    if (index == lines.size()) throw Error(name + ": no header line");

    std::set<std::string_view> seen;
    for (const std::string_view column : split_cells(lines[index])) {
        if (column.empty()) fail(index, "empty column name in the header");
        if (!seen.insert(column).second) fail(index, "column " + in_quotes(column) + " appears twice");
        table.columns.emplace_back(column);
    }
    ++index;

    // Blank lines are allowed only at the end: one in the middle would silently split the data.
    std::size_t last_data = lines.size();
    while (last_data > index && trim(lines[last_data - 1]).empty()) --last_data;

    const std::size_t width = table.columns.size();
    for (; index < last_data; ++index) {
        const std::string_view line = lines[index];
        if (trim(line).empty()) fail(index, "blank line inside the data");
        if (trim(line).front() == '#') continue;
        const std::vector<std::string_view> cells = split_cells(line);
        if (cells.size() != width)
            fail(index, "expected " + std::to_string(width) + " cells, found " + std::to_string(cells.size()));
        std::vector<double> row(width);
        for (std::size_t c = 0; c < width; ++c) {
            const std::string prefix = "column " + in_quotes(table.columns[c]) + ": ";
            if (cells[c].empty()) fail(index, prefix + "empty cell");
            if (!parse_finite(cells[c], row[c])) fail(index, prefix + in_quotes(cells[c]) + " is not a finite number");
        }
        table.rows.push_back(std::move(row));
        table.line_numbers.push_back(static_cast<int>(index + 1));
    }
    return table;
}

CsvWriter& CsvWriter::raw(std::string_view cell) {
    if (line_started_) text_ += ',';
    text_ += cell;
    line_started_ = true;
    return *this;
}

CsvWriter& CsvWriter::cell(std::string_view text) {
    if (text.find_first_of(",\"\r\n") != std::string_view::npos)
        throw Error("CSV cell " + in_quotes(text.substr(0, 80)) + ": a comma, quote or line break cannot be written");
    return raw(text);
}

CsvWriter& CsvWriter::cell(double value) { return raw(format_double(value)); }

CsvWriter& CsvWriter::cells(std::initializer_list<std::string_view> texts) {
    for (const std::string_view text : texts) cell(text);
    return *this;
}

CsvWriter& CsvWriter::comment(std::string_view key, std::string_view value) {
    text_ += "# ";
    text_ += key;
    text_ += '=';
    text_ += value;
    text_ += '\n';
    return *this;
}

CsvWriter& CsvWriter::end_line() {
    text_ += '\n';
    line_started_ = false;
    return *this;
}

std::string CsvWriter::take() {
    std::string text = std::move(text_);
    text_.clear();
    line_started_ = false;
    return text;
}

}  // namespace otfluid
