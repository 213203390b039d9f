// State dumps as CSV: written with format_double (shortest round-trip form) and read with read_csv, so a
// dump read back is the same state bit for bit. The columns of the state are those of visit_state_fields
// (stepper.hpp), walked the same way by the writer and the reader; the solve's cells and the targets follow.
#include "otfluid/state_io.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "aggregate_fields.hpp"

namespace otfluid {

namespace {

// "Everything in State is dumped": the number of fields of the aggregate State against the number
// visit_state_fields lists.
using detail::aggregate_field_count;
constexpr std::size_t dumped_field_count() {
    State state;
    std::size_t count = 0;
    visit_state_fields(state, [&](auto&&...) { ++count; });
    return count;
}
static_assert(aggregate_field_count<State>() == dumped_field_count(),
              "every field of otfluid::State must be listed in visit_state_fields (stepper.hpp): everything in "
              "State is dumped, so that a run resumed from a dump continues bit for bit");

// The solve's cells and the targets, after the state's columns.
constexpr std::string_view area_column = "area";
constexpr std::string_view centroid_x_column = "centroid_x";
constexpr std::string_view centroid_y_column = "centroid_y";
constexpr std::string_view target_column = "target_area";

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// A visitor of visit_state_fields from one lambda per arity: (x, y, Vec2 field) and (name, other field).
template <class... Lambdas>
struct Overloaded : Lambdas... {
    using Lambdas::operator()...;
};
template <class... Lambdas>
Overloaded(Lambdas...) -> Overloaded<Lambdas...>;

template <class T>
constexpr bool is_per_particle = false;
template <class T>
constexpr bool is_per_particle<std::vector<T>> = true;

bool finite(double v) { return std::isfinite(v); }
bool finite(Vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }
bool finite(int) { return true; }
bool finite(long) { return true; }

template <class T>
bool complete(const std::vector<T>& values, std::size_t n) {
    if (values.size() != n) return false;
    for (const T& v : values)
        if (!finite(v)) return false;
    return true;
}

// The names of the columns: "id", the state's per-particle fields, the cells and targets.
std::vector<std::string_view> column_names(const State& state) {
    std::vector<std::string_view> names{"id"};
    visit_state_fields(state, Overloaded{[&](std::string_view x, std::string_view y, const std::vector<Vec2>&) {
                                             names.push_back(x);
                                             names.push_back(y);
                                         },
                                         [&](std::string_view name, const auto& field) {
                                             if constexpr (is_per_particle<std::remove_cvref_t<decltype(field)>>)
                                                 names.push_back(name);
                                         }});
    for (const std::string_view name : {area_column, centroid_x_column, centroid_y_column, target_column})
        names.push_back(name);
    return names;
}

// A CSV cell or comment value that must hold an integer (written by std::to_string).
long whole_number(double value, const std::string& where, std::string_view what) {
    if (value != std::floor(value) || std::abs(value) > 1e15)
        throw Error(where + std::string(what) + ": " + format_double(value) + " is not an integer");
    return static_cast<long>(value);
}

class DumpReader {
public:
    explicit DumpReader(CsvTable table) : table_(std::move(table)), name_(table_.source.string()) {}

