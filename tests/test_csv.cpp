// Number format, CSV reader and atomic writes: numbers read back bit for bit, malformed files are rejected
// with the file, line and value in the message, and an atomic write never leaves a temporary behind.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "otfluid/atomic_file.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

// A fresh, empty folder per test so listings of it mean something.
fs::path scratch_folder(const std::string& name) {
    const fs::path folder = fs::path(OTFLUID_TEST_TMP) / "csv" / name;
    fs::remove_all(folder);
    fs::create_directories(folder);
    return folder;
}

// Written with a plain stream, not write_file_atomically, so the reader tests do not depend on it.
fs::path write_text(const fs::path& file, const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
    return file;
}

std::string read_text(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

double parse(const std::string& text) {
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    REQUIRE(error == std::errc{});
    REQUIRE(end == text.data() + text.size());
    return value;
}

std::vector<fs::path> listing(const fs::path& folder) {
    std::vector<fs::path> names;
    for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename());
    return names;
}

}  // namespace

TEST_CASE("format_double round-trips random doubles bit for bit", "[csv]") {
    std::mt19937_64 random(20240611);
    int checked = 0;
    for (int k = 0; k < 200000; ++k) {
        const double value = std::bit_cast<double>(random());
        if (!std::isfinite(value)) continue;
        const std::string text = otfluid::format_double(value);
        INFO(text);
        REQUIRE(std::bit_cast<std::uint64_t>(parse(text)) == std::bit_cast<std::uint64_t>(value));
        ++checked;
    }
    CHECK(checked > 190000);
}

TEST_CASE("format_double writes short forms and rejects non-finite values", "[csv]") {
    CHECK(otfluid::format_double(1.0) == "1");
    CHECK(otfluid::format_double(0.1) == "0.1");
    CHECK(otfluid::format_double(-2.5) == "-2.5");
    CHECK(otfluid::format_double(0.0) == "0");
    CHECK(otfluid::format_double(-0.0) == "-0");
    CHECK(std::signbit(parse(otfluid::format_double(-0.0))));
    for (const double edge : {std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
                              std::numeric_limits<double>::min(), std::numeric_limits<double>::denorm_min(),
                              std::numeric_limits<double>::epsilon(), 1e300, 123456789012345678.0}) {
        CHECK(std::bit_cast<std::uint64_t>(parse(otfluid::format_double(edge))) == std::bit_cast<std::uint64_t>(edge));
    }
    CHECK_THROWS_AS(otfluid::format_double(std::numeric_limits<double>::quiet_NaN()), otfluid::Error);
    CHECK_THROWS_AS(otfluid::format_double(std::numeric_limits<double>::infinity()), otfluid::Error);
    CHECK_THROWS_AS(otfluid::format_double(-std::numeric_limits<double>::infinity()), otfluid::Error);
}

TEST_CASE("read_csv reads the header, the rows, the comments and the line numbers", "[csv]") {
    const fs::path folder = scratch_folder("good");
    const fs::path file = write_text(folder / "sites.csv",
                                     "# air_weight = 0.25\r\n"
                                     "# a note without a value\r\n"
                                     "#step=12\r\n"
                                     " x , y,weight\r\n"
                                     "0.5, 0.25 ,-0\r\n"
                                     "1e-3,+2,3\r\n"
                                     "\r\n"
                                     "\n");
    const otfluid::CsvTable table = otfluid::read_csv(file);
    CHECK(table.source == file);
    CHECK(table.columns == std::vector<std::string>{"x", "y", "weight"});
    REQUIRE(table.rows.size() == 2);
    CHECK(table.rows[0] == std::vector<double>{0.5, 0.25, 0.0});
    CHECK(std::signbit(table.rows[0][2]));
    CHECK(table.rows[1] == std::vector<double>{0.001, 2.0, 3.0});
    CHECK(table.line_numbers == std::vector<int>{5, 6});
    CHECK(table.comments.size() == 2);
    CHECK(table.comments.at("air_weight") == "0.25");
    CHECK(table.comments.at("step") == "12");
    CHECK(table.column_index("y") == 1);
    CHECK(table.column_index("z") == -1);
    CHECK(table.column("weight") == std::vector<double>{0.0, 3.0});
    CHECK_THROWS_WITH(table.column("z"), Contains("sites.csv") && Contains("\"z\""));
}

TEST_CASE("read_csv ignores a UTF-8 byte-order mark", "[csv]") {
    const fs::path folder = scratch_folder("bom");
    const otfluid::CsvTable table = otfluid::read_csv(write_text(folder / "bom.csv", "\xEF\xBB\xBFx,y\n1,2\n"));
    CHECK(table.columns == std::vector<std::string>{"x", "y"});
    CHECK(table.rows == std::vector<std::vector<double>>{{1.0, 2.0}});
}

