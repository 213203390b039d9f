// Scene files: reading TOML into a SceneDef with every error named by file, line and dotted key,
// `--set dotted.key=value` overrides, writing a resolved scene back (by hand, numbers in shortest
// round-trip form), and the built-in presets compiled in from scenes/*.toml. Both directions walk the
// schema of scene_schema.hpp; the keys are listed in docs/scenes.md.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <concepts>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/scene.hpp"
#include "scene_internal.hpp"
#include "scene_schema.hpp"

static_assert(TOML_EXCEPTIONS, "scene_toml.cpp reports toml++ parse errors from its exceptions");

namespace otfluid::detail {
extern const std::pair<std::string_view, std::string_view> preset_table[];
extern const int preset_count;

// Text the user gave, shortened for a message: a key of 10⁵ parts is not worth printing whole.
std::string elided(std::string_view text) {
    constexpr std::size_t keep = 100;
    if (text.size() <= keep + 20) return std::string(text);
    return std::string(text.substr(0, keep)) + "… (" + std::to_string(text.size()) + " characters)";
}
}  // namespace otfluid::detail

namespace otfluid {

namespace {

constexpr std::string_view default_preset = "drop";

std::string trim(std::string_view text) {
    const auto first = text.find_first_not_of(" \t");
    if (first == std::string_view::npos) return {};
    const auto last = text.find_last_not_of(" \t");
    return std::string(text.substr(first, last - first + 1));
}

using detail::dotted;
using detail::elided;


// The deepest nesting of tables, arrays and dotted-key parts in TOML text, and the line where it is
// reached, without parsing it: toml++ recurses once per level while building (and destroying) the tree, so a
// dotted key of 10⁵ parts overflows the stack before it can report anything. A scanner of the lexical
// structure only (strings, comments, keys, brackets); whatever it sees as malformed, toml++ reports next.
struct Nesting {
    int depth = 0;
    int line = 1;
};

Nesting deepest_nesting(std::string_view text) {
    Nesting deepest;
    int line = 1;
    const auto reach = [&](int depth) {
        if (depth > deepest.depth) deepest = {depth, line};
    };
    // The open inline tables and arrays, each with the depth of the node it is.
    struct Open {
        char kind;
        int depth;
    };
    std::vector<Open> open;
    int table_depth = 0;                 // of the last [table] or [[array]] header
    enum class Expect { key, value, other } expect = Expect::key;
    int value_depth = 0;                 // the depth of the value about to start
    std::size_t i = 0;
    const std::size_t n = text.size();
    // Skips a string starting at i (basic, literal, or either multi-line form), counting its lines.
    const auto skip_string = [&]() {
        const char quote = text[i];
        const bool multi = text.substr(i, 3) == std::string(3, quote);
        i += multi ? 3 : 1;
        while (i < n) {
            const char c = text[i];
            if (c == '\n') {
                ++line;
                if (!multi) return;   // unterminated: toml++ says so
            }
            if (c == '\\' && quote == '"') {
                i += 2;
                continue;
            }
            if (c == quote && (!multi || text.substr(i, 3) == std::string(3, quote))) {
                i += multi ? 3 : 1;
                return;
            }
            ++i;
        }
    };
    const auto skip_comment = [&]() {
        while (i < n && text[i] != '\n') ++i;
    };
    // A key (bare or quoted parts joined by dots) from i up to the character `end`: its number of parts.
    const auto key_parts = [&](char end) {
        int parts = 1;
        while (i < n && text[i] != end && text[i] != '\n') {
            if (text[i] == '"' || text[i] == '\'') {
                skip_string();
                continue;
            }
            if (text[i] == '#') break;
            if (text[i] == '.') ++parts;
            ++i;
        }
        return parts;
    };
    while (i < n) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
            ++i;
            if (open.empty()) expect = Expect::key;
            continue;
        }
        if (c == ' ' || c == '\t' || c == '\r') {
            ++i;
            continue;
        }
        if (c == '#') {
            skip_comment();
            continue;
        }
        if (expect == Expect::key && open.empty() && c == '[') {
            const bool array = text.substr(i, 2) == "[[";
            i += array ? 2 : 1;
            table_depth = key_parts(']') + (array ? 1 : 0);
            reach(table_depth);
            while (i < n && text[i] == ']') ++i;
            expect = Expect::other;
            continue;
        }
        if (expect == Expect::key) {
            const int base = open.empty() ? table_depth : open.back().depth;
            value_depth = base + key_parts('=');
            reach(value_depth);
            if (i < n && text[i] == '=') ++i;
            expect = Expect::value;
            continue;
        }
        if (c == '"' || c == '\'') {
            skip_string();
            expect = Expect::other;
            continue;
        }
        if (c == '{' || c == '[') {
            const int depth = expect == Expect::value ? value_depth : (open.empty() ? table_depth : open.back().depth) + 1;
            open.push_back({c, depth});
            ++i;
            if (c == '{') {
                expect = Expect::key;
            } else {
                expect = Expect::value;
                value_depth = depth + 1;
                reach(value_depth);
            }
            continue;
        }
        if (c == '}' || c == ']') {
            if (!open.empty()) open.pop_back();
            ++i;
            expect = Expect::other;
            continue;
        }
        if (c == ',') {
            ++i;
            if (!open.empty() && open.back().kind == '{') {
                expect = Expect::key;
            } else if (!open.empty()) {
                expect = Expect::value;
                value_depth = open.back().depth + 1;
            }
            continue;
        }
        ++i;   // part of a number, a boolean, a date, or something toml++ will refuse
    }
    return deepest;
}

