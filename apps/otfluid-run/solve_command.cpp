// `otfluid-run solve`: one semi-discrete OT solve (solve_ot) from a CSV file of sites to a CSV file of
// weights, areas and centroids. Every input is checked before the solve; bad input writes nothing.
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "json_writer.hpp"
#include "otfluid/cell_outline.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/version.hpp"
#include "otfluid/vtk.hpp"
#include "run_folder.hpp"
#include "run_output.hpp"
#include "scene_flags.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;
using otfluid::Error;
using otfluid::format_double;
using otfluid::number_text;
using otfluid::Vec2;

// Relative tolerance on Σ target areas against the box area (no air) or the fluid volume (air): the one
// solve_ot applies without air.
constexpr double area_sum_tolerance = 1e-9;

std::string line_of(const otfluid::CsvTable& table, std::size_t row) {
    return table.source.string() + ":" + std::to_string(table.line_numbers[row]);
}

otfluid::Box parse_box(const std::string& text) {
    std::vector<double> values;
    std::size_t begin = 0;
    while (begin <= text.size()) {
        const std::size_t comma = std::min(text.find(',', begin), text.size());
        const std::string_view cell = std::string_view(text).substr(begin, comma - begin);
        double value = 0.0;
        const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
        if (cell.empty() || error != std::errc{} || end != cell.data() + cell.size() || !std::isfinite(value))
            throw Error("--box " + text + ": \"" + std::string(cell) + "\" is not a finite number (expected X0,Y0,X1,Y1)");
        values.push_back(value);
        begin = comma + 1;
    }
    if (values.size() != 4) throw Error("--box " + text + ": expected four numbers X0,Y0,X1,Y1");
    const otfluid::Box box{{values[0], values[1]}, {values[2], values[3]}};
    if (!(box.width() > 0.0) || !(box.height() > 0.0))
        throw Error("--box " + text + ": empty or inverted box (X1 must exceed X0 and Y1 exceed Y0)");
    if (const std::string why = otfluid::box_limit_violation(box); !why.empty()) throw Error("--box " + text + ": " + why);
    return box;
}

// The [solver] table of the options: SolverDef's defaults (those of a scene), then the flags and --set in
// the order given, read and checked by the scene schema; an error names the flag that gave the key.
otfluid::SolverDef solver_of(const SolveOptions& options) {
    try {
        return otfluid::parse_solver(options.solver_overrides);
    } catch (const Error& e) {
        throw Error(add_flag_names(e.what(), options.solver_overrides, options.flag_names));
    }
}

struct SolveInput {
    otfluid::OtDef def;
    std::vector<Vec2> sites;
    std::vector<double> targets;
    std::vector<double> weights;   // empty: cold start
};

