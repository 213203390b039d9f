// metrics.csv, summary.json and the progress report of a run.
#include "run_output.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <system_error>
#include <iostream>

#include "json_writer.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/version.hpp"

namespace otfluid_run {

namespace {

using otfluid::format_double;

// Timings to the microsecond: more digits would only be noise.
double to_microsecond(double ms) { return std::round(ms * 1000.0) / 1000.0; }
std::string milliseconds(double ms) { return format_double(to_microsecond(ms)); }

// The phases of a solve, as the metrics columns and the summary name them.
template <class Profile, class Visitor>
void visit_solve_phases(Profile& p, Visitor&& v) {
    v("start_ms", p.start_ms);
    v("jacobian_ms", p.jacobian_ms);
    v("factorisation_ms", p.factorisation_ms);
    v("linear_solve_ms", p.linear_solve_ms);
    v("line_search_ms", p.line_search_ms);
    v("diagram_ms", p.diagram_ms);
}

std::string clock_text(double seconds) {
    char text[32];
    const long s = std::lround(seconds);
    if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
    else if (s >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
    else std::snprintf(text, sizeof text, "%lds", s);
    return text;
}

}  // namespace

otfluid::InteriorAirReport measure_interior_air(const otfluid::Stepper& stepper) {
    const otfluid::OtResult& ot = stepper.solve();
    const otfluid::State& state = stepper.state();
    otfluid::InteriorAirReport report;
    if (!stepper.def().free_surface || ot.weights.size() != state.positions.size() ||
        ot.diagram.cells.size() != state.positions.size()) {
        for (const otfluid::Cell& cell : ot.diagram.cells) {
            report.fluid_cells += !cell.empty();
            report.fluid_area += cell.area;
        }
        return report;
    }
    // A run with output.interior_air keeps every solve's boundaries (SceneRun::keeps_boundaries).
    return otfluid::interior_air(ot.diagram, state.positions, ot.weights);
}

std::string duration_text(double ms) {
    return ms >= 1000.0 ? otfluid::rounded_text(ms / 1000.0, 3) + " s" : otfluid::rounded_text(ms, 3) + " ms";
}

bool MetricsRow::finite() const {
    bool all = true;
    for (const double v : {time, max_relative_area_error, fluid_volume, energies.kinetic, energies.potential,
                           energies.spring, energies.total(), centre_of_mass.x, centre_of_mass.y, profile.solve_ms,
                           profile.integrate_ms, profile.walls_ms, profile.predict_ms, output_ms,
                           interior_air.interior_air, interior_air.fluid_fraction()})
        all = all && std::isfinite(v);
    visit_solve_phases(profile.solve, [&](std::string_view, double v) { all = all && std::isfinite(v); });
    return all;
}

MetricsRow measure(const otfluid::Stepper& stepper, const otfluid::StepReport& report, const otfluid::SceneDef& scene) {
    const otfluid::OtResult& ot = stepper.solve();
    MetricsRow row;
    row.step = stepper.state().step;
    // k dt in binary is not k dt in decimal (70 · 0.0025 = 0.17500000000000002): 15 digits say it.
    row.time = otfluid::rounded(stepper.state().time, 15);
    row.solver = otfluid::to_string(scene.solver.method);
    row.diagram_evaluations = report.profile.evaluations;
    row.substeps = report.profile.substeps;
    row.max_relative_area_error = ot.max_relative_area_error;
    row.fluid_volume = ot.diagram.fluid_area();
    row.energies = stepper.energies();
    row.centre_of_mass = stepper.centre_of_mass();
    row.profile = report.profile;
    if (scene.output.interior_air) row.interior_air = measure_interior_air(stepper);
    return row;
}

std::string MetricsFile::header(bool interior_air) {
    std::string text =
        "step,time,solver,diagram_evaluations,substeps,max_relative_area_error,fluid_volume,kinetic_energy,"
        "potential_energy,spring_energy,total_energy,com_x,com_y,solve_ms,integrate_ms,walls_ms,predict_ms,output_ms";
    const otfluid::OtProfile phases;
    visit_solve_phases(phases, [&](std::string_view name, double) {
        text += ",solve_";
        text += name;
    });
    if (interior_air) text += ",isolated_cells,surface_cells,air_pockets,interior_air,fluid_fraction";
    return text;
}

MetricsFile::MetricsFile(const std::filesystem::path& file, bool interior_air)
    : file_(file), interior_air_(interior_air), out_(file, std::ios::binary | std::ios::trunc) {
    out_ << header(interior_air) << '\n' << std::flush;
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

MetricsFile::MetricsFile(const std::filesystem::path& file, std::uintmax_t keep_bytes, bool interior_air)
    : file_(file), interior_air_(interior_air) {
    std::error_code error;
    std::filesystem::resize_file(file, keep_bytes, error);
    if (error) throw otfluid::Error("cannot cut " + file_.string() + ": " + error.message());
    out_.open(file, std::ios::binary | std::ios::app);
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

namespace {

// The comma-separated cells of one metrics.csv line (no quoting: the file has none).
std::vector<std::string_view> comma_separated(std::string_view line) {
    std::vector<std::string_view> cells;
    for (std::size_t from = 0;;) {
        const std::size_t comma = line.find(',', from);
        cells.push_back(line.substr(from, comma == std::string_view::npos ? std::string_view::npos : comma - from));
        if (comma == std::string_view::npos) return cells;
        from = comma + 1;
    }
}

}  // namespace

MetricsPrefix read_metrics_prefix(const std::filesystem::path& file, long last_step, bool interior_air) {
    const std::string text = otfluid::read_text_file(file, "metrics file", otfluid::max_data_file_bytes);
    const std::string name = file.string();
    const std::string columns = MetricsFile::header(interior_air);
    const std::string expected = columns + "\n";
    if (text.compare(0, expected.size(), expected) != 0)
        throw otfluid::Error(name + ":1: not the header this version of otfluid writes for this scene (" + columns + ")");
    const std::vector<std::string_view> header = comma_separated(columns);
    const auto at = [&](std::string_view column) {
        return static_cast<std::size_t>(std::find(header.begin(), header.end(), column) - header.begin());
    };
    MetricsPrefix prefix;
    prefix.bytes = expected.size();
    std::size_t begin = expected.size();
    long previous = -1;
    for (int line = 2; begin < text.size(); ++line) {
        const std::size_t end = text.find('\n', begin);
        if (end == std::string::npos) break;   // a last line cut short by a killed run
        const std::string_view row_text(text.data() + begin, end - begin);
        const std::string where = name + ":" + std::to_string(line) + ": ";
        const std::vector<std::string_view> cells = comma_separated(row_text);
        if (cells.size() != header.size())
            throw otfluid::Error(where + "expected " + std::to_string(header.size()) + " cells, found " +
                                 std::to_string(cells.size()));
        // Only the columns a resumed run needs (the summary's totals) are read, by name.
        const auto number = [&](std::string_view column) {
            const std::string_view cell = cells[at(column)];
            double value = 0.0;
            const auto [stop, failure] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
            if (failure != std::errc{} || stop != cell.data() + cell.size() || !std::isfinite(value))
                throw otfluid::Error(where + "column \"" + std::string(column) + "\": \"" + std::string(cell) +
                                     "\" is not a finite number");
            return value;
        };
        // A whole number in [0, most], checked before it is converted.
        const auto whole = [&](std::string_view column, double most) {
            const double value = number(column);
            if (!(value >= 0.0 && value <= most && value == std::floor(value)))
                throw otfluid::Error(where + "column \"" + std::string(column) + "\": \"" +
                                     std::string(cells[at(column)]) + "\" is not a count");
            return value;
        };
        MetricsRow row;
        row.step = static_cast<long>(whole("step", 1e18));
        if (row.step <= previous)
            throw otfluid::Error(where + "step " + std::to_string(row.step) + " does not follow step " +
                                 std::to_string(previous));
        if (row.step > last_step) break;
        previous = row.step;
        const std::string solver(cells[at("solver")]);
        try {
            row.solver = otfluid::to_string(otfluid::parse_name<otfluid::OtMethod>(solver));
        } catch (const otfluid::Error&) {
            throw otfluid::Error(where + "column \"solver\": \"" + solver + "\" is not an OT method");
        }
        row.time = number("time");
        row.diagram_evaluations = static_cast<int>(whole("diagram_evaluations", 2147483647.0));
        row.max_relative_area_error = number("max_relative_area_error");
        row.profile.solve_ms = number("solve_ms");
        row.profile.integrate_ms = number("integrate_ms");
        row.profile.walls_ms = number("walls_ms");
        row.profile.predict_ms = number("predict_ms");
        row.substeps = static_cast<int>(whole("substeps", 2147483647.0));
        row.output_ms = number("output_ms");
        visit_solve_phases(row.profile.solve, [&](std::string_view name, double& ms) { ms = number("solve_" + std::string(name)); });
        prefix.rows.push_back(row);
        prefix.bytes = end + 1;
        begin = end + 1;
    }
    return prefix;
}

OutputSchedule::OutputSchedule(const otfluid::SceneDef& scene)
    : steps(scene.simulation.steps), frame_every(scene.output.frame_every), dump_every(scene.output.dump_every),
      pictures(scene.output.frames || scene.output.gif || scene.output.vtk) {}

bool OutputSchedule::draws(long step) const { return pictures && (step % frame_every == 0 || step == steps); }
bool OutputSchedule::dumps(long step) const { return (dump_every > 0 && step % dump_every == 0) || step == steps; }
int OutputSchedule::frames_before_end(long step) const {
    return pictures ? static_cast<int>(step / frame_every + 1) : 0;
}

void RunSummary::count(const MetricsRow& row) {
    ++metrics_rows;
    solver_evaluations += row.diagram_evaluations;
    max_relative_area_error = std::max(max_relative_area_error, row.max_relative_area_error);
    PhaseTotals& t = totals;
    t.solve_ms += row.profile.solve_ms;
    t.integrate_ms += row.profile.integrate_ms;
    t.walls_ms += row.profile.walls_ms;
    t.predict_ms += row.profile.predict_ms;
    t.output_ms += row.output_ms;
    t.solve += row.profile.solve;
}

void MetricsFile::append(const MetricsRow& row) {
    std::string line = std::to_string(row.step);
    for (const std::string& cell :
         {format_double(row.time), std::string(row.solver), std::to_string(row.diagram_evaluations),
          std::to_string(row.substeps), format_double(row.max_relative_area_error), format_double(row.fluid_volume),
          format_double(row.energies.kinetic), format_double(row.energies.potential),
          format_double(row.energies.spring), format_double(row.energies.total()), format_double(row.centre_of_mass.x),
          format_double(row.centre_of_mass.y), milliseconds(row.profile.solve_ms), milliseconds(row.profile.integrate_ms),
          milliseconds(row.profile.walls_ms), milliseconds(row.profile.predict_ms), milliseconds(row.output_ms)}) {
        line += ',';
        line += cell;
    }
    visit_solve_phases(row.profile.solve, [&](std::string_view, double ms) {
        line += ',';
        line += milliseconds(ms);
    });
    const otfluid::InteriorAirReport& air = row.interior_air;
    if (interior_air_)
        for (const std::string& cell : {std::to_string(air.isolated_cells), std::to_string(air.surface_cells),
                                    std::to_string(air.air_pockets), format_double(air.interior_air),
                                    format_double(air.fluid_fraction())}) {
        line += ',';
        line += cell;
    }
    line += '\n';
    // One write and a flush per line: a reader (or a run killed half-way) never sees half a row.
    out_ << line << std::flush;
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

std::string summary_json(const RunSummary& s) {
    const auto optional_string = [](JsonObject& o, std::string_view key, const std::optional<std::string>& text) {
        if (text) o.string(key, *text);
        else o.null(key);
    };
    JsonObject setup;
    setup.number("layout_ms", to_microsecond(s.setup.layout_ms))
        .number("settle_ms", to_microsecond(s.setup.settle_ms))
        .integer("settle_iterations", s.setup.settle_iterations);
    JsonObject timings;
    timings.number("solve_ms", to_microsecond(s.totals.solve_ms))
        .number("integrate_ms", to_microsecond(s.totals.integrate_ms))
        .number("walls_ms", to_microsecond(s.totals.walls_ms))
        .number("predict_ms", to_microsecond(s.totals.predict_ms))
        .number("output_ms", to_microsecond(s.totals.output_ms));
    visit_solve_phases(s.totals.solve, [&](std::string_view name, double ms) {
        timings.number("solve_" + std::string(name), to_microsecond(ms));
    });
    JsonObject outputs;
    outputs.string("folder", s.folder).string("scene", s.scene_file).string("metrics", s.metrics)
        .integer("metrics_rows", s.metrics_rows);
    optional_string(outputs, "frames", s.frames);
    outputs.integer("frame_count", s.frame_count);
    optional_string(outputs, "animation", s.gif);
    outputs.integer("animation_frames", s.gif_frames);
    optional_string(outputs, "vtk_series", s.vtk);
    outputs.integer("vtk_files", s.vtk_files).strings("state_dumps", s.dumps);
    optional_string(outputs, "final_state", s.final_state);

    JsonObject summary;
    summary.string("otfluid_version", otfluid::version_string)
        .string("scene", s.scene)
        .integer("particles", s.particles)
        .integer("steps_requested", s.steps_requested)
        .integer("steps_completed", s.steps_completed)
        .string("status", s.status == RunStatus::ok ? "ok" : s.status == RunStatus::failed ? "failed" : "interrupted");
    if (s.status != RunStatus::failed) summary.null("failure");
    else summary.string("failure", s.failure);
    optional_string(summary, "interrupted_by", s.interrupted_by);
    if (s.resumed_from) summary.integer("resumed_from_step", *s.resumed_from);
    else summary.null("resumed_from_step");
    if (s.warning.empty()) summary.null("warning");
    else summary.string("warning", s.warning);
    if (const auto& f = s.foaming)
        summary.object("foaming", JsonObject().number("threshold", f->threshold).number("pressure_scale", f->pressure_scale)
            .number("threshold_ratio", f->threshold_ratio).number("skin_cells", f->skin_cells).number("h_over_epsilon", f->h_over_epsilon)
            .number("epsilon_speed", f->epsilon_speed).number("omega_dt", f->omega_dt).number("cut_fraction", f->cut_fraction)
            .string("meaning", f->meaning()));
    summary.integer("exit_code", s.exit_code)
        .integer("threads", s.threads)
        .object("setup_ms", std::move(setup))
        .object("timings_ms", std::move(timings))
        .number("wall_time_s", std::round(s.wall_seconds * 1e6) / 1e6)
        .integer("solver_evaluations", s.solver_evaluations)
        .number("max_relative_area_error", s.max_relative_area_error)
        .object("outputs", std::move(outputs));
    return summary.text() + "\n";
}

Progress::Progress(long steps, bool quiet, long first)
    : steps_(steps), quiet_(quiet), terminal_(::isatty(STDERR_FILENO) == 1), first_(first), start_(Clock::now()) {
    while (next_tenth_ <= 10 && static_cast<double>(first_) * 10.0 >= static_cast<double>(next_tenth_) * static_cast<double>(steps_))
        ++next_tenth_;
}

void Progress::update(long step, double time, int evaluations, double max_relative_area_error) {
    if (quiet_ || steps_ <= 0) return;
    const auto now = Clock::now();
    const double fraction = static_cast<double>(step) / static_cast<double>(steps_);
    const std::string numbers = "step " + std::to_string(step) + "/" + std::to_string(steps_) + "  t=" +
                                otfluid::rounded_text(time, 4) + "  " + otfluid::count_text(evaluations, "diagram") +
                                "  area error " + otfluid::rounded_text(max_relative_area_error, 2);
    if (terminal_) {
        // At most ten redraws a second, and always the last one.
        if (drawn_ && step < steps_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
        last_draw_ = now;
        drawn_ = true;
        const double elapsed = std::chrono::duration<double>(now - start_).count();
        const double done = static_cast<double>(step - first_) / static_cast<double>(steps_);
        const std::string eta = step > first_ ? clock_text(elapsed * (1.0 - fraction) / done) : "?";
        constexpr int width = 24;
        const int filled = static_cast<int>(fraction * width);
        std::string bar(static_cast<std::size_t>(filled), '#');
        bar.resize(width, '.');
        std::cerr << "\r\033[K[" << bar << "] " << numbers << "  ETA " << eta << std::flush;
        return;
    }
    if (step == first_ || fraction * 10.0 < next_tenth_) return;
    while (fraction * 10.0 >= next_tenth_) ++next_tenth_;
    std::cerr << static_cast<int>(std::floor(fraction * 100.0)) << "%  " << numbers << "\n";
}

void Progress::finish() {
    if (terminal_ && drawn_) std::cerr << "\n";
    drawn_ = false;
}

}  // namespace otfluid_run
