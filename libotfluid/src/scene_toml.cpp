// Scene files: reading TOML into a SceneDef with every error named by file, line and dotted key,
// `--set dotted.key=value` overrides, writing a resolved scene back (by hand, numbers in shortest
// round-trip form), and the built-in presets compiled in from scenes/*.toml. Keys: docs/scenes.md.
#include <algorithm>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/scene.hpp"
#include "scene_internal.hpp"

static_assert(TOML_EXCEPTIONS, "scene_toml.cpp reports toml++ parse errors from its exceptions");

namespace otfluid::detail {
extern const std::pair<std::string_view, std::string_view> preset_table[];
extern const int preset_count;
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

std::string join(std::string_view prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : std::string(prefix) + "." + std::string(key);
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
    o.text = text;
    const auto equals = text.find('=');
    if (equals == std::string::npos) throw Error("--set " + text + ": expected dotted.key=value");
    o.key = trim(std::string_view(text).substr(0, equals));
    o.value = trim(std::string_view(text).substr(equals + 1));
    std::size_t start = 0;
    for (;;) {
        const auto dot = o.key.find('.', start);
        o.path.push_back(o.key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
        if (o.path.back().empty()) throw Error("--set " + text + ": expected dotted.key=value, with no empty key");
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    if (o.value.empty()) throw Error("--set " + text + ": no value after '='");
    return o;
}

bool is_bare_word(std::string_view value) {
    return !value.empty() && std::all_of(value.begin(), value.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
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
    if (const auto* v = node.as_string()) return quoted_string(v->get());
    if (const auto* v = node.as_floating_point()) return detail::format_number(v->get());
    if (const auto* v = node.as_integer()) return std::to_string(v->get());
    if (const auto* v = node.as_boolean()) return v->get() ? "true" : "false";
    if (node.is_table()) return "{…}";
    std::ostringstream out;
    node.visit([&](const auto& concrete) { out << concrete; });
    return out.str();
}

// Puts an override's value into the parsed file at its dotted path, creating tables on the way;
// "fluid.0.density" indexes the array of [[fluid]] tables (an override cannot add entries).
void apply_override(toml::table& root, const Override& o) {
    toml::table parsed;
    try {
        parsed = toml::parse("v = " + o.value, "--set " + o.text);
    } catch (const toml::parse_error& e) {
        // A bare word is taken as a string, so `solver.method=lbfgs` needs no shell-quoted quotes.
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
        at = join(at, segment);
    }
}

// Reads the parsed tables into a SceneDef, remembering where each key was for the checks that follow.
class Reader {
public:
    Reader(std::string source, const std::vector<Override>& overrides)
        : source_(std::move(source)), overrides_(overrides) {}

    SceneDef read(const toml::table& root) {
        SceneDef scene;
        keys(root, "", {"name", "box", "simulation", "solver", "initial", "output", "fluid"});
        read(root, "", "name", scene.name);
        if (const toml::table* t = table(root, "", "box")) {
            keys(*t, "box", {"min", "max"});
            read(*t, "box", "min", scene.box.min);
            read(*t, "box", "max", scene.box.max);
        }
        if (const toml::table* t = table(root, "", "simulation")) {
            keys(*t, "simulation", {"gravity", "epsilon", "dt", "steps", "restitution", "seed"});
            read(*t, "simulation", "gravity", scene.gravity);
            read(*t, "simulation", "epsilon", scene.epsilon);
            read(*t, "simulation", "dt", scene.dt);
            read(*t, "simulation", "steps", scene.steps);
            read(*t, "simulation", "restitution", scene.restitution);
            read(*t, "simulation", "seed", scene.seed);
        }
        if (const toml::table* t = table(root, "", "solver")) {
            keys(*t, "solver", {"method", "diagram", "tolerance", "max_evaluations"});
            read_choice(*t, "solver", "method", scene.solver, parse_ot_method);
            read_choice(*t, "solver", "diagram", scene.diagram, parse_diagram_backend);
            read(*t, "solver", "tolerance", scene.tolerance);
            read(*t, "solver", "max_evaluations", scene.max_evaluations);
        }
        if (const toml::table* t = table(root, "", "initial")) {
            keys(*t, "initial", {"relax_iterations", "perturbation_amplitude", "perturbation_wavenumber"});
            read(*t, "initial", "relax_iterations", scene.relax_iterations);
            read(*t, "initial", "perturbation_amplitude", scene.perturbation_amplitude);
            read(*t, "initial", "perturbation_wavenumber", scene.perturbation_wavenumber);
        }
        if (const toml::table* t = table(root, "", "output")) {
            OutputDef& o = scene.output;
            keys(*t, "output",
                 {"frame_every", "image_size", "frames", "gif", "dump_every", "shade_by_speed", "cell_edges"});
            read(*t, "output", "frame_every", o.frame_every);
            read(*t, "output", "image_size", o.image_size);
            read(*t, "output", "frames", o.frames);
            read(*t, "output", "gif", o.gif);
            read(*t, "output", "dump_every", o.dump_every);
            read(*t, "output", "shade_by_speed", o.shade_by_speed);
            read(*t, "output", "cell_edges", o.cell_edges);
        }
        const toml::node* fluids = root.get("fluid");
        if (fluids == nullptr) throw Error(source_ + ": no [[fluid]]: a scene needs at least one fluid");
        const toml::array* list = fluids->as_array();
        if (list == nullptr) fail("fluid", *fluids, "expected an array of [[fluid]] tables");
        for (std::size_t f = 0; f < list->size(); ++f)
            scene.fluids.push_back(read_fluid(*list->get(f), "fluid." + std::to_string(f)));
        return scene;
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

    void keys(const toml::table& table, std::string_view prefix, std::initializer_list<std::string_view> allowed) {
        locations_[std::string(prefix)] = where(prefix, table.source());
        for (auto&& [key, node] : table) {
            if (std::find(allowed.begin(), allowed.end(), key.str()) != allowed.end()) continue;
            std::string list;
            for (const std::string_view k : allowed) list += (list.empty() ? "" : ", ") + std::string(k);
            const std::string dotted = join(prefix, key.str());
            const toml::source_region& region = key.source().begin.line > 0 ? key.source() : node.source();
            throw Error(where(dotted, region) + ": unknown key " + dotted + " (" +
                        (prefix.empty() ? std::string("top-level") : "[" + std::string(prefix) + "]") +
                        " keys: " + list + ")");
        }
    }

    const toml::node* lookup(const toml::table& table, std::string_view prefix, std::string_view key) {
        const toml::node* node = table.get(key);
        if (node != nullptr) locations_[join(prefix, key)] = where(join(prefix, key), node->source());
        return node;
    }

    const toml::table* table(const toml::table& parent, std::string_view prefix, std::string_view key) {
        const toml::node* node = lookup(parent, prefix, key);
        if (node == nullptr) return nullptr;
        if (!node->is_table()) fail(join(prefix, key), *node, "expected a table");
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

    void read(const toml::table& t, std::string_view prefix, std::string_view key, double& out) {
        if (const toml::node* node = lookup(t, prefix, key)) out = number(join(prefix, key), *node);
    }
    void read(const toml::table& t, std::string_view prefix, std::string_view key, int& out) {
        if (const toml::node* node = lookup(t, prefix, key))
            out = static_cast<int>(integer(join(prefix, key), *node, std::numeric_limits<int>::min(),
                                           std::numeric_limits<int>::max()));
    }
    void read(const toml::table& t, std::string_view prefix, std::string_view key, long& out) {
        if (const toml::node* node = lookup(t, prefix, key))
            out = static_cast<long>(integer(join(prefix, key), *node, std::numeric_limits<long>::min(),
                                            std::numeric_limits<long>::max()));
    }
    void read(const toml::table& t, std::string_view prefix, std::string_view key, std::uint64_t& out) {
        if (const toml::node* node = lookup(t, prefix, key))
            out = static_cast<std::uint64_t>(
                integer(join(prefix, key), *node, 0, std::numeric_limits<std::int64_t>::max()));
    }
    void read(const toml::table& t, std::string_view prefix, std::string_view key, bool& out) {
        if (const toml::node* node = lookup(t, prefix, key)) {
            const auto* v = node->as_boolean();
            if (v == nullptr) fail(join(prefix, key), *node, "expected true or false, got " + std::string(type_name(*node)));
            out = v->get();
        }
    }
    void read(const toml::table& t, std::string_view prefix, std::string_view key, std::string& out) {
        if (const toml::node* node = lookup(t, prefix, key)) out = string(join(prefix, key), *node);
    }
    void read(const toml::table& t, std::string_view prefix, std::string_view key, Vec2& out) {
        if (const toml::node* node = lookup(t, prefix, key)) out = vec(join(prefix, key), *node);
    }

    std::string string(std::string_view key, const toml::node& node) const {
        const auto* v = node.as_string();
        if (v == nullptr) fail(key, node, "expected a string, got " + std::string(type_name(node)));
        return v->get();
    }

    // A name from a fixed list; `parse` is the library's own (it names the allowed values when it throws).
    template <class Enum, class Parse>
    void read_choice(const toml::table& t, std::string_view prefix, std::string_view key, Enum& out, Parse parse) {
        const toml::node* node = lookup(t, prefix, key);
        if (node == nullptr) return;
        const std::string name = string(join(prefix, key), *node);
        try {
            out = parse(name);
        } catch (const Error& e) {
            fail(join(prefix, key), *node, e.what());
        }
    }

    FluidDef read_fluid(const toml::node& node, const std::string& key) {
        const toml::table* t = node.as_table();
        if (t == nullptr) fail(key, node, "expected a table ([[fluid]])");
        locations_[key] = where(key, t->source());
        keys(*t, key, {"name", "density", "particles", "layout", "region"});
        FluidDef fluid;
        read(*t, key, "name", fluid.name);
        read(*t, key, "density", fluid.density);
        read(*t, key, "particles", fluid.particles);
        if (const toml::node* layout = lookup(*t, key, "layout")) {
            const std::string name = string(join(key, "layout"), *layout);
            if (name == "relaxed") fluid.layout = Layout::relaxed;
            else if (name == "hydrostatic") fluid.layout = Layout::hydrostatic;
            else fail(join(key, "layout"), *layout, "must be \"relaxed\" or \"hydrostatic\"");
        }
        const toml::node& region = required(*t, key, "region");
        const toml::array* shapes = region.as_array();
        if (shapes == nullptr) fail(join(key, "region"), region, "expected an array of shapes");
        for (std::size_t s = 0; s < shapes->size(); ++s)
            fluid.region.push_back(read_shape(*shapes->get(s), join(key, "region." + std::to_string(s))));
        return fluid;
    }

    Shape read_shape(const toml::node& node, const std::string& key) {
        const toml::table* t = node.as_table();
        if (t == nullptr) fail(key, node, "expected a shape table { shape = \"disk\" | \"rectangle\", … }");
        locations_[key] = where(key, t->source());
        const toml::node& kind = required(*t, key, "shape");
        const std::string name = string(join(key, "shape"), kind);
        Shape shape;
        if (name == "disk") {
            shape.kind = Shape::Kind::disk;
            keys(*t, key, {"shape", "centre", "radius"});
            shape.centre = vec(join(key, "centre"), required(*t, key, "centre"));
            shape.radius = number(join(key, "radius"), required(*t, key, "radius"));
        } else if (name == "rectangle") {
            shape.kind = Shape::Kind::rectangle;
            keys(*t, key, {"shape", "min", "max"});
            shape.rectangle.min = vec(join(key, "min"), required(*t, key, "min"));
            shape.rectangle.max = vec(join(key, "max"), required(*t, key, "max"));
        } else {
            fail(join(key, "shape"), kind, "must be \"disk\" or \"rectangle\"");
        }
        return shape;
    }

    std::string source_;
    const std::vector<Override>& overrides_;
    std::map<std::string, std::string, std::less<>> locations_;
};

// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "[" + std::string temporaries.
std::string vec_toml(Vec2 v) {
    std::string text = "[";
    text += detail::format_number(v.x);
    text += ", ";
    text += detail::format_number(v.y);
    text += "]";
    return text;
}

std::string bool_toml(bool b) { return b ? "true" : "false"; }

}  // namespace

SceneDef parse_scene(std::string_view toml_text, std::string_view source_name, std::span<const std::string> overrides) {
    const std::string source(source_name);
    toml::table root;
    try {
        root = toml::parse(toml_text, source);
    } catch (const toml::parse_error& e) {
        throw Error(source + ":" + std::to_string(e.source().begin.line) + ":" +
                    std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
    }
    std::vector<Override> parsed_overrides;
    for (const std::string& text : overrides) {
        parsed_overrides.push_back(split_override(text));
        apply_override(root, parsed_overrides.back());
    }
    Reader reader(source, parsed_overrides);
    const SceneDef scene = reader.read(root);
    detail::validate_scene(scene, [&](std::string_view key) { return reader.locate(key); });
    return scene;
}

SceneDef load_scene(const std::filesystem::path& file, std::span<const std::string> overrides) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error("cannot open scene file " + file.string());
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw Error("cannot read scene file " + file.string());
    return parse_scene(text.str(), file.string(), overrides);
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

SceneDef preset_scene(std::string_view name, std::span<const std::string> overrides) {
    return parse_scene(preset_text(name), std::string(name) + ".toml", overrides);
}

std::string to_toml(const SceneDef& scene) {
    using detail::format_number;
    std::string out;
    const auto line = [&](std::string_view key, const std::string& value) {
        out += std::string(key) + " = " + value + "\n";
    };
    out += "# The resolved scene, every key written (docs/scenes.md).\n";
    line("name", quoted_string(scene.name));
    out += "\n[box]\n";
    line("min", vec_toml(scene.box.min));
    line("max", vec_toml(scene.box.max));
    out += "\n[simulation]\n";
    line("gravity", vec_toml(scene.gravity));
    line("epsilon", format_number(scene.epsilon));
    line("dt", format_number(scene.dt));
    line("steps", std::to_string(scene.steps));
    line("restitution", format_number(scene.restitution));
    line("seed", std::to_string(scene.seed));
    out += "\n[solver]\n";
    line("method", quoted_string(to_string(scene.solver)));
    line("diagram", quoted_string(to_string(scene.diagram)));
    line("tolerance", format_number(scene.tolerance));
    line("max_evaluations", std::to_string(scene.max_evaluations));
    out += "\n[initial]\n";
    line("relax_iterations", std::to_string(scene.relax_iterations));
    line("perturbation_amplitude", format_number(scene.perturbation_amplitude));
    line("perturbation_wavenumber", std::to_string(scene.perturbation_wavenumber));
    out += "\n[output]\n";
    line("frame_every", std::to_string(scene.output.frame_every));
    line("image_size", std::to_string(scene.output.image_size));
    line("frames", bool_toml(scene.output.frames));
    line("gif", bool_toml(scene.output.gif));
    line("dump_every", std::to_string(scene.output.dump_every));
    line("shade_by_speed", bool_toml(scene.output.shade_by_speed));
    line("cell_edges", bool_toml(scene.output.cell_edges));
    for (const FluidDef& fluid : scene.fluids) {
        out += "\n[[fluid]]\n";
        line("name", quoted_string(fluid.name));
        line("density", format_number(fluid.density));
        line("particles", std::to_string(fluid.particles));
        line("layout", quoted_string(detail::to_string(fluid.layout)));
        out += "region = [\n";
        for (const Shape& shape : fluid.region) {
            out += "  { shape = " + quoted_string(detail::to_string(shape.kind));
            if (shape.kind == Shape::Kind::disk)
                out += ", centre = " + vec_toml(shape.centre) + ", radius = " + format_number(shape.radius);
            else
                out += ", min = " + vec_toml(shape.rectangle.min) + ", max = " + vec_toml(shape.rectangle.max);
            out += " },\n";
        }
        out += "]\n";
    }
    return out;
}

}  // namespace otfluid