// Reads and checks everything; throws otfluid::Error naming the flag or the file, line and value.
SolveInput read_input(const SolveOptions& options) {
    SolveInput in;
    in.def.box = parse_box(options.box);
    in.def.solver = solver_of(options);
    const double box_area = in.def.box.area();
    in.def.free_surface = options.fluid_volume.has_value();
    if (options.fluid_volume &&
        !(std::isfinite(*options.fluid_volume) && *options.fluid_volume > 0.0 && *options.fluid_volume < box_area))
        throw Error("--fluid-volume " + number_text(*options.fluid_volume) +
                    ": must be positive and below the box area " + format_double(box_area));

    const otfluid::CsvTable sites = otfluid::read_csv(options.sites);
    for (const char* column : {"x", "y"})
        if (sites.column_index(column) < 0)
            throw Error(options.sites + ": no column \"" + column + "\" (the header needs x,y and optionally weight)");
    if (sites.rows.empty()) throw Error(options.sites + ": no sites");
    // As many as a scene may have particles: the solve's memory grows alike.
    if (sites.rows.size() > static_cast<std::size_t>(otfluid::SceneLimits::max_particles))
        throw Error(options.sites + ": " + std::to_string(sites.rows.size()) + " sites, more than the " +
                    std::to_string(otfluid::SceneLimits::max_particles) + " otfluid solves for (about " +
                    otfluid::rounded_text(static_cast<double>(sites.rows.size()) * otfluid::SceneLimits::bytes_per_particle / 1e9, 2) +
                    " GB of memory)");
    const int x = sites.column_index("x");
    const int y = sites.column_index("y");
    const int w = sites.column_index("weight");
    for (std::size_t r = 0; r < sites.rows.size(); ++r) {
        const Vec2 p{sites.rows[r][x], sites.rows[r][y]};
        if (!in.def.box.contains(p))
            throw Error(line_of(sites, r) + ": site (" + format_double(p.x) + ", " + format_double(p.y) +
                        ") is outside the box " + options.box);
        in.sites.push_back(p);
        if (w >= 0) in.weights.push_back(sites.rows[r][w]);
    }
    // Two sites at one point cannot get two cells.
    std::vector<std::size_t> order(in.sites.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    const auto key = [&](std::size_t i) { return std::pair{in.sites[i].x, in.sites[i].y}; };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
    for (std::size_t k = 1; k < order.size(); ++k)
        if (in.sites[order[k]] == in.sites[order[k - 1]]) {
            const std::size_t first = std::min(order[k], order[k - 1]);
            const std::size_t second = std::max(order[k], order[k - 1]);
            throw Error(line_of(sites, second) + ": site (" + format_double(in.sites[second].x) + ", " +
                        format_double(in.sites[second].y) + ") repeats the site of line " +
                        std::to_string(sites.line_numbers[first]));
        }

    const std::size_t n = in.sites.size();
    const double total = options.fluid_volume.value_or(box_area);
    if (options.targets.empty()) {
        in.targets.assign(n, total / static_cast<double>(n));
        return in;
    }
    const otfluid::CsvTable targets = otfluid::read_csv(options.targets);
    const int t = targets.column_index("target_area");
    if (t < 0) throw Error(options.targets + ": no column \"target_area\"");
    if (targets.rows.size() != n)
        throw Error(options.targets + ": " + std::to_string(targets.rows.size()) + " target areas for " +
                    std::to_string(n) + " sites in " + options.sites + " (one per site, in site order)");
    double sum = 0.0;
    for (std::size_t r = 0; r < n; ++r) {
        const double value = targets.rows[r][t];
        if (!(value > 0.0))
            throw Error(line_of(targets, r) + ": target_area " + format_double(value) + " must be positive");
        in.targets.push_back(value);
        sum += value;
    }
    if (std::abs(sum - total) > area_sum_tolerance * total)
        throw Error(options.targets + ": the target areas sum to " + format_double(sum) + " but " +
                    (options.fluid_volume ? "--fluid-volume is " : "the box area is ") + format_double(total) +
                    " (they must match to 1e-9 relative)");
    return in;
}

bool result_is_finite(const otfluid::OtResult& result, std::size_t n) {
    if (result.weights.size() != n || result.diagram.cells.size() != n) return false;
    for (std::size_t i = 0; i < n; ++i) {
        const otfluid::Cell& c = result.diagram.cells[i];
        if (!std::isfinite(result.weights[i]) || !std::isfinite(c.area) || !std::isfinite(c.centroid.x) ||
            !std::isfinite(c.centroid.y))
            return false;
    }
    return true;
}

std::string format_result(const SolveInput& in, const otfluid::OtResult& result) {
    otfluid::CsvWriter csv;
    if (in.def.free_surface) csv.comment("free_surface", "true");
    csv.cells({"x", "y", "weight", "area", "centroid_x", "centroid_y", "target_area"}).end_line();
    for (std::size_t i = 0; i < in.sites.size(); ++i) {
        const otfluid::Cell& c = result.diagram.cells[i];
        csv.cell(in.sites[i].x).cell(in.sites[i].y).cell(result.weights[i]).cell(c.area).cell(c.centroid.x)
            .cell(c.centroid.y).cell(in.targets[i]).end_line();
    }
    return csv.take();
}

std::string describe(const otfluid::OtResult& result) {
    return otfluid::count_text(result.evaluations, "diagram evaluation") + ", max relative area error " +
           otfluid::rounded_text(result.max_relative_area_error) + ", " + duration_text(result.profile.total_ms);
}

// The machine-readable summary of `--json`.
std::string summary_json(const SolveOptions& options, const SolveInput& in, const otfluid::OtResult& result,
                         bool written) {
    JsonObject profile;
    const otfluid::OtProfile& p = result.profile;
    otfluid::visit_ot_profile_fields([&](std::string_view name, auto member) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(p.*member)>, int>) profile.integer(name, p.*member);
        else profile.number(name, p.*member);
    });
    JsonObject summary;
    summary.string("otfluid_version", otfluid::version_string)
        .string("status", otfluid::to_string(result.status))
        .string("reason", result.reason)
        .integer("sites", static_cast<long>(in.sites.size()))
        .boolean("free_surface", in.def.free_surface)
        .string("solver", otfluid::to_string(in.def.solver.method))
        .string("backend", otfluid::to_string(in.def.solver.backend))
        .number("tolerance", in.def.solver.tolerance)
        .integer("evaluations", result.evaluations)
        .integer("newton_steps", result.newton_steps)
        .number("max_relative_area_error", result.max_relative_area_error)
        .object("profile", std::move(profile));
    if (written) summary.string("out", options.out);
    else summary.null("out");
    return summary.text() + "\n";
}

