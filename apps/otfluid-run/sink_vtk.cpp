// vtk/cells_NNNNN.vtp and the series vtk/cells.pvd: each drawn step's cells for ParaView (otfluid/vtk.hpp).
// The series is rewritten after every file, so an interrupted run's series lists every file it wrote.
#include <system_error>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"
#include "otfluid/vtk.hpp"
#include "output_sink.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;

class VtkSink final : public OutputSink {
public:
    explicit VtkSink(const SinkContext& context) : context_(context) {}

    void open(RunSummary& summary) override {
        create_sink_folder(context_.folder / run_entry::vtk);
        summary.vtk = series_name();
    }

    // The kept files' series, as the earlier run wrote it (the drawn steps k and their times k dt), written
    // again at once; the files after them go.
    void resume(const ResumePoint& point, RunSummary& summary) override {
        summary.vtk = series_name();
        remove_files_from(vtk_cell_files(context_.folder), point.frames);
        for (long k = 0; k <= point.step && static_cast<int>(steps_.size()) < point.frames; ++k)
            if (context_.schedule.draws(k))
                steps_.push_back({otfluid::rounded(static_cast<double>(k) * context_.scene.simulation.dt, 15),
                                  vtk_cells_name(static_cast<long>(steps_.size()))});
        write_series(summary);
    }

    bool needs_boundaries(long step) const override { return context_.schedule.draws(step); }

    // Pressure: p_i = w_i / (2ε²), docs/math.md (S6).
    void write(StepOutput& out, RunSummary& summary) override {
        if (!context_.schedule.draws(out.step())) return;
        const otfluid::State& state = out.state();
        const otfluid::OtResult& ot = out.solve();
        const double epsilon = context_.scene.simulation.epsilon;
        const double to_pressure = 0.5 / (epsilon * epsilon);
        std::vector<double> pressure(ot.weights.size());
        for (std::size_t i = 0; i < pressure.size(); ++i) pressure[i] = to_pressure * ot.weights[i];
        otfluid::VtkCellFields fields;
        fields.fluid = state.fluid;
        fields.weight = ot.weights;
        fields.pressure = pressure;
        fields.velocity = state.velocities;
        const std::string name = vtk_cells_name(static_cast<long>(steps_.size()));
        otfluid::write_vtk_polydata(context_.folder / run_entry::vtk / name, ot.diagram, state.positions, fields);
        steps_.push_back({otfluid::rounded(state.time, 15), name});
        write_series(summary);
    }

    std::optional<std::string> written(const RunSummary& summary) const override {
        std::error_code error;
        if (summary.vtk_files == 0 || !fs::exists(context_.folder / run_entry::vtk, error)) return std::nullopt;
        return std::string(run_entry::vtk) + "/ (" + std::to_string(summary.vtk_files) + ")";
    }

private:
    static std::string series_name() { return std::string(run_entry::vtk) + "/" + run_entry::vtk_series; }

    void write_series(RunSummary& summary) {
        otfluid::write_file_atomically(context_.folder / run_entry::vtk / run_entry::vtk_series,
                                       otfluid::vtk_collection(steps_));
        summary.vtk_files = static_cast<int>(steps_.size());
    }

    const SinkContext& context_;
    std::vector<otfluid::VtkTimeStep> steps_;
};

}  // namespace

std::unique_ptr<OutputSink> make_vtk_sink(const SinkContext& context) { return std::make_unique<VtkSink>(context); }

}  // namespace otfluid_run
