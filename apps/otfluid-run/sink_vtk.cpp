// ParaView's files under vtk/: each drawn step's cells (cells_NNNNN.vtp, series cells.pvd) and, with
// output.vtk_particles, its particles as a point cloud (particles_NNNNN.vtp, series particles.pvd), in
// output.vtk_encoding (otfluid/vtk.hpp). Each series is rewritten after every file, so an interrupted run's
// series lists every file it wrote.
#include <system_error>

#include "otfluid/diagnostics.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/vtk.hpp"
#include "output_sink.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;

// One series: its files' names, the .pvd, its entries in the summary, and how a step's file is written.
struct VtkSeries {
    const char* series;                                                  // inside vtk/
    std::string (*name_of)(long);
    std::vector<std::pair<long, fs::path>> (*files_of)(const fs::path&);
    std::optional<std::string> RunSummary::*summary_series;
    int RunSummary::*summary_files;
    bool cells = true;                                                   // false: the particles
};

class VtkSink final : public OutputSink {
public:
    VtkSink(const SinkContext& context, const VtkSeries& series)
        : context_(context), series_(series), obstacles_(otfluid::computed_obstacles(context.scene)) {}

    void open(RunSummary& summary) override {
        create_sink_folder(context_.folder / run_entry::vtk);
        summary.*series_.summary_series = series_name();
    }

    // Every file of the series up to the resumed step must be there (the cells are checked by
    // find_resume_point already).
    void prepare_resume(const ResumePoint& point) override {
        const auto files = series_.files_of(context_.folder);
        for (int k = 0; k < point.frames; ++k)
            if (static_cast<int>(files.size()) <= k || files[static_cast<std::size_t>(k)].first != k)
                throw otfluid::Error("--resume " + context_.folder.string() + ": " + run_entry::vtk + "/" +
                                     series_.name_of(k) + " is missing (the run at step " + std::to_string(point.step) +
                                     " drew " + std::to_string(point.frames) + " frames)");
    }

    // The kept files' series, as the earlier run wrote it (the drawn steps k and their times k dt), written
    // again at once; the files after them go.
    void resume(const ResumePoint& point, RunSummary& summary) override {
        summary.*series_.summary_series = series_name();
        remove_files_from(series_.files_of(context_.folder), point.frames);
        for (long k = 0; k <= point.step && static_cast<int>(steps_.size()) < point.frames; ++k)
            if (context_.schedule.draws(k))
                steps_.push_back({otfluid::rounded(static_cast<double>(k) * context_.scene.simulation.dt, 15),
                                  series_.name_of(static_cast<long>(steps_.size()))});
        write_series(summary);
    }

    bool needs_boundaries(long step) const override { return series_.cells && context_.schedule.draws(step); }

    void write(StepOutput& out, RunSummary& summary) override {
        if (!context_.schedule.draws(out.step())) return;
        const otfluid::State& state = out.state();
        const otfluid::OtResult& ot = out.solve();
        const std::vector<double> pressure = otfluid::site_pressures(ot.weights, context_.scene.simulation.epsilon);  // (S6)
        const std::string name = series_.name_of(static_cast<long>(steps_.size()));
        const fs::path file = context_.folder / run_entry::vtk / name;
        const otfluid::VtkEncoding encoding = context_.scene.output.vtk_encoding;
        if (series_.cells) {
            otfluid::VtkCellFields fields;
            fields.fluid = state.fluid;
            fields.weight = ot.weights;
            fields.pressure = pressure;
            fields.velocity = state.velocities;
            fields.obstacles = obstacles_;
            otfluid::write_vtk_polydata(file, ot.diagram, state.positions, fields, encoding);
        } else {
            otfluid::VtkPointFields fields;
            fields.fluid = state.fluid;
            fields.pressure = pressure;
            fields.velocity = state.velocities;
            otfluid::write_vtk_points(file, state.positions, fields, encoding);
        }
        steps_.push_back({otfluid::rounded(state.time, 15), name});
        write_series(summary);
    }

    std::optional<std::string> written(const RunSummary& summary) const override {
        std::error_code error;
        const int files = summary.*series_.summary_files;
        if (files == 0 || !fs::exists(context_.folder / run_entry::vtk, error)) return std::nullopt;
        return std::string(run_entry::vtk) + "/" + (series_.cells ? "" : series_.series) + " (" +
               std::to_string(files) + ")";
    }

private:
    std::string series_name() const { return std::string(run_entry::vtk) + "/" + series_.series; }

    void write_series(RunSummary& summary) {
        otfluid::write_file_atomically(context_.folder / run_entry::vtk / series_.series, otfluid::vtk_collection(steps_));
        summary.*series_.summary_files = static_cast<int>(steps_.size());
    }

    const SinkContext& context_;
    VtkSeries series_;
    std::vector<otfluid::Obstacle> obstacles_;   // the scene's: cells are drawn cut to the fluid domain
    std::vector<otfluid::VtkTimeStep> steps_;
};

}  // namespace

std::unique_ptr<OutputSink> make_vtk_sink(const SinkContext& context) {
    return std::make_unique<VtkSink>(context, VtkSeries{run_entry::vtk_series, vtk_cells_name, vtk_cell_files,
                                                        &RunSummary::vtk, &RunSummary::vtk_files, true});
}

std::unique_ptr<OutputSink> make_vtk_particle_sink(const SinkContext& context) {
    return std::make_unique<VtkSink>(context, VtkSeries{run_entry::vtk_particle_series, vtk_particles_name,
                                                        vtk_particle_files, &RunSummary::vtk_particles,
                                                        &RunSummary::vtk_particle_files, false});
}

}  // namespace otfluid_run