// Where a file argument points: "-" is standard output; anything else must be a file in an existing folder,
// and not an existing folder, device or link (which an atomic rename would silently replace).
void check_output_file(const std::string& flag, const std::string& path) {
    if (path.empty()) throw Error(flag + " must name a file (or - for standard output)");
    if (path == "-") return;
    const fs::path out(path);
    std::error_code error;
    const fs::file_status link = fs::symlink_status(out, error);
    if (fs::is_symlink(link)) throw Error(flag + " " + path + " is a symbolic link; give the file itself");
    if (fs::is_directory(link)) throw Error(flag + " " + path + " is a folder, not a file");
    if (fs::exists(link) && !fs::is_regular_file(link))
        throw Error(flag + " " + path + " is not a regular file (a device, FIFO or socket)");
    const fs::path folder = out.parent_path();
    if (!folder.empty() && !fs::is_directory(folder, error))
        throw Error(flag + " " + path + ": the folder " + folder.string() + " does not exist");
    if (const auto run = enclosing_run(out)) throw Error(flag + " " + path + " is inside the folder of a run, " + run->string());
}

void write_output(const std::string& path, const std::string& text) {
    if (path == "-") {
        std::cout << text << std::flush;
        if (!std::cout) throw Error("cannot write to standard output");
        return;
    }
    otfluid::write_file_atomically(path, text);
}

}  // namespace

CLI::App* add_solve_command(CLI::App& app, SolveOptions& o) {
    CLI::App* solve = app.add_subcommand("solve", "One OT solve: the weights that give every site its target area");
    solve->add_option("--sites", o.sites, "CSV file with header x,y (optional weight column: starting weights)")
        ->required();
    solve->add_option("--targets", o.targets, "CSV file with a target_area column, one row per site in site order");
    solve->add_option_function<double>(
        "--fluid-volume", [&o](const double& v) { o.fluid_volume = v; },
        "Free surface: the fluid's total area V (below the box area); default: the fluid fills the box");
    solve->add_option("--box", o.box, "The box X0,Y0,X1,Y1")->capture_default_str();
    // The solver flags stand for [solver] keys, as the run command's do (scene_flags.hpp): values are checked
    // by the scene schema, on the defaults a scene has.
    const auto solver_flag = [&](const char* flag, std::string key, std::string help) {
        solve->add_option_function<std::string>(
                 flag,
                 [&o, flag, key](const std::string& value) {
                     o.flag_names.push_back(std::string(flag) + " " + value);
                     o.solver_overrides.push_back(key + "=" + value);
                 },
                 help + " (" + key + ")")
            ->type_name("VALUE");
    };
    solver_flag("--solver", "solver.method", "OT method: " + otfluid::names_text<otfluid::OtMethod>());
    solver_flag("--backend", "solver.backend", "Power diagram backend: " + otfluid::names_text<otfluid::DiagramBackend>());
    solver_flag("--linear-solver", "solver.linear_solver",
                "Newton's linear solver: " + otfluid::names_text<otfluid::NewtonLinearSolver>());
    solver_flag("--tolerance", "solver.tolerance", "Max relative area error of every cell (and the air); default 1e-4");
    solver_flag("--max-evaluations", "solver.max_evaluations", "Most power diagrams to build");
    solve->add_option_function<std::string>(
             "--set",
             [&o](const std::string& text) {
                 o.flag_names.emplace_back();
                 o.solver_overrides.push_back(text);
             },
             "Set a [solver] key, e.g. --set solver.line_search=kmt (repeatable; docs/scenes.md)")
        ->type_name("solver.KEY=VALUE")
        ->allow_extra_args(false);
    solve->add_option("--out", o.out, "Result CSV: x,y,weight,area,centroid_x,centroid_y,target_area (- for stdout)")
        ->required();
    solve->add_option("--json", o.json, "Also write a JSON summary of the solve to this file (- for stdout)");
    solve->add_option("--cells", o.cells,
                      "Also write the cells' polygons: VTK PolyData for ParaView (FILE.vtp) or a CSV table of their "
                      "vertices (FILE.csv: particle,piece,x,y)")
        ->type_name("FILE.vtp|FILE.csv");
    return solve;
}

