// metrics.csv, summary.json and the progress report of a run.
#include "run_output.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "otfluid/atomic_file.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/version.hpp"

namespace otfluid_run {

namespace {

using otfluid::format_double;
using otfluid::quoted_string;

// Timings to the microsecond: more digits would only be noise.
std::string milliseconds(double ms) { return format_double(std::round(ms * 1000.0) / 1000.0); }

std::string json_optional(const std::optional<std::string>& text) { return text ? quoted_string(*text) : "null"; }

std::string duration_text(double seconds) {
    char text[32];
    const long s = std::lround(seconds);
    if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
    else if (s >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
    else std::snprintf(text, sizeof text, "%lds", s);
    return text;
}

}  // namespace

bool MetricsRow::finite() const {
    for (const double v : {time, max_relative_area_error, fluid_volume, energies.kinetic, energies.potential,
                           energies.spring, energies.total(), centre_of_mass.x, centre_of_mass.y, profile.solve_ms,
                           profile.integrate_ms, profile.walls_ms, output_ms})
        if (!std::isfinite(v)) return false;
    return true;
}

std::string MetricsFile::header() {
    return "step,time,solver,diagram_evaluations,max_relative_area_error,fluid_volume,kinetic_energy,"
           "potential_energy,spring_energy,total_energy,com_x,com_y,solve_ms,integrate_ms,walls_ms,output_ms";
}

MetricsFile::MetricsFile(const std::filesystem::path& file) : file_(file), out_(file, std::ios::binary | std::ios::trunc) {
    out_ << header() << '\n' << std::flush;
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

void MetricsFile::append(const MetricsRow& row) {
    std::string line = std::to_string(row.step);
    for (const std::string& cell :
         {format_double(row.time), std::string(row.solver), std::to_string(row.diagram_evaluations),
          format_double(row.max_relative_area_error), format_double(row.fluid_volume),
          format_double(row.energies.kinetic), format_double(row.energies.potential),
          format_double(row.energies.spring), format_double(row.energies.total()), format_double(row.centre_of_mass.x),
          format_double(row.centre_of_mass.y), milliseconds(row.profile.solve_ms), milliseconds(row.profile.integrate_ms),
          milliseconds(row.profile.walls_ms), milliseconds(row.output_ms)}) {
        line += ',';
        line += cell;
    }
    line += '\n';
    // One write and a flush per line: a reader (or a run killed half-way) never sees half a row.
    out_ << line << std::flush;
    if (!out_) throw otfluid::Error("cannot write " + file_.string());
}

otfluid::Vec2 centre_of_mass(const otfluid::Stepper& stepper) {
    const otfluid::State& state = stepper.state();
    const std::vector<double>& targets = stepper.def().target_areas;
    double mass = 0.0;
    otfluid::Vec2 moment;
    for (std::size_t i = 0; i < state.positions.size(); ++i) {
        const double m = stepper.density_of(i) * targets[i];
        mass += m;
        moment += m * state.positions[i];
    }
    return moment / mass;
}

std::string summary_json(const RunSummary& s) {
    std::string dumps = "[";
    for (std::size_t k = 0; k < s.dumps.size(); ++k) dumps += (k > 0 ? ", " : "") + quoted_string(s.dumps[k]);
    dumps += "]";
    std::string out = "{\n";
    const auto field = [&](std::string_view key, const std::string& value, bool last = false) {
        out += "  " + quoted_string(key) + ": " + value + (last ? "\n" : ",\n");
    };
    field("otfluid_version", quoted_string(otfluid::version_string));
    field("scene", quoted_string(s.scene));
    field("particles", std::to_string(s.particles));
    field("steps_requested", std::to_string(s.steps_requested));
    field("steps_completed", std::to_string(s.steps_completed));
    field("status", quoted_string(s.ok ? "ok" : "failed"));
    field("failure", s.ok ? "null" : quoted_string(s.failure));
    field("exit_code", std::to_string(s.exit_code));
    field("threads", std::to_string(s.threads));
    field("timings_ms", "{\"solve_ms\": " + milliseconds(s.totals.solve_ms) +
                            ", \"integrate_ms\": " + milliseconds(s.totals.integrate_ms) +
                            ", \"walls_ms\": " + milliseconds(s.totals.walls_ms) +
                            ", \"output_ms\": " + milliseconds(s.totals.output_ms) + "}");
    field("wall_time_s", format_double(std::round(s.wall_seconds * 1e6) / 1e6));
    field("solver_evaluations", std::to_string(s.solver_evaluations));
    field("max_relative_area_error", format_double(s.max_relative_area_error));
    std::string outputs = "{\n";
    const auto output = [&](std::string_view key, const std::string& value, bool last = false) {
        outputs += "    " + quoted_string(key) + ": " + value + (last ? "\n" : ",\n");
    };
    output("folder", quoted_string(s.folder));
    output("scene", quoted_string(s.scene_file));
    output("metrics", quoted_string(s.metrics));
    output("metrics_rows", std::to_string(s.metrics_rows));
    output("frames", json_optional(s.frames));
    output("frame_count", std::to_string(s.frame_count));
    output("animation", json_optional(s.gif));
    output("animation_frames", std::to_string(s.gif_frames));
    output("state_dumps", dumps);
    output("final_state", json_optional(s.final_state), true);
    outputs += "  }";
    field("outputs", outputs, true);
    return out + "}\n";
}

Progress::Progress(long steps, bool quiet)
    : steps_(steps), quiet_(quiet), terminal_(::isatty(STDERR_FILENO) == 1), start_(Clock::now()) {}

void Progress::update(long step, double time, int evaluations, double max_relative_area_error) {
    if (quiet_ || steps_ <= 0) return;
    const auto now = Clock::now();
    const double fraction = static_cast<double>(step) / static_cast<double>(steps_);
    char numbers[160];
    std::snprintf(numbers, sizeof numbers, "step %ld/%ld  t=%.4g  evaluations %d  area error %.2g", step, steps_, time,
                  evaluations, max_relative_area_error);
    if (terminal_) {
        // At most ten redraws a second, and always the last one.
        if (drawn_ && step < steps_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
        last_draw_ = now;
        drawn_ = true;
        const double elapsed = std::chrono::duration<double>(now - start_).count();
        const std::string eta = step > 0 ? duration_text(elapsed * (1.0 - fraction) / fraction) : "?";
        constexpr int width = 24;
        const int filled = static_cast<int>(fraction * width);
        std::string bar(static_cast<std::size_t>(filled), '#');
        bar.resize(width, '.');
        std::cerr << "\r\033[K[" << bar << "] " << numbers << "  ETA " << eta << std::flush;
        return;
    }
    if (step == 0 || fraction * 10.0 < next_tenth_) return;
    while (fraction * 10.0 >= next_tenth_) ++next_tenth_;
    std::cerr << static_cast<int>(std::floor(fraction * 100.0)) << "%  " << numbers << "\n";
}

void Progress::finish() {
    if (terminal_ && drawn_) std::cerr << "\n";
    drawn_ = false;
}

}  // namespace otfluid_run