TEST_CASE("read_csv reads back what format_double wrote", "[csv]") {
    const fs::path folder = scratch_folder("round_trip");
    std::mt19937_64 random(7);
    std::uniform_real_distribution<double> uniform(-1e3, 1e3);
    std::vector<double> values(50);
    std::string text = "value\n";
    for (double& value : values) {
        value = uniform(random);
        text += otfluid::format_double(value) + "\n";
    }
    const otfluid::CsvTable table = otfluid::read_csv(write_text(folder / "values.csv", text));
    CHECK(table.column("value") == values);
}

TEST_CASE("read_csv errors name the file, the line and the value", "[csv]") {
    const fs::path folder = scratch_folder("errors");
    const std::string head = "# note=1\nx,y,z\n1,2,3\n4,5,6\n";   // data starts on line 3
    const auto error_of = [&](const std::string& bad_line) {
        const fs::path file = write_text(folder / "sites.csv", head + bad_line + "\n7,8,9\n");
        try {
            otfluid::read_csv(file);
        } catch (const otfluid::Error& error) {
            return std::string(error.what());
        }
        return std::string("no error");
    };

    CHECK_THAT(error_of("1,abc,3"), Contains("sites.csv:5: column \"y\": \"abc\" is not a finite number"));
    CHECK_THAT(error_of("1,2,3.5x"), Contains("sites.csv:5: column \"z\": \"3.5x\" is not a finite number"));
    CHECK_THAT(error_of("nan,2,3"), Contains("sites.csv:5: column \"x\": \"nan\" is not a finite number"));
    CHECK_THAT(error_of("1,inf,3"), Contains("sites.csv:5: column \"y\": \"inf\" is not a finite number"));
    CHECK_THAT(error_of("1,2,-infinity"), Contains("\"-infinity\" is not a finite number"));
    CHECK_THAT(error_of("1,2,1e999"), Contains("sites.csv:5: column \"z\": \"1e999\" is not a finite number"));
    CHECK_THAT(error_of("1,2 3,4"), Contains("\"2 3\" is not a finite number"));
    CHECK_THAT(error_of("0x10,2,3"), Contains("\"0x10\" is not a finite number"));
    CHECK_THAT(error_of("1,,3"), Contains("sites.csv:5: column \"y\": empty cell"));
    CHECK_THAT(error_of("1,2"), Contains("sites.csv:5: expected 3 cells, found 2"));
    CHECK_THAT(error_of("1,2,3,4"), Contains("sites.csv:5: expected 3 cells, found 4"));
    CHECK_THAT(error_of(""), Contains("sites.csv:5: blank line inside the data"));

    write_text(folder / "header.csv", "x,,z\n1,2,3\n");
    CHECK_THROWS_WITH(otfluid::read_csv(folder / "header.csv"), Contains("header.csv:1: empty column name"));
    write_text(folder / "twice.csv", "x,y,x\n1,2,3\n");
    CHECK_THROWS_WITH(otfluid::read_csv(folder / "twice.csv"), Contains("twice.csv:1: column \"x\" appears twice"));
    write_text(folder / "empty.csv", "# only=comments\n\n");
    CHECK_THROWS_WITH(otfluid::read_csv(folder / "empty.csv"), Contains("empty.csv: no header line"));
    CHECK_THROWS_WITH(otfluid::read_csv(folder / "missing.csv"), Contains("cannot read") && Contains("missing.csv"));
}

TEST_CASE("write_file_atomically replaces the content and leaves no temporary file", "[csv]") {
    const fs::path folder = scratch_folder("atomic");
    const fs::path file = folder / "state.csv";
    otfluid::write_file_atomically(file, "first\n");
    CHECK(read_text(file) == "first\n");
    otfluid::write_file_atomically(file, std::string("second\0with a nul\n", 18));
    CHECK(read_text(file) == std::string("second\0with a nul\n", 18));
    CHECK(listing(folder) == std::vector<fs::path>{"state.csv"});

    const fs::path temporary = otfluid::temporary_path_for(file);
    CHECK(temporary.parent_path() == folder);
    CHECK(temporary.filename().string().starts_with(".state.csv.tmp-"));
}

TEST_CASE("write_file_atomically names the file it could not write", "[csv]") {
    const fs::path folder = scratch_folder("atomic_failure");
    const fs::path file = folder / "no such folder" / "state.csv";
    CHECK_THROWS_WITH(otfluid::write_file_atomically(file, "x"), Contains("state.csv"));
    CHECK(listing(folder).empty());

    // A folder where the file should go: the rename fails and the temporary is removed.
    fs::create_directories(folder / "taken" / "inside");
    CHECK_THROWS_WITH(otfluid::write_file_atomically(folder / "taken", "x"), Contains("taken"));
    CHECK(listing(folder) == std::vector<fs::path>{"taken"});
}
