// metrics.csv, summary.json and the progress report of a run.
#include "run_output.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <system_error>
#include <type_traits>

#include "json_writer.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/version.hpp"

namespace otfluid_run {

namespace {

using otfluid::format_double;

// Timings to the microsecond: more digits would only be noise.
double to_microsecond(double ms) { return std::round(ms * 1000.0) / 1000.0; }

// A time in milliseconds, written to the microsecond.
struct Milliseconds {
    double value = 0.0;
};

// Every column of a metrics row with its value, in order: the one list that the header, the lines and the
// finiteness check share (docs/cli.md describes each column).
template <class Visitor>
void visit_metrics_columns(const MetricsRow& row, const MetricsColumns& columns, Visitor&& v) {
    v("step", row.step);
    v("time", row.time);
    v("solver", row.solver);
    v("diagram_evaluations", row.diagram_evaluations);
    v("substeps", row.substeps);
    v("rejected_substeps", row.profile.rejected_substeps);
    v("max_relative_move", row.profile.max_relative_move);
    v("max_relative_area_error", row.max_relative_area_error);
    v("fluid_volume", row.fluid_volume);
    v("kinetic_energy", row.energies.kinetic);
    v("potential_energy", row.energies.potential);
    v("spring_energy", row.energies.spring);
    v("total_energy", row.energies.total());
    v("com_x", row.centre_of_mass.x);
    v("com_y", row.centre_of_mass.y);
    v("solve_ms", Milliseconds{row.profile.solve_ms});
    v("integrate_ms", Milliseconds{row.profile.integrate_ms});
    v("walls_ms", Milliseconds{row.profile.walls_ms});
    v("predict_ms", Milliseconds{row.profile.predict_ms});
    v("output_ms", Milliseconds{row.output_ms});
    otfluid::visit_ot_profile_phases([&](std::string_view name, auto member) {
        v("solve_" + std::string(name), Milliseconds{row.profile.solve.*member});
    });
    if (columns.interior_air) {
        const otfluid::InteriorAirReport& air = row.interior_air;
        v("isolated_cells", air.isolated_cells);
        v("surface_cells", air.surface_cells);
        v("air_pockets", air.air_pockets);
        v("interior_air", air.interior_air);
        v("fluid_fraction", air.fluid_fraction());
    }
    if (columns.surface) v("surface_energy", row.energies.surface);
    for (std::size_t k = 0; k < columns.extra.size(); ++k)
        v(columns.extra[k], k < row.extra.size() ? row.extra[k] : 0.0);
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
    MetricsColumns every{.interior_air = true, .surface = true, .extra = {}};
    every.extra.resize(extra.size());
    visit_metrics_columns(*this, every, [&](std::string_view, const auto& value) {
        using Value = std::remove_cvref_t<decltype(value)>;
        if constexpr (std::is_same_v<Value, double>) all = all && std::isfinite(value);
        else if constexpr (std::is_same_v<Value, Milliseconds>) all = all && std::isfinite(value.value);
    });
    return all;
}

MetricsColumns metrics_columns(const otfluid::SceneDef& scene) {
    MetricsColumns columns;
    columns.interior_air = scene.output.interior_air;
    for (const otfluid::FluidDef& fluid : scene.fluids) columns.surface = columns.surface || fluid.surface_tension > 0.0;
    columns.extra = otfluid::probe_columns(scene.probes);   // [[probe]] (otfluid/probes.hpp)
    return columns;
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
    if (!scene.probes.empty() && ot.diagram.cells.size() == stepper.state().positions.size())
        row.extra = otfluid::probe_values(scene.probes, stepper.def(), stepper.state(), ot);
    return row;
}

std::string MetricsFile::header(const MetricsColumns& columns) {
    otfluid::CsvWriter csv;
    visit_metrics_columns(MetricsRow{}, columns, [&](std::string_view name, const auto&) { csv.cell(name); });
    return csv.take();
}

MetricsFile::MetricsFile(const std::filesystem::path& file, const otfluid::SceneDef& scene)
    : file_(file), columns_(metrics_columns(scene)), out_(file, std::ios::binary | std::ios::trunc) {
    out_ << header(columns_) << '\n' << std::flush;
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

MetricsFile::MetricsFile(const std::filesystem::path& file, std::uintmax_t keep_bytes, const otfluid::SceneDef& scene)
    : file_(file), columns_(metrics_columns(scene)) {
    std::error_code error;
    std::filesystem::resize_file(file, keep_bytes, error);
    if (error) throw otfluid::Error("cannot cut " + file_.string() + ": " + error.message());
    out_.open(file, std::ios::binary | std::ios::app);
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

void MetricsFile::append(const MetricsRow& row) {
    otfluid::CsvWriter csv;
    visit_metrics_columns(row, columns_, [&](std::string_view, const auto& value) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(value)>, Milliseconds>) csv.cell(to_microsecond(value.value));
        else csv.cell(value);
    });
    csv.end_line();
    // One write and a flush per line: a reader (or a run killed half-way) never sees half a row.
    out_ << csv.text() << std::flush;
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

MetricsPrefix read_metrics_prefix(const std::filesystem::path& file, long last_step, const otfluid::SceneDef& scene) {
    const std::string text = otfluid::read_text_file(file, "metrics file", otfluid::max_data_file_bytes);
    const std::string name = file.string();
    const std::string columns = MetricsFile::header(metrics_columns(scene));
    const std::string expected = columns + "\n";
    if (text.compare(0, expected.size(), expected) != 0)
        throw otfluid::Error(name + ":1: not the header this version of otfluid writes for this scene (" + columns + ")");
    const std::vector<std::string_view> header = comma_separated(columns);
    const auto at = [&](std::string_view column) {
        return static_cast<std::size_t>(std::find(header.begin(), header.end(), column) - header.begin());
    };
    // A cell as found, cut for the message: an edited file may hold anything.
    const auto shown = [](std::string_view cell) {
        constexpr std::size_t most = 40;
        return "\"" + std::string(cell.substr(0, most)) + (cell.size() > most ? "…" : "") + "\"";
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
        const auto parse = [&](std::size_t c) {
            const std::string_view cell = cells[c];
            double value = 0.0;
            const auto [stop, failure] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
            if (failure != std::errc{} || stop != cell.data() + cell.size() || !std::isfinite(value))
                throw otfluid::Error(where + "column \"" + std::string(header[c]) + "\": " + shown(cell) +
                                     " is not a finite number");
            return value;
        };
        const auto number = [&](std::string_view column) { return parse(at(column)); };
        // A whole number in [0, most], checked before it is converted.
        const auto whole = [&](std::string_view column, double most) {
            const double value = number(column);
            if (!(value >= 0.0 && value <= most && value == std::floor(value)))
                throw otfluid::Error(where + "column \"" + std::string(column) + "\": " + shown(cells[at(column)]) +
                                     " is not a count");
            return value;
        };
        MetricsRow row;
        row.step = static_cast<long>(whole("step", 1e18));
        if (row.step <= previous)
            throw otfluid::Error(where + "step " + std::to_string(row.step) + " does not follow step " +
                                 std::to_string(previous));
        if (row.step > last_step) break;
        previous = row.step;
        // Every cell is checked, not only those the summary's totals read: a row edited by hand is refused
        // rather than carried into the resumed run's file.
        for (std::size_t c = 0; c < header.size(); ++c)
            if (header[c] != "solver") (void)parse(c);
        const std::string_view solver = cells[at("solver")];
        try {
            row.solver = otfluid::to_string(otfluid::parse_name<otfluid::OtMethod>(std::string(solver)));
        } catch (const otfluid::Error&) {
            throw otfluid::Error(where + "column \"solver\": " + shown(solver) + " is not an OT method");
        }
        row.time = number("time");
        row.diagram_evaluations = static_cast<int>(whole("diagram_evaluations", 2147483647.0));
        row.max_relative_area_error = number("max_relative_area_error");
        row.profile.solve_ms = number("solve_ms");
        row.profile.integrate_ms = number("integrate_ms");
        row.profile.walls_ms = number("walls_ms");
        row.profile.predict_ms = number("predict_ms");
        row.substeps = static_cast<int>(whole("substeps", 2147483647.0));
        row.profile.substeps = row.substeps;
        row.profile.rejected_substeps = static_cast<int>(whole("rejected_substeps", 2147483647.0));
        row.profile.max_relative_move = number("max_relative_move");
        row.output_ms = number("output_ms");
        otfluid::visit_ot_profile_phases([&](std::string_view phase, auto member) {
            row.profile.solve.*member = number("solve_" + std::string(phase));
        });
        prefix.rows.push_back(row);
        prefix.bytes = end + 1;
        begin = end + 1;
    }
    return prefix;
}

OutputSchedule::OutputSchedule(const otfluid::SceneDef& scene)
    : steps(scene.simulation.steps), frame_every(scene.output.frame_every), dump_every(scene.output.dump_every),
      pictures(scene.output.frames || scene.output.gif || scene.output.vtk || scene.output.vtk_particles) {}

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
    otfluid::visit_ot_profile_phases([&](std::string_view name, auto member) {
        timings.number("solve_" + std::string(name), to_microsecond(s.totals.solve.*member));
    });
    JsonObject outputs;
    outputs.string("folder", s.folder).string("scene", s.scene_file).string("metrics", s.metrics)
        .integer("metrics_rows", s.metrics_rows);
    optional_string(outputs, "frames", s.frames);
    outputs.integer("frame_count", s.frame_count);
    optional_string(outputs, "animation", s.gif);
    outputs.integer("animation_frames", s.gif_frames);
    optional_string(outputs, "vtk_series", s.vtk);
    outputs.integer("vtk_files", s.vtk_files);
    // Only in a run that writes them: the summaries of other runs stay as they were.
    if (s.vtk_particles) outputs.string("vtk_particle_series", *s.vtk_particles).integer("vtk_particle_files", s.vtk_particle_files);
    outputs.strings("state_dumps", s.dumps);
    optional_string(outputs, "final_state", s.final_state);

    JsonObject summary;
    summary.string("otfluid_version", otfluid::version_string)
        .string("scene", s.scene)
        .integer("particles", s.particles)
        .integer("steps_requested", s.steps_requested)
        .integer("steps_completed", s.steps_completed)
        .string("status", s.status == RunStatus::ok ? "ok" : s.status == RunStatus::failed ? "failed" : "interrupted");
    if (s.status != RunStatus::failed) summary.null("failure");
    else summary.string("failure", s.failure).boolean("resumable", s.resumable);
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