    StateDump read() {
        StateDump dump;
        for (const std::string_view column : column_names(dump.state))
            if (table_.column_index(column) < 0) {
                std::string all;
                for (const std::string_view c : column_names(dump.state)) {
                    if (!all.empty()) all += ',';
                    all += c;
                }
                throw Error(name_ + ": no column \"" + std::string(column) + "\" (a state dump has the columns " + all + ")");
            }
        if (table_.rows.empty()) throw Error(name_ + ": no particles");
        if (const auto found = table_.comments.find("free_surface"); found != table_.comments.end()) {
            if (found->second != "true" && found->second != "false")
                throw Error(name_ + ": the free_surface line: \"" + found->second + "\" is not true or false");
            dump.free_surface = found->second == "true";
        }
        const std::vector<double> ids = table_.column("id");
        for (std::size_t r = 0; r < ids.size(); ++r)
            if (whole_number(ids[r], line(r), "column \"id\"") != static_cast<long>(r))
                throw Error(line(r) + "column \"id\": " + format_double(ids[r]) + " where " + std::to_string(r) +
                            " was expected (rows are in particle order, from 0)");
        visit_state_fields(dump.state, [&](std::string_view name, auto&... rest) { read_field(name, rest...); });
        for (std::size_t r = 0; r < dump.state.fluid.size(); ++r)
            if (dump.state.fluid[r] < 0)
                throw Error(line(r) + "column \"fluid\": " + std::to_string(dump.state.fluid[r]) + " is not a fluid index");
        dump.areas = table_.column(area_column);
        for (std::size_t r = 0; r < dump.areas.size(); ++r)
            if (dump.areas[r] < 0.0)
                throw Error(line(r) + "column \"area\": " + format_double(dump.areas[r]) + " is negative");
        read_field(centroid_x_column, centroid_y_column, dump.centroids);
        dump.target_areas = table_.column(target_column);
        for (std::size_t r = 0; r < dump.target_areas.size(); ++r)
            if (!(dump.target_areas[r] > 0.0))
                throw Error(line(r) + "column \"target_area\": " + format_double(dump.target_areas[r]) +
                            " must be positive");
        return dump;
    }

private:
    std::string line(std::size_t row) const { return name_ + ":" + std::to_string(table_.line_numbers[row]) + ": "; }

    void read_field(std::string_view name, std::vector<double>& values) { values = table_.column(name); }
    void read_field(std::string_view name, std::vector<int>& values) {
        const std::vector<double> cells = table_.column(name);
        values.clear();
        for (std::size_t r = 0; r < cells.size(); ++r) {
            const long value = whole_number(cells[r], line(r), "column \"" + std::string(name) + "\"");
            if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max())
                throw Error(line(r) + "column \"" + std::string(name) + "\": " + std::to_string(value) + " is out of range");
            values.push_back(static_cast<int>(value));
        }
    }
    void read_field(std::string_view x, std::string_view y, std::vector<Vec2>& values) {
        const std::vector<double> xs = table_.column(x);
        const std::vector<double> ys = table_.column(y);
        values.clear();
        for (std::size_t r = 0; r < xs.size(); ++r) values.push_back({xs[r], ys[r]});
    }
    // A scalar of the state: its "# name=value" line.
    template <class Scalar>
        requires std::is_arithmetic_v<Scalar>
    void read_field(std::string_view name, Scalar& value) {
        const auto found = table_.comments.find(std::string(name));
        if (found == table_.comments.end())
            throw Error(name_ + ": no \"# " + std::string(name) + "=\" line (a state dump states its step and time)");
        const std::string& text = found->second;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        const bool whole = error == std::errc{} && end == text.data() + text.size();
        bool valid = whole;
        if constexpr (std::is_floating_point_v<Scalar>) valid = whole && std::isfinite(value);
        else valid = whole && value >= 0;
        if (!valid)
            throw Error(name_ + ": the " + std::string(name) + " line: \"" + text + "\" is not " +
                        (std::is_floating_point_v<Scalar> ? "a finite number" : "a non-negative integer"));
    }

    CsvTable table_;
    std::string name_;
};

}  // namespace

bool StateDump::complete_and_finite() const {
    const std::size_t n = size();
    bool all = true;
    visit_state_fields(state, Overloaded{[&](std::string_view, std::string_view, const std::vector<Vec2>& field) {
                                             all = all && complete(field, n);
                                         },
                                         [&](std::string_view, const auto& field) {
                                             if constexpr (is_per_particle<std::remove_cvref_t<decltype(field)>>)
                                                 all = all && complete(field, n);
                                             else
                                                 all = all && finite(field);
                                         }});
    return all && complete(areas, n) && complete(centroids, n) && complete(target_areas, n);
}