int run_solve(const SolveOptions& options) {
    check_output_file("--out", options.out);
    if (!options.json.empty()) check_output_file("--json", options.json);
    if (options.out == "-" && options.json == "-")
        throw Error("--out - and --json - would both write to standard output: send one of them to a file");
    std::error_code error;
    if (options.out != "-" && !options.json.empty() && options.json != "-" &&
        fs::weakly_canonical(fs::absolute(options.out), error).lexically_normal() ==
            fs::weakly_canonical(fs::absolute(options.json), error).lexically_normal())
        throw Error("--out " + options.out + " and --json " + options.json + " name the same file");
    if (!options.cells.empty()) {
        const fs::path extension = fs::path(options.cells).extension();
        if (options.cells == "-" || (extension != ".vtp" && extension != ".csv"))
            throw Error("--cells " + options.cells +
                        ": give a file ending in .vtp (VTK PolyData) or .csv (the polygons' vertices), "
                        "docs/output-formats.md");
        check_output_file("--cells", options.cells);
    }
    SolveInput in = read_input(options);
    in.def.keep_boundaries = !options.cells.empty();   // the polygons are only kept when asked for

    const bool terminal = ::isatty(STDERR_FILENO) == 1;
    if (terminal)
        std::cerr << "solve: " << otfluid::count_text(static_cast<long>(in.sites.size()), "site") << ", "
                  << otfluid::to_string(in.def.solver.method) << " on " << otfluid::to_string(in.def.solver.backend)
                  << ", tolerance " << number_text(in.def.solver.tolerance)
                  << " ..." << std::flush;
    const otfluid::OtResult result = otfluid::solve_ot(in.sites, in.targets, in.def, in.weights);
    if (terminal) std::cerr << "\r\033[K";

    const bool finite = result_is_finite(result, in.sites.size());
    bool written = false;
    int code = result.converged() ? exit_ok : exit_failed;
    if (finite) {
        try {
            write_output(options.out, format_result(in, result));
            written = true;
        } catch (const Error& e) {
            std::cerr << "otfluid-run solve: " << e.what() << "\n";
            code = exit_failed;
        }
    }
    if (finite && !options.cells.empty()) {
        try {
            if (fs::path(options.cells).extension() == ".csv") {
                otfluid::write_file_atomically(options.cells, otfluid::cell_polygons_csv(result.diagram, in.sites));
            } else {
                otfluid::VtkCellFields fields;
                fields.weight = result.weights;
                otfluid::write_vtk_polydata(options.cells, result.diagram, in.sites, fields);
            }
        } catch (const Error& e) {
            std::cerr << "otfluid-run solve: " << e.what() << "\n";
            code = exit_failed;
        }
    }
    if (!options.json.empty()) {
        try {
            write_output(options.json, summary_json(options, in, result, written));
        } catch (const Error& e) {
            std::cerr << "otfluid-run solve: " << e.what() << "\n";
            code = exit_failed;
        }
    }
    const std::string where = options.out == "-" ? "standard output" : options.out;
    if (!finite)
        std::cerr << "otfluid-run solve: not converged (" << otfluid::to_string(result.status) << ": " << result.reason
                  << "); the result has non-finite values, nothing written\n";
    else if (!result.converged())
        std::cerr << "otfluid-run solve: not converged (" << otfluid::to_string(result.status) << ": " << result.reason
                  << "), " << describe(result) << (written ? "; wrote the best result to " + where : "") << "\n";
    else if (written)
        std::cerr << "otfluid-run solve: converged, " << describe(result) << "; wrote " << where << "\n";
    return code;
}

}  // namespace otfluid_run
