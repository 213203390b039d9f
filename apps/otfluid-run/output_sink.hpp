// The outputs of a run, one sink per format: PNG frames, the GIF animation, VTK cells, metrics.csv and the
// state dumps (a file each, sink_*.cpp). SceneRun (run_command.cpp) is the loop over them: it opens or
// continues them, hands each the state of every step, stops them and asks each for its part of summary.json.
// A new format is its writer (libotfluid/io), one sink, one line in make_output_sinks, docs and tests.
//
// The order of the sinks is the order of the writes within a step, and the state dump comes last: a dump of
// step k means that every other file holds step k, which is what `--resume` relies on (resume.hpp).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/stepper.hpp"
#include "resume.hpp"
#include "run_output.hpp"

namespace otfluid_run {

// What every sink of one run shares: the scene, the folder and which steps are drawn and dumped.
struct SinkContext {
    const otfluid::SceneDef& scene;
    std::filesystem::path folder;
    OutputSchedule schedule;
    otfluid::RenderDef render;   // the frames' look, fixed for the run
};

// The state at one step and the solve at it, with the report of the step (or initial solve) that made it.
// The frame is rendered once, by the first sink that asks, for all of them.
class StepOutput {
public:
    StepOutput(const SinkContext& context, const otfluid::Stepper& stepper, const otfluid::StepReport& report)
        : context_(context), stepper_(stepper), report_(report) {}

    const otfluid::Stepper& stepper() const { return stepper_; }
    const otfluid::State& state() const { return stepper_.state(); }
    const otfluid::OtResult& solve() const { return stepper_.solve(); }
    const otfluid::StepReport& report() const { return report_; }
    long step() const { return stepper_.state().step; }
    const otfluid::Image& image();

    // Milliseconds the sinks spent on this step so far, and how much of it a metrics row already holds (the
    // loop adds the rest to the summary's output time).
    double output_ms = 0.0;
    double recorded_output_ms = 0.0;

private:
    const SinkContext& context_;
    const otfluid::Stepper& stepper_;
    const otfluid::StepReport& report_;
    std::optional<otfluid::Image> image_;
};

class OutputSink {
public:
    virtual ~OutputSink() = default;
    // A new run: create the sink's files or folder in an emptied run folder. Throws otfluid::Error.
    virtual void open(RunSummary&) {}
    // A resumed run, before anything is written: read what the sink goes on from, changing none of the
    // run's files, so that an error (otfluid::Error: exit 2) leaves the folder as it was.
    virtual void prepare_resume(const ResumePoint&) {}
    // Then: keep what the earlier run wrote up to point.step, remove the rest (truncate after step k) and go
    // on from there. Throws otfluid::Error.
    virtual void resume(const ResumePoint&, RunSummary&) {}
    // Whether the solve at step k must keep its cells' boundaries for this sink.
    virtual bool needs_boundaries(long /*step*/) const { return false; }
    // The state at a step, after the sinks before it. Throws otfluid::Error.
    virtual void write(StepOutput& out, RunSummary& summary) = 0;
    // The run stops early (failed or interrupted) with `stepper` at its last good state, if there is one.
    virtual void stopped(const otfluid::Stepper*, RunSummary&) {}
    // The run is over: complete the files and fill this sink's part of the summary. Never throws: a sink that
    // cannot finish says so on stderr and leaves its entry out of the summary.
    virtual void finish(RunSummary&) {}
    // The last line of the run names the sink's files found in the folder: "frames/ (12)".
    virtual std::optional<std::string> written(const RunSummary&) const { return std::nullopt; }
};

// The sinks a scene asks for, in the order of the writes within a step (the state dumps last).
std::vector<std::unique_ptr<OutputSink>> make_output_sinks(const SinkContext& context);

// The sinks, one per file (sink_*.cpp).
std::unique_ptr<OutputSink> make_png_sink(const SinkContext& context);
std::unique_ptr<OutputSink> make_gif_sink(const SinkContext& context);
std::unique_ptr<OutputSink> make_vtk_sink(const SinkContext& context);
std::unique_ptr<OutputSink> make_vtk_particle_sink(const SinkContext& context);
std::unique_ptr<OutputSink> make_metrics_sink(const SinkContext& context);
std::unique_ptr<OutputSink> make_dump_sink(const SinkContext& context);

// Creates a folder a sink writes into. Throws otfluid::Error.
void create_sink_folder(const std::filesystem::path& folder);
// Removes the numbered files (frame_files, vtk_cell_files) from index `first` on: what a resumed run writes
// again. Throws otfluid::Error.
void remove_files_from(const std::vector<std::pair<long, std::filesystem::path>>& files, long first);

}  // namespace otfluid_run