StateDump make_state_dump(const Stepper& stepper) {
    const OtResult& solve = stepper.solve();
    const std::size_t n = stepper.state().positions.size();
    StateDump dump;
    dump.state = stepper.state();
    // The same weights after a converged solve; after a failed one, its last iterate shows how it failed.
    if (!solve.weights.empty()) dump.state.weights = solve.weights;
    dump.state.weights.resize(n, nan);
    // A failed initial solve has no step before it: the same weights, as the stepper would set them.
    if (dump.state.previous_weights.size() != n) dump.state.previous_weights = dump.state.weights;
    dump.target_areas = stepper.def().target_areas;
    dump.areas.assign(n, nan);
    dump.centroids.assign(n, Vec2{nan, nan});
    for (std::size_t i = 0; i < n && i < solve.diagram.cells.size(); ++i) {
        dump.areas[i] = solve.diagram.cells[i].area;
        dump.centroids[i] = solve.diagram.cells[i].centroid;
    }
    dump.free_surface = stepper.def().free_surface;
    return dump;
}

std::string format_state_dump(const StateDump& dump) {
    if (!dump.complete_and_finite())
        throw Error("state dump: some values are missing or not finite (a failed solve cannot be dumped)");
    CsvWriter csv;
    if (dump.free_surface) csv.comment("free_surface", "true");
    // The state's scalars as "# name=value" lines.
    visit_state_fields(dump.state, Overloaded{[](std::string_view, std::string_view, const std::vector<Vec2>&) {},
                                              [&](std::string_view name, const auto& field) {
                                                  using Field = std::remove_cvref_t<decltype(field)>;
                                                  if constexpr (std::is_integral_v<Field>)
                                                      csv.comment(name, std::to_string(field));
                                                  else if constexpr (std::is_floating_point_v<Field>)
                                                      csv.comment(name, format_double(field));
                                              }});
    for (const std::string_view name : column_names(dump.state)) csv.cell(name);
    csv.end_line();
    for (std::size_t i = 0; i < dump.size(); ++i) {
        csv.cell(i);
        visit_state_fields(dump.state, Overloaded{[&](std::string_view, std::string_view, const std::vector<Vec2>& field) {
                                                      csv.cell(field[i].x).cell(field[i].y);
                                                  },
                                                  [&](std::string_view, const auto& field) {
                                                      using Field = std::remove_cvref_t<decltype(field)>;
                                                      if constexpr (is_per_particle<Field>) csv.cell(field[i]);
                                                  }});
        csv.cell(dump.areas[i]).cell(dump.centroids[i].x).cell(dump.centroids[i].y).cell(dump.target_areas[i]).end_line();
    }
    return csv.take();
}

void write_state_dump(const std::filesystem::path& file, const StateDump& dump) {
    write_file_atomically(file, format_state_dump(dump));
}

StateDump read_state_dump(const std::filesystem::path& file) { return DumpReader(read_csv(file)).read(); }

StateDump parse_state_dump(std::string_view text, const std::filesystem::path& source) {
    return DumpReader(parse_csv(text, source)).read();
}

std::string state_dump_name(long step) {
    char name[48];
    std::snprintf(name, sizeof name, "step_%05ld.csv", step);
    return name;
}

State state_from_dump(const StateDump& dump, std::size_t fluid_count) {
    if (fluid_count == 0) throw Error("state from dump: the scene has no fluid");
    for (std::size_t i = 0; i < dump.state.fluid.size(); ++i)
        if (dump.state.fluid[i] < 0 || static_cast<std::size_t>(dump.state.fluid[i]) >= fluid_count)
            throw Error("state from dump: particle " + std::to_string(i) + " has fluid " +
                        std::to_string(dump.state.fluid[i]) + " but the scene has " + std::to_string(fluid_count) +
                        " fluid(s)");
    return dump.state;
}

}  // namespace otfluid
