// Numbers and strings as text (format.hpp): format_double round-trips bit for bit and refuses non-finite
// values; messages spell them; rounded values and counts read as a person would write them.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <system_error>

#include <catch2/catch.hpp>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace {

double parse(const std::string& text) {
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    REQUIRE(error == std::errc{});
    REQUIRE(end == text.data() + text.size());
    return value;
}

}  // namespace

TEST_CASE("format_double round-trips random doubles bit for bit", "[format]") {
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

TEST_CASE("format_double writes short forms and rejects non-finite values", "[format]") {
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

TEST_CASE("number_text spells non-finite values, rounded_text rounds computed ones", "[format]") {
    const double inf = std::numeric_limits<double>::infinity();
    CHECK(otfluid::number_text(-1e-12) == "-1e-12");   // std::to_string gave "-0.000000"
    CHECK(otfluid::number_text(std::nan("")) == "nan");
    CHECK(otfluid::number_text(inf) == "inf");
    CHECK(otfluid::number_text(-inf) == "-inf");
    CHECK(otfluid::rounded_text(0.00012345) == "0.000123");
    CHECK(otfluid::rounded_text(2.4937e-10) == "2.49e-10");
    CHECK(otfluid::rounded_text(3.0) == "3");
    CHECK(otfluid::rounded_text(0.17500000000000002, 15) == "0.175");
    CHECK(otfluid::rounded_text(-inf) == "-inf");
    CHECK(otfluid::rounded(70 * 0.0025, 15) == 0.175);
    // Rounding to 17 digits or more changes nothing.
    CHECK(otfluid::rounded(0.1 + 0.2, 17) == 0.1 + 0.2);
}

TEST_CASE("count_text: singular for one, plural otherwise", "[format]") {
    CHECK(otfluid::count_text(1, "evaluation") == "1 evaluation");
    CHECK(otfluid::count_text(0, "evaluation") == "0 evaluations");
    CHECK(otfluid::count_text(7, "step") == "7 steps");
}

TEST_CASE("quoted_string escapes what TOML and JSON need escaped", "[format]") {
    CHECK(otfluid::quoted_string("plain") == "\"plain\"");
    CHECK(otfluid::quoted_string("a\"b\\c") == "\"a\\\"b\\\\c\"");
    CHECK(otfluid::quoted_string("line\nnext\ttab\r") == "\"line\\nnext\\ttab\\r\"");
    CHECK(otfluid::quoted_string(std::string("\x01\x7f", 2)) == "\"\\u0001\\u007f\"");
    CHECK(otfluid::quoted_string("é") == "\"é\"");
}
