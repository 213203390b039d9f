// The documentation against the code it describes: the README's programs are the compiled examples
// verbatim, docs/scenes.md lists exactly the scene keys of the schema with their defaults, and every public
// header has its test file.
#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "otfluid/scene.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using otfluid::test::read_text;

namespace {

const fs::path source_dir = OTFLUID_SOURCE_DIR;

// The keys of docs/scenes.md's key tables, each with its documented default: a table row `| `key` | … |`
// under a heading that names its table ("### `[simulation]`", "### `[[fluid]]`", "### Shapes", "### Top
// level"), up to the next heading.
std::map<std::string, std::string> documented_keys() {
    std::istringstream in(read_text(source_dir / "docs" / "scenes.md"));
    std::map<std::string, std::string> keys;
    std::string prefix;
    bool in_key_tables = false;
    const std::regex row(R"(^\| `([a-z_]+)` +\| [^|]+\| ([^|]*)\|)");
    for (std::string line; std::getline(in, line);) {
        if (line.starts_with("## ")) in_key_tables = line == "## File format, key by key";
        if (!in_key_tables) continue;
        if (line.starts_with("### ")) {
            const std::string heading = line.substr(4);
            if (heading == "Top level") prefix = "";
            else if (heading == "`[[fluid]]` — one table per fluid (at least one)") prefix = "fluid.N.";
            else if (heading.starts_with("Shapes")) prefix = "fluid.N.region.M.";
            else if (heading.starts_with("`[[obstacle]]`")) prefix = "obstacle.N.";
            else if (heading.starts_with("`[[probe]]`")) prefix = "probe.N.";
            else if (heading.starts_with("`[")) prefix = heading.substr(2, heading.find(']') - 2) + ".";
            else prefix = "?";
            continue;
        }
        std::smatch match;
        if (!std::regex_search(line, match, row)) continue;
        std::string value = match[2].str();
        value.erase(value.find_last_not_of(' ') + 1);
        if (value.size() >= 2 && value.front() == '`' && value.back() == '`') value = value.substr(1, value.size() - 2);
        else value.clear();  // "required", "—": no default
        keys[prefix + match[1].str()] = value;
    }
    return keys;
}

}  // namespace

TEST_CASE("the README's programs are the compiled examples, verbatim", "[docs]") {
    const std::string readme = read_text(source_dir / "README.md");
    for (const char* example : {"first_diagram.cpp", "first_simulation.cpp"}) {
        INFO(example);
        const std::string code = read_text(source_dir / "apps" / "examples" / example);
        REQUIRE_FALSE(code.empty());
        CHECK(readme.find("```cpp\n" + code + "```\n") != std::string::npos);
    }
}

TEST_CASE("docs/scenes.md documents exactly the scene keys, with their defaults", "[docs]") {
    const std::map<std::string, std::string> documented = documented_keys();
    std::set<std::string> schema;
    for (const otfluid::SceneKey& key : otfluid::scene_keys()) {
        INFO(key.key);
        schema.insert(key.key);
        const auto found = documented.find(key.key);
        CHECK(found != documented.end());
        if (found != documented.end()) CHECK(found->second == key.default_value);
    }
    for (const auto& [key, value] : documented) {
        INFO("documented but not in the schema: " << key);
        CHECK(schema.count(key) == 1);
    }
}

TEST_CASE("every public header has a test file named after it", "[docs]") {
    // Umbrella headers and the one-line ones have nothing of their own to test.
    const std::set<std::string> without_tests{"core", "otfluid", "error", "version"};
    for (const char* library : {"core", "io"})
        for (const auto& entry : fs::directory_iterator(source_dir / "libotfluid" / library / "include" / "otfluid")) {
            const std::string stem = entry.path().stem().string();
            if (entry.path().extension() != ".hpp" || without_tests.count(stem)) continue;
            INFO(entry.path());
            CHECK(fs::exists(source_dir / "tests" / ("test_" + stem + ".cpp")));
        }
}