// Refuses text nested deeper than SceneLimits::max_nesting, naming the line (before toml++ sees it).
void check_nesting(std::string_view text, const std::string& source, bool name_line) {
    const Nesting nesting = deepest_nesting(text);
    if (nesting.depth > SceneLimits::max_nesting)
        throw Error(source + (name_line ? ":" + std::to_string(nesting.line) : "") + ": tables, arrays and key parts nested " +
                    std::to_string(nesting.depth) + " deep; a scene may nest at most " +
                    std::to_string(SceneLimits::max_nesting) + " deep (its own keys need 6)");
}

// One `--set dotted.key=value`.
struct Override {
    std::string text;
    std::string key;
    std::vector<std::string> path;
    std::string value;
};

Override split_override(const std::string& text) {
    Override o;
    o.text = elided(text);
    const auto equals = text.find('=');
    if (equals == std::string::npos) throw Error("--set " + o.text + ": expected dotted.key=value");
    o.key = trim(std::string_view(text).substr(0, equals));
    o.value = trim(std::string_view(text).substr(equals + 1));
    std::size_t start = 0;
    for (;;) {
        const auto dot = o.key.find('.', start);
        o.path.push_back(o.key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
        if (o.path.back().empty()) throw Error("--set " + o.text + ": expected dotted.key=value, with no empty key");
        if (static_cast<int>(o.path.size()) > SceneLimits::max_nesting)
            throw Error("--set " + o.text + ": a key of more than " + std::to_string(SceneLimits::max_nesting) +
                        " parts (a scene's keys have at most 5)");
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    if (o.value.empty()) throw Error("--set " + o.text + ": no value after '='");
    check_nesting("v = " + o.value, "--set " + o.text, false);
    return o;
}

bool is_bare_word(std::string_view value) {
    return !value.empty() && std::all_of(value.begin(), value.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
               c == '.' || c == '/';
    });
}

std::string_view type_name(const toml::node& node) {
    switch (node.type()) {
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a float";
        case toml::node_type::boolean: return "a boolean";
        case toml::node_type::array: return "an array";
        case toml::node_type::table: return "a table";
        case toml::node_type::date:
        case toml::node_type::time:
        case toml::node_type::date_time: return "a date or time";
        case toml::node_type::none: break;
    }
    return "nothing";
}

std::string value_text(const toml::node& node) {
    if (const auto* v = node.as_string()) return elided(quoted_string(v->get()));
    if (const auto* v = node.as_floating_point()) return detail::format_number(v->get());
    if (const auto* v = node.as_integer()) return std::to_string(v->get());
    if (const auto* v = node.as_boolean()) return v->get() ? "true" : "false";
    if (node.is_table()) return "{…}";
    std::ostringstream out;
    node.visit([&](const auto& concrete) { out << concrete; });
    return elided(out.str());
}

// Puts an override's value into the parsed file at its dotted path, creating tables on the way;
// "fluid.0.density" indexes the array of [[fluid]] tables (an override cannot add entries).
void apply_override(toml::table& root, const Override& o) {
    toml::table parsed;
    try {
        parsed = toml::parse("v = " + o.value, "--set " + o.text);
    } catch (const toml::parse_error& e) {
        // A bare word is taken as a string, so `solver.method=lbfgs` and `fluid.0.file=in/start.csv` need no
        // shell-quoted quotes.
        if (!is_bare_word(o.value))
            throw Error("--set " + o.text + ": " + o.value + " is not a TOML value: " + std::string(e.description()));
        parsed.insert_or_assign("v", o.value);
    }
    toml::node& value = *parsed.get("v");
    toml::node* current = &root;
    std::string at;
    for (std::size_t i = 0; i < o.path.size(); ++i) {
        const std::string& segment = o.path[i];
        const bool last = i + 1 == o.path.size();
        if (toml::table* table = current->as_table()) {
            if (last) {
                table->insert_or_assign(segment, std::move(value));
                return;
            }
            toml::node* next = table->get(segment);
            if (next == nullptr) next = &table->insert(segment, toml::table{}).first->second;
            current = next;
        } else if (toml::array* array = current->as_array()) {
            std::size_t index = 0;
            const bool digits = std::all_of(segment.begin(), segment.end(), [](char c) { return c >= '0' && c <= '9'; });
            if (digits && segment.size() < 10) index = std::stoul(segment);
            if (!digits || segment.size() >= 10 || index >= array->size())
                throw Error("--set " + o.text + ": " + at + " has " + std::to_string(array->size()) + " entries, " +
                            segment + " is not the index of one (an override cannot add entries)");
            if (last) {
                array->replace(array->cbegin() + static_cast<std::ptrdiff_t>(index), std::move(value));
                return;
            }
            current = array->get(index);
        } else {
            throw Error("--set " + o.text + ": " + at + " is " + std::string(type_name(*current)) + ", not a table");
        }
        at = dotted(at, segment);
    }
}

// Reads the parsed tables into a SceneDef, remembering where each key was for the checks that follow.
class Reader {
public:
    Reader(std::string source, const std::vector<Override>& overrides, std::filesystem::path folder)
        : source_(std::move(source)), overrides_(overrides), folder_(std::move(folder)) {}

    SceneDef read(const toml::table& root) {
        SceneDef scene;
        std::vector<std::string> top{"name", "fluid", "obstacle", "probe"};
        detail::visit_tables(scene, [&](std::string_view name, const auto&) { top.emplace_back(name); });
        keys(root, "", top);
        read_value(root, "", "name", scene.name);
        detail::visit_tables(scene, [&](std::string_view name, auto& def) {
            if (const toml::table* t = table(root, "", name)) read_fields(*t, name, def);
        });
        const toml::node* fluids = root.get("fluid");
        if (fluids == nullptr) throw Error(source_ + ": no [[fluid]]: a scene needs at least one fluid");
        const toml::array* list = fluids->as_array();
        if (list == nullptr) fail("fluid", *fluids, "expected an array of [[fluid]] tables");
        for (std::size_t f = 0; f < list->size(); ++f)
            scene.fluids.push_back(read_fluid(*list->get(f), "fluid." + std::to_string(f)));
        read_obstacles(root, scene);
        read_probes(root, scene);
        return scene;
    }

    // The [solver] table alone (parse_solver): no other table, and no fluid.
    SolverDef read_solver(const toml::table& root) {
        SolverDef solver;
        keys(root, "", {"solver"});
        if (const toml::table* t = table(root, "", "solver")) read_fields(*t, "solver", solver);
        return solver;
    }

    // The location of a key for the checks after reading: the key's own line, else its table's.
    std::string locate(std::string_view key) const {
        if (const Override* o = override_of(key)) return "--set " + o->text;
        std::string at(key);
        for (;;) {
            if (const auto found = locations_.find(at); found != locations_.end()) return found->second;
            const auto dot = at.rfind('.');
            if (dot == std::string::npos) return source_;
            at.resize(dot);
        }
    }

private:
    // An override that set this key, one of its tables or something inside it.
    const Override* override_of(std::string_view key) const {
        for (auto o = overrides_.rbegin(); o != overrides_.rend(); ++o) {
            const std::string_view k = o->key;
            const auto covers = [](std::string_view outer, std::string_view inner) {
                return inner.size() > outer.size() && inner.substr(0, outer.size()) == outer &&
                       inner[outer.size()] == '.';
            };
            if (k == key || covers(k, key) || covers(key, k)) return &*o;
        }
        return nullptr;
    }

    std::string where(std::string_view key, const toml::source_region& region) const {
        if (const Override* o = override_of(key)) return "--set " + o->text;
        if (region.begin.line == 0) return source_;
        return source_ + ":" + std::to_string(region.begin.line);
    }

    [[noreturn]] void fail(std::string_view key, const toml::node& node, std::string_view message) const {
        throw Error(where(key, node.source()) + ": " + std::string(key) + " = " + value_text(node) + ": " +
                    std::string(message));
    }

    void keys(const toml::table& table, std::string_view prefix, const std::vector<std::string>& allowed) {
        locations_[std::string(prefix)] = where(prefix, table.source());
        for (auto&& [key, node] : table) {
            if (std::find(allowed.begin(), allowed.end(), key.str()) != allowed.end()) continue;
            std::string list;
            for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
            const std::string full_key = dotted(prefix, key.str());
            const toml::source_region& region = key.source().begin.line > 0 ? key.source() : node.source();
            throw Error(where(full_key, region) + ": unknown key " + elided(full_key) + " (" +
                        (prefix.empty() ? std::string("top-level") : "[" + std::string(prefix) + "]") +
                        " keys: " + list + ")");
        }
    }

    const toml::node* lookup(const toml::table& table, std::string_view prefix, std::string_view key) {
        const toml::node* node = table.get(key);
        if (node != nullptr) locations_[dotted(prefix, key)] = where(dotted(prefix, key), node->source());
        return node;
    }

    const toml::table* table(const toml::table& parent, std::string_view prefix, std::string_view key) {
        const toml::node* node = lookup(parent, prefix, key);
        if (node == nullptr) return nullptr;
        if (!node->is_table()) fail(dotted(prefix, key), *node, "expected a table");
        return node->as_table();
    }

    const toml::node& required(const toml::table& table, std::string_view prefix, std::string_view key) {
        const toml::node* node = lookup(table, prefix, key);
        if (node == nullptr)
            throw Error(where(prefix, table.source()) + ": " + std::string(prefix) + ": missing key " +
                        std::string(key));
        return *node;
    }

    double number(std::string_view key, const toml::node& node) const {
        if (const auto* v = node.as_floating_point()) return v->get();
        if (const auto* v = node.as_integer()) return static_cast<double>(v->get());
        fail(key, node, "expected a number, got " + std::string(type_name(node)));
    }

    std::int64_t integer(std::string_view key, const toml::node& node, std::int64_t lo, std::int64_t hi) const {
        const auto* v = node.as_integer();
        if (v == nullptr) fail(key, node, "expected an integer, got " + std::string(type_name(node)));
        if (v->get() < lo || v->get() > hi)
            fail(key, node, "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return v->get();
    }

    Vec2 vec(std::string_view key, const toml::node& node) const {
        const toml::array* a = node.as_array();
        if (a == nullptr || a->size() != 2) fail(key, node, "expected an array of two numbers [x, y]");
        return {number(key, *a->get(0)), number(key, *a->get(1))};
    }

    // Every key of one table, by the schema: unknown keys are errors, the others are read by type.
    template <class Def>
    void read_fields(const toml::table& t, std::string_view prefix, Def& def) {
        keys(t, prefix, detail::key_names(def));
        detail::visit_fields(def, [&](std::string_view key, auto& field, const auto&) { read_value(t, prefix, key, field); });
    }

    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, double& out) {
        if (const toml::node* node = lookup(t, prefix, key)) out = number(dotted(prefix, key), *node);
    }
    // Integers are range-checked against the field's type here, before any check of their meaning.
    template <std::integral Integer>
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, Integer& out) {
        if (const toml::node* node = lookup(t, prefix, key)) {
            constexpr std::int64_t lo = std::is_signed_v<Integer> ? std::numeric_limits<Integer>::min() : 0;
            constexpr std::int64_t hi =
                std::numeric_limits<Integer>::max() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                    ? std::numeric_limits<std::int64_t>::max()
                    : static_cast<std::int64_t>(std::numeric_limits<Integer>::max());
            out = static_cast<Integer>(integer(dotted(prefix, key), *node, lo, hi));
        }
    }
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, bool& out) {
        if (const toml::node* node = lookup(t, prefix, key)) {
            const auto* v = node->as_boolean();
            if (v == nullptr) fail(dotted(prefix, key), *node, "expected true or false, got " + std::string(type_name(*node)));
            out = v->get();
        }
    }
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, std::string& out) {
        if (const toml::node* node = lookup(t, prefix, key)) out = string(dotted(prefix, key), *node);
    }
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, Vec2& out) {
        if (const toml::node* node = lookup(t, prefix, key)) out = vec(dotted(prefix, key), *node);
    }
    // An array of points, each [x, y] (a polygon's vertices).
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, std::vector<Vec2>& out) {
        const toml::node* node = lookup(t, prefix, key);
        if (node == nullptr) return;
        const std::string full = dotted(prefix, key);
        const toml::array* a = node->as_array();
        if (a == nullptr) fail(full, *node, "expected an array of points [[x, y], [x, y], …]");
        out.clear();
        for (std::size_t k = 0; k < a->size(); ++k) out.push_back(vec(full, *a->get(k)));
    }
    // Two components, each a number (kept as its shortest text) or an expression string.
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, VelocityDef& out) {
        if (const toml::node* node = lookup(t, prefix, key))
            std::tie(out.x, out.y) =
                components(dotted(prefix, key), *node, "an expression string (\"-100 * x\")").texts;
    }
    // simulation.gravity: two numbers, or components of which at least one is an expression string in t.
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, detail::GravityField& out) {
        const toml::node* node = lookup(t, prefix, key);
        if (node == nullptr) return;
        const Components read =
            components(dotted(prefix, key), *node, "an expression string in t (\"0.5 * sin(4 * t)\")");
        out.expressions = {};
        if (read.numbers) out.value = vec(dotted(prefix, key), *node);
        else std::tie(out.expressions.x, out.expressions.y) = read.texts;   // the vector: their value at t = 0
    }
    struct Components {
        std::pair<std::string, std::string> texts;   // numbers as their shortest text
        bool numbers = true;                          // both were numbers
    };
    Components components(const std::string& full, const toml::node& node, std::string_view expression) const {
        const toml::array* a = node.as_array();
        if (a == nullptr || a->size() != 2)
            fail(full, node, "expected [x, y], each a number or " + std::string(expression));
        Components read;
        std::string* texts[] = {&read.texts.first, &read.texts.second};
        for (std::size_t c = 0; c < 2; ++c) {
            const toml::node& item = *a->get(c);
            if (item.is_string()) {
                *texts[c] = item.as_string()->get();
                read.numbers = false;
            } else if (item.is_number()) {
                const double value = number(full, item);
                if (!std::isfinite(value)) fail(full, node, "must be finite");
                *texts[c] = detail::format_number(value);
            } else {
                fail(full, node, "expected [x, y], each a number or " + std::string(expression) + ", got " +
                                     std::string(type_name(item)));
            }
        }
        return read;
    }
    // A name from an enum's fixed list (otfluid/names.hpp), which the error names when it is not one.
    template <NamedEnum Enum>
    void read_value(const toml::table& t, std::string_view prefix, std::string_view key, Enum& out) {
        const toml::node* node = lookup(t, prefix, key);
        if (node == nullptr) return;
        const std::string name = string(dotted(prefix, key), *node);
        try {
            out = parse_name<Enum>(name);
        } catch (const Error&) {
            fail(dotted(prefix, key), *node, "must be " + names_text<Enum>());
        }
    }

    std::string string(std::string_view key, const toml::node& node) const {
        const auto* v = node.as_string();
        if (v == nullptr) fail(key, node, "expected a string, got " + std::string(type_name(node)));
        return v->get();
    }

    FluidDef read_fluid(const toml::node& node, const std::string& key) {
        const toml::table* t = node.as_table();
        if (t == nullptr) fail(key, node, "expected a table ([[fluid]])");
        locations_[key] = where(key, t->source());
        FluidDef fluid;
        std::vector<std::string> allowed = detail::key_names(fluid);
        allowed.emplace_back("region");
        keys(*t, key, allowed);
        detail::visit_fields(fluid, [&](std::string_view name, auto& field, const auto&) { read_value(*t, key, name, field); });
        // A relative path is relative to the scene file's folder (to the working directory when it came
        // from an override); kept absolute, so the resolved scene.toml reads the same file from anywhere.
        if (!fluid.file.empty() && std::filesystem::path(fluid.file).is_relative()) {
            const std::filesystem::path base =
                override_of(dotted(key, "file")) != nullptr ? std::filesystem::current_path() : folder_;
            fluid.file = (base / fluid.file).lexically_normal().string();
        }
        const toml::node& region = required(*t, key, "region");
        const toml::array* shapes = region.as_array();
        if (shapes == nullptr) fail(dotted(key, "region"), region, "expected an array of shapes");
        for (std::size_t s = 0; s < shapes->size(); ++s)
            fluid.region.push_back(read_shape(*shapes->get(s), dotted(key, "region." + std::to_string(s))));
        return fluid;
    }

    Shape read_shape(const toml::node& node, const std::string& key) {
        const toml::table* t = node.as_table();
        if (t == nullptr) fail(key, node, "expected a shape table { shape = \"disk\" | \"rectangle\" | \"polygon\", … }");
        locations_[key] = where(key, t->source());
        const toml::node& kind = required(*t, key, "shape");
        Shape shape;
        try {
            shape.kind = parse_name<Shape::Kind>(string(dotted(key, "shape"), kind));
        } catch (const Error&) {
            fail(dotted(key, "shape"), kind, "must be " + names_text<Shape::Kind>());
        }
        std::vector<std::string> allowed = detail::key_names(shape);
        allowed.emplace_back("shape");
        keys(*t, key, allowed);
        // Every key of a shape is required: there is no default disk.
        detail::visit_fields(shape, [&](std::string_view name, auto& field, const auto&) {
            required(*t, key, name);
            read_value(*t, key, name, field);
        });
        return shape;
    }

    // [[obstacle]]: each table one shape, with a fluid region's keys.
    void read_obstacles(const toml::table& root, SceneDef& scene) {
        const toml::node* node = lookup(root, "", "obstacle");
        if (node == nullptr) return;
        const toml::array* list = node->as_array();
        if (list == nullptr) fail("obstacle", *node, "expected an array of [[obstacle]] tables");
        for (std::size_t k = 0; k < list->size(); ++k)
            scene.obstacles.push_back(read_shape(*list->get(k), "obstacle." + std::to_string(k)));
    }

    // [[probe]]: `kind` first, then the keys of that kind (all required but the front's direction).
    void read_probes(const toml::table& root, SceneDef& scene) {
        const toml::node* node = lookup(root, "", "probe");
        if (node == nullptr) return;
        const toml::array* list = node->as_array();
        if (list == nullptr) fail("probe", *node, "expected an array of [[probe]] tables");
        for (std::size_t k = 0; k < list->size(); ++k) {
            const std::string key = "probe." + std::to_string(k);
            const toml::table* t = list->get(k)->as_table();
            if (t == nullptr) fail(key, *list->get(k), "expected a table ([[probe]])");
            locations_[key] = where(key, t->source());
            ProbeDef probe;
            read_value(*t, key, "kind", probe.kind);
            required(*t, key, "kind");
            std::vector<std::string> allowed = detail::key_names(probe);
            allowed.emplace_back("kind");
            keys(*t, key, allowed);
            detail::visit_fields(probe, [&](std::string_view name, auto& field, const auto&) {
                if (name != "direction") required(*t, key, name);
                read_value(*t, key, name, field);
            });
            scene.probes.push_back(probe);
        }
    }

    std::string source_;
    const std::vector<Override>& overrides_;
    std::filesystem::path folder_;
    std::map<std::string, std::string, std::less<>> locations_;
};

}  // namespace

