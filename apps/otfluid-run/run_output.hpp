// What a run writes besides pictures and dumps: metrics.csv (one line per step, flushed as it goes),
// summary.json (once, at the end) and the progress report on stderr. Formats: docs/cli.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/diagnostics.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/stepper.hpp"

namespace otfluid_run {

// Row k: the state at step k and the solve at it, with the timings of the step that led to it (the
// integration and walls of row 0 are 0: nothing led to it).
struct MetricsRow {
    long step = 0;
    double time = 0.0;
    std::string_view solver;          // "newton" / "lbfgs"
    int diagram_evaluations = 0;      // by all the solves of the step (its sub-steps)
    int substeps = 1;                 // solves the step made (docs/math.md, (S5))
    double max_relative_area_error = 0.0;
    double fluid_volume = 0.0;        // Σ cell areas
    otfluid::Energies energies;
    otfluid::Vec2 centre_of_mass;     // weighted by the masses ρ_i λ_i
    otfluid::StepProfile profile;
    double output_ms = 0.0;           // frame and dump of this step
    otfluid::InteriorAirReport interior_air;  // the interior-air columns (docs/cli.md): air opened inside the fluid
    std::vector<double> extra;        // the values of MetricsColumns::extra, in order

    bool finite() const;              // only finite rows are written
};

// Which columns a scene's metrics.csv has besides the fixed ones: the interior air's (output.interior_air),
// then extra columns of plain numbers (a new measurement adds its names here and its values to
// MetricsRow::extra in measure()).
struct MetricsColumns {
    bool interior_air = false;
    bool surface = false;             // surface_energy: a fluid has surface tension (docs/math.md, (C1))
    std::vector<std::string> extra;
};
MetricsColumns metrics_columns(const otfluid::SceneDef& scene);

// The row of the stepper's current state, from the report of the step (or initial solve) that made it.
MetricsRow measure(const otfluid::Stepper& stepper, const otfluid::StepReport& report, const otfluid::SceneDef& scene);

// The interior air of the stepper's current solve (otfluid/diagnostics.hpp), whose diagram must have kept
// its boundaries (a run with output.interior_air keeps them at every step). Zero counts and a fluid fraction of 1 without a free surface.
otfluid::InteriorAirReport measure_interior_air(const otfluid::Stepper& stepper);

// metrics.csv: the header when opened, then one complete, flushed line per append. Throws otfluid::Error.
class MetricsFile {
public:
    MetricsFile(const std::filesystem::path& file, const otfluid::SceneDef& scene);
    // An existing file cut to its first `keep_bytes` (the header and the rows a resumed run keeps), then
    // appended to.
    MetricsFile(const std::filesystem::path& file, std::uintmax_t keep_bytes, const otfluid::SceneDef& scene);
    void append(const MetricsRow& row);
    static std::string header(const MetricsColumns& columns);

private:
    std::filesystem::path file_;
    MetricsColumns columns_;
    std::ofstream out_;
};

// The rows of an existing metrics.csv up to step `last_step`, and the bytes they take with the header
// (where a resumed run cuts the file). Rows after it, and a last line cut short by a killed run, are
// not read. Throws otfluid::Error naming the file, line and column if the header is not this version's for
// the scene, or a row before `last_step` is malformed (a cell that is not a finite number, in any column but
// the solver's) or out of order.
struct MetricsPrefix {
    std::vector<MetricsRow> rows;
    std::uintmax_t bytes = 0;
};
MetricsPrefix read_metrics_prefix(const std::filesystem::path& file, long last_step, const otfluid::SceneDef& scene);

// Which steps get a frame and a dump: a frame every frame_every steps and at the last step, a dump every
// dump_every steps (none with 0) and at the last step.
struct OutputSchedule {
    long steps = 0;
    int frame_every = 1;
    int dump_every = 0;
    bool pictures = true;             // frames, the GIF, the VTK cells or particles are written

    explicit OutputSchedule(const otfluid::SceneDef& scene);
    bool draws(long step) const;
    bool dumps(long step) const;
    // The frames drawn at steps 0 … step, for step < steps (those a run resumed there keeps).
    int frames_before_end(long step) const;
};

// Sums over the metrics rows written, in milliseconds.
struct PhaseTotals {
    double solve_ms = 0.0;
    double integrate_ms = 0.0;
    double walls_ms = 0.0;
    double predict_ms = 0.0;
    double output_ms = 0.0;
    otfluid::OtProfile solve;
};

// How a run ended: summary.json's "status".
enum class RunStatus { ok, failed, interrupted };

// summary.json. Paths are relative to the output folder; empty optional: not written.
struct RunSummary {
    std::string scene;
    long particles = 0;
    long steps_requested = 0;
    long steps_completed = 0;         // the last state written is the one at step steps_completed
    RunStatus status = RunStatus::ok;
    std::string failure;              // empty unless failed
    bool resumable = false;           // failed writing the output (a full disk), not in a step: --resume may go on
    std::optional<std::string> interrupted_by;   // "SIGINT" / "SIGTERM"
    std::optional<long> resumed_from;            // the step a resumed run went on from
    std::string warning;              // e.g. from the set-up; empty when none
    std::optional<otfluid::FoamingRegime> foaming;   // at the first state solved (docs/math.md (A4))
    int exit_code = 0;
    int threads = 1;
    otfluid::SetupReport setup;
    PhaseTotals totals;
    double wall_seconds = 0.0;        // the whole run, set-up included
    long solver_evaluations = 0;      // diagrams built over the run (the set-up's settling apart)
    double max_relative_area_error = 0.0;   // over the rows written
    std::string folder;               // the output folder as given
    std::optional<std::string> frames;      // "frames" with the number of PNGs
    int frame_count = 0;
    std::optional<std::string> gif;
    int gif_frames = 0;
    std::optional<std::string> vtk;         // the .pvd series
    int vtk_files = 0;
    std::optional<std::string> vtk_particles;   // the particles' .pvd series (output.vtk_particles)
    int vtk_particle_files = 0;
    std::string metrics = "metrics.csv";
    long metrics_rows = 0;
    std::string scene_file = "scene.toml";
    std::vector<std::string> dumps;   // in step order
    std::optional<std::string> final_state;

    bool ok() const { return status == RunStatus::ok; }
    // Adds a metrics row written to the totals, the error and the evaluations.
    void count(const MetricsRow& row);
};
std::string summary_json(const RunSummary& summary);

// The progress report on stderr: a redrawn bar when stderr is a terminal, a plain line every ~10% of the
// steps otherwise, nothing with quiet.
class Progress {
public:
    // `first` is the step the run starts from (0, or the step a resumed run goes on from).
    Progress(long steps, bool quiet, long first = 0);
    // After the state at `step` was processed.
    void update(long step, double time, int evaluations, double max_relative_area_error);
    void finish();   // ends the bar's line

private:
    using Clock = std::chrono::steady_clock;
    long steps_ = 0;
    bool quiet_ = false;
    bool terminal_ = false;
    bool drawn_ = false;
    long first_ = 0;
    int next_tenth_ = 1;
    Clock::time_point start_;
    Clock::time_point last_draw_;
};

// "1.23 s", "45 ms": a duration for people.
std::string duration_text(double milliseconds);

}  // namespace otfluid_run
