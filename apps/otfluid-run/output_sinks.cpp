// The registration of a run's sinks, and what they share: the frame rendered once per drawn step.
#include <system_error>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "output_sink.hpp"

namespace otfluid_run {

const otfluid::Image& StepOutput::image() {
    if (!image_) {
        const otfluid::State& s = state();
        std::vector<double> speed;
        if (context_.render.shade_by_speed)
            for (const otfluid::Vec2& v : s.velocities) speed.push_back(otfluid::norm(v));
        otfluid::RenderDef def = context_.render;
        def.label = "t = " + otfluid::rounded_text(s.time, 4) + " s   step " + std::to_string(s.step);
        image_ = otfluid::render_diagram(solve().diagram, context_.scene.box, s.positions, s.fluid, speed, def);
    }
    return *image_;
}

std::vector<std::unique_ptr<OutputSink>> make_output_sinks(const SinkContext& context) {
    const otfluid::OutputDef& output = context.scene.output;
    std::vector<std::unique_ptr<OutputSink>> sinks;
    if (output.frames) sinks.push_back(make_png_sink(context));
    if (output.gif) sinks.push_back(make_gif_sink(context));
    if (output.vtk) sinks.push_back(make_vtk_sink(context));
    if (output.vtk_particles) sinks.push_back(make_vtk_particle_sink(context));
    sinks.push_back(make_metrics_sink(context));
    sinks.push_back(make_dump_sink(context));   // last: a dump implies everything before it
    return sinks;
}

void create_sink_folder(const std::filesystem::path& folder) {
    std::error_code error;
    std::filesystem::create_directories(folder, error);
    if (error) throw otfluid::Error("cannot create " + folder.string() + ": " + error.message());
}

void remove_files_from(const std::vector<std::pair<long, std::filesystem::path>>& files, long first) {
    for (const auto& [index, file] : files) {
        if (index < first) continue;
        std::error_code error;
        std::filesystem::remove(file, error);
        if (error) throw otfluid::Error("cannot remove " + file.string() + ": " + error.message());
    }
}

}  // namespace otfluid_run
