// frames/frame_NNNNN.png: one PNG per drawn step, numbered from 0 (otfluid/render.hpp).
#include <system_error>

#include "otfluid/error.hpp"
#include "output_sink.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;

class PngSink final : public OutputSink {
public:
    explicit PngSink(const SinkContext& context) : context_(context) {}

    void open(RunSummary& summary) override {
        create_sink_folder(context_.folder / run_entry::frames);
        summary.frames = run_entry::frames;
    }

    // The frames of steps 0 … point.step are kept (find_resume_point checked they are there), later ones go.
    void resume(const ResumePoint& point, RunSummary& summary) override {
        summary.frames = run_entry::frames;
        remove_files_from(frame_files(context_.folder), point.frames);
        summary.frame_count = point.frames;
    }

    bool needs_boundaries(long step) const override { return context_.schedule.draws(step); }

    void write(StepOutput& out, RunSummary& summary) override {
        if (!context_.schedule.draws(out.step())) return;
        otfluid::write_png(out.image(), context_.folder / run_entry::frames / frame_name(summary.frame_count));
        ++summary.frame_count;
    }

    std::optional<std::string> written(const RunSummary& summary) const override {
        std::error_code error;
        if (summary.frame_count == 0 || !fs::exists(context_.folder / run_entry::frames, error)) return std::nullopt;
        return std::string(run_entry::frames) + "/ (" + std::to_string(summary.frame_count) + ")";
    }

private:
    const SinkContext& context_;
};

}  // namespace

std::unique_ptr<OutputSink> make_png_sink(const SinkContext& context) { return std::make_unique<PngSink>(context); }

}  // namespace otfluid_run
