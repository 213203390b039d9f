// The CSV reader (csv.hpp): numbers read back bit for bit, malformed files are rejected with the file, line
// and value in the message.
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using namespace otfluid::test;

TEST_CASE("read_csv reads the header, the rows, the comments and the line numbers", "[csv]") {
    const fs::path folder = scratch_folder("csv", "good");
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
    const fs::path folder = scratch_folder("csv", "bom");
    const otfluid::CsvTable table = otfluid::read_csv(write_text(folder / "bom.csv", "\xEF\xBB\xBFx,y\n1,2\n"));
    CHECK(table.columns == std::vector<std::string>{"x", "y"});
    CHECK(table.rows == std::vector<std::vector<double>>{{1.0, 2.0}});
}

TEST_CASE("read_csv reads back what format_double wrote", "[csv]") {
    const fs::path folder = scratch_folder("csv", "round_trip");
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
    const fs::path folder = scratch_folder("csv", "errors");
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


TEST_CASE("parse_csv reads text in memory as read_csv reads the file", "[csv]") {
    const fs::path folder = scratch_folder("csv", "memory");
    const std::string text = "# k=v\nx,y\n0.5,0.25\n1e-3,+2\n";
    const otfluid::CsvTable from_file = otfluid::read_csv(write_text(folder / "t.csv", text));
    const otfluid::CsvTable from_text = otfluid::parse_csv(text, "in memory");
    CHECK(from_text.columns == from_file.columns);
    CHECK(from_text.rows == from_file.rows);
    CHECK(from_text.comments == from_file.comments);
    CHECK(from_text.line_numbers == from_file.line_numbers);
    CHECK(from_text.source == "in memory");
    CHECK_THROWS_WITH(otfluid::parse_csv("x,y\n1,nan\n", "in memory"), Contains("in memory:2") && Contains("nan"));
}

TEST_CASE("CsvWriter's text reads back with parse_csv: the same comments, columns and doubles bit for bit", "[csv]") {
    std::mt19937_64 random(7);
    std::uniform_real_distribution<double> exponent(-300.0, 300.0);
    std::vector<std::vector<double>> rows(50);
    for (std::vector<double>& row : rows)
        for (int c = 0; c < 3; ++c) row.push_back((random() % 2 ? -1.0 : 1.0) * std::pow(10.0, exponent(random)));
    rows[0] = {0.1, -0.0, std::numeric_limits<double>::denorm_min()};

    otfluid::CsvWriter csv;
    csv.comment("step", "12").comment("free_surface", "true");
    csv.cells({"index", "x", "y", "weight"}).end_line();
    for (std::size_t r = 0; r < rows.size(); ++r) {
        csv.cell(r);
        for (const double v : rows[r]) csv.cell(v);
        csv.end_line();
    }
    const std::string text = csv.take();
    CHECK(csv.text().empty());
    const otfluid::CsvTable table = otfluid::parse_csv(text, "written.csv");
    CHECK(table.comments.at("step") == "12");
    CHECK(table.comments.at("free_surface") == "true");
    REQUIRE(table.columns == std::vector<std::string>{"index", "x", "y", "weight"});
    REQUIRE(table.rows.size() == rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
        CHECK(table.rows[r][0] == static_cast<double>(r));
        for (std::size_t c = 0; c < 3; ++c) {
            CHECK(table.rows[r][c + 1] == rows[r][c]);
            CHECK(std::signbit(table.rows[r][c + 1]) == std::signbit(rows[r][c]));
        }
    }
}

TEST_CASE("CsvWriter refuses a text cell that would need quoting, and a non-finite number", "[csv]") {
    otfluid::CsvWriter csv;
    for (const char* text : {"a,b", "say \"hi\"", "two\nlines", "cr\r"}) {
        INFO(text);
        CHECK_THROWS_AS(csv.cell(std::string_view(text)), otfluid::Error);
    }
    CHECK_THROWS_AS(csv.cell(std::numeric_limits<double>::quiet_NaN()), otfluid::Error);
    CHECK(csv.cell(std::string_view("newton")).cell(3).end_line().text() == "newton,3\n");
}

TEST_CASE("a CSV error quotes a bounded excerpt of the file, whatever file it is", "[csv]") {
    // A file that is no table, with long lines (a system file given as a particle file, say).
    std::string secret;
    for (int k = 0; k < 40; ++k) secret += "root:x:0:0:secret" + std::to_string(k) + ":/root:/bin/bash";
    const std::string text = secret + "\n" + secret + "\n";
    try {
        (void)otfluid::parse_csv(text, "passwd");
        FAIL("parsed");
    } catch (const otfluid::Error& e) {
        const std::string message = e.what();
        CHECK_THAT(message, Contains("passwd:2:") && Contains("is not a finite number"));
        CHECK(message.size() < 120);
        CHECK(message.find("secret1") == std::string::npos);
    }
    // A short cell is quoted whole, and a cut never splits a UTF-8 character.
    CHECK_THROWS_WITH(otfluid::parse_csv("x\nabc\n", "t.csv"), Contains("\"abc\" is not a finite number"));
    CHECK_THROWS_WITH(otfluid::parse_csv("x\n" + std::string(23, 'a') + "é\n", "t.csv"),
                      Contains("\"" + std::string(23, 'a') + "…\""));
}