namespace {

SceneDef parse_scene_in(std::string_view toml_text, std::string_view source_name, std::span<const std::string> overrides,
                        const std::filesystem::path& folder) {
    const std::string source(source_name);
    check_nesting(toml_text, source, true);
    toml::table root;
    try {
        root = toml::parse(toml_text, source);
    } catch (const toml::parse_error& e) {
        throw Error(source + ":" + std::to_string(e.source().begin.line) + ":" +
                    std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
    }
    // Where each key that another key can stand for was given: 0 nowhere, 1 in the file, 2 by an override
    // (detail::resolve_timed_count, detail::resolve_epsilon).
    std::map<std::string, int, std::less<>> given;
    const auto note = [&](std::string_view key) { given[std::string(key)] = root.at_path(key).is_value() ? 1 : 0; };
    const SceneDef defaults;
    detail::visit_timed_counts(defaults, [&](std::string_view count_key, const auto&, std::string_view seconds_key,
                                             double) {
        note(count_key);
        note(seconds_key);
    });
    note("simulation.epsilon");
    note("simulation.softness");
    std::vector<Override> parsed_overrides;
    for (const std::string& text : overrides) {
        parsed_overrides.push_back(split_override(text));
        apply_override(root, parsed_overrides.back());
        if (const auto found = given.find(parsed_overrides.back().key); found != given.end()) found->second = 2;
    }
    Reader reader(source, parsed_overrides, folder);
    SceneDef scene = reader.read(root);
    const detail::KeyLocator where = [&](std::string_view key) { return reader.locate(key); };
    detail::resolve_gravity(scene, where);
    detail::visit_timed_counts(scene, [&](std::string_view count_key, auto& count, std::string_view seconds_key,
                                          double& seconds) {
        using Count = std::remove_reference_t<decltype(count)>;
        count = static_cast<Count>(detail::resolve_timed_count(
            count, seconds, scene.simulation.dt, given.find(count_key)->second, given.find(seconds_key)->second,
            count_key, seconds_key, std::numeric_limits<Count>::max(), where));
    });
    (void)detail::round_particle_counts(scene, where);
    detail::resolve_epsilon(scene, given.find("simulation.epsilon")->second, given.find("simulation.softness")->second,
                            where);
    detail::check_stiffness(scene, where);
    detail::check_layouts(scene, where);
    return scene;
}

}  // namespace

SceneDef parse_scene(std::string_view toml_text, std::string_view source_name, std::span<const std::string> overrides) {
    return parse_scene_in(toml_text, source_name, overrides, std::filesystem::current_path());
}

SolverDef parse_solver(std::span<const std::string> overrides) {
    toml::table root;
    std::vector<Override> parsed_overrides;
    for (const std::string& text : overrides) {
        parsed_overrides.push_back(split_override(text));
        apply_override(root, parsed_overrides.back());
    }
    Reader reader("solver options", parsed_overrides, std::filesystem::current_path());
    const SolverDef solver = reader.read_solver(root);
    detail::validate_fields("solver", solver, [&](std::string_view key) { return reader.locate(key); });
    return solver;
}

SceneDef load_scene(const std::filesystem::path& file, std::span<const std::string> overrides) {
    return parse_scene_in(read_text_file(file, "scene file", max_scene_file_bytes), file.string(), overrides,
                          std::filesystem::absolute(file).parent_path());
}

std::vector<std::string> preset_names() {
    std::vector<std::string> names;
    for (int i = 0; i < detail::preset_count; ++i)
        if (detail::preset_table[i].first == default_preset) names.emplace_back(default_preset);
    for (int i = 0; i < detail::preset_count; ++i)
        if (detail::preset_table[i].first != default_preset) names.emplace_back(detail::preset_table[i].first);
    return names;
}

std::string_view preset_text(std::string_view name) {
    for (int i = 0; i < detail::preset_count; ++i)
        if (detail::preset_table[i].first == name) return detail::preset_table[i].second;
    std::string known;
    for (const std::string& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
    throw Error("unknown preset \"" + std::string(name) + "\" (presets: " + known + ")");
}

std::string preset_description(std::string_view name) {
    const std::string_view text = preset_text(name);
    std::string description;
    std::size_t begin = 0;
    while (begin < text.size()) {
        const std::size_t end = std::min(text.find('\n', begin), text.size());
        const std::string line = trim(text.substr(begin, end - begin));
        begin = end + 1;
        if (line.empty() || line.front() != '#') break;
        const std::size_t start = line.find_first_not_of('#');
        const std::string words = start == std::string::npos ? "" : trim(std::string_view(line).substr(start));
        if (words.empty()) continue;
        if (!description.empty()) description += ' ';
        description += words;
    }
    return description;
}

SceneDef preset_scene(std::string_view name, std::span<const std::string> overrides) {
    return parse_scene(preset_text(name), std::string(name) + ".toml", overrides);
}

std::string to_toml(const SceneDef& scene) {
    using detail::toml_value;
    std::string out;
    const auto line = [&](std::string_view key, const std::string& value) {
        out += std::string(key) + " = " + value + "\n";
    };
    const auto fields = [&](const auto& def) {
        detail::visit_fields(def, [&](std::string_view key, const auto& value, const auto&) { line(key, toml_value(value)); });
    };
    out += "# The resolved scene, every key written (docs/scenes.md).\n";
    line("name", toml_value(scene.name));
    detail::visit_tables(scene, [&](std::string_view name, const auto& def) {
        out += "\n[" + std::string(name) + "]\n";
        fields(def);
    });
    for (const FluidDef& fluid : scene.fluids) {
        out += "\n[[fluid]]\n";
        fields(fluid);
        out += "region = [\n";
        for (const Shape& shape : fluid.region) {
            out += "  { shape = " + toml_value(shape.kind);
            detail::visit_fields(shape, [&](std::string_view key, const auto& value, const auto&) {
                out += ", " + std::string(key) + " = " + toml_value(value);
            });
            out += " },\n";
        }
        out += "]\n";
    }
    for (const Shape& shape : scene.obstacles) {
        out += "\n[[obstacle]]\n";
        line("shape", toml_value(shape.kind));
        fields(shape);
    }
    for (const ProbeDef& probe : scene.probes) {
        out += "\n[[probe]]\n";
        line("kind", toml_value(probe.kind));
        fields(probe);
    }
    return out;
}

}  // namespace otfluid
