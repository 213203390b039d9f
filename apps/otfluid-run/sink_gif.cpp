// animation.gif: the drawn frames streamed into one animated GIF (otfluid/render.hpp's GifWriter), which a
// resumed run continues from the earlier run's file or from the temporary file a killed run was writing.
#include <iostream>

#include "otfluid/files.hpp"
#include "output_sink.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;

class GifSink final : public OutputSink {
public:
    explicit GifSink(const SinkContext& context)
        : context_(context),
          delay_(otfluid::gif_delay_centiseconds(context.scene.simulation.dt, context.scene.output.frame_every)) {}

    // A writer that starts with the first frames of the earlier run's animation (the files of the earlier
    // run are left as they are: the writer has its own temporary file).
    void prepare_resume(const ResumePoint& point) override {
        if (!point.gif_source) return;
        const otfluid::ImageSize size = otfluid::image_size_of(context_.scene.box, context_.scene.output.image_size);
        const fs::path file = context_.folder / run_entry::gif;
        fs::path source = *point.gif_source;
        // The source may be a killed run's temporary file under this process's own temporary name.
        if (source == otfluid::temporary_path_for(file)) {
            std::string name = ".";
            name += run_entry::gif;
            name += ".tmp-source";
            const fs::path moved = context_.folder / name;
            fs::rename(source, moved);
            source = moved;
        }
        gif_ = std::make_unique<otfluid::GifWriter>(file, size.width, size.height, delay_,
                                                    otfluid::GifContinuation{source, point.frames});
    }

    bool needs_boundaries(long step) const override { return context_.schedule.draws(step); }

    void write(StepOutput& out, RunSummary&) override {
        if (!context_.schedule.draws(out.step())) return;
        const otfluid::Image& image = out.image();
        // Opened at the first frame of a new run, whose size the writer takes; the frames stream into it.
        if (!gif_) gif_ = std::make_unique<otfluid::GifWriter>(context_.folder / run_entry::gif, image.width, image.height, delay_);
        gif_->add_frame(image);
    }

    void finish(RunSummary& summary) override {
        if (!gif_) return;
        try {
            summary.gif_frames = gif_->frame_count();
            gif_->finish();
            summary.gif = run_entry::gif;
        } catch (const std::exception& e) {
            std::cerr << "otfluid-run: " << e.what() << "\n";
            summary.gif.reset();
            summary.gif_frames = 0;
        }
    }

    std::optional<std::string> written(const RunSummary& summary) const override {
        std::error_code error;
        if (!summary.gif || !fs::exists(context_.folder / run_entry::gif, error)) return std::nullopt;
        return std::string(run_entry::gif) + " (" + std::to_string(summary.gif_frames) + " frames)";
    }

private:
    const SinkContext& context_;
    int delay_ = 0;
    std::unique_ptr<otfluid::GifWriter> gif_;
};

}  // namespace

std::unique_ptr<OutputSink> make_gif_sink(const SinkContext& context) { return std::make_unique<GifSink>(context); }

}  // namespace otfluid_run
