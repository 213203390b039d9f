// metrics.csv: one row per step, the state at that step and the solve at it (run_output.hpp lists the
// columns), each line flushed as it is written. Rows with a non-finite value are left out.
#include <iostream>

#include "output_sink.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

class MetricsSink final : public OutputSink {
public:
    explicit MetricsSink(const SinkContext& context) : context_(context) {}

    void open(RunSummary&) override { file_.emplace(context_.folder / run_entry::metrics, context_.scene); }

    // The rows up to the resumed step are kept (find_resume_point read them), the rest cut off.
    void resume(const ResumePoint& point, RunSummary& summary) override {
        file_.emplace(context_.folder / run_entry::metrics, point.metrics.bytes, context_.scene);
        for (const MetricsRow& row : point.metrics.rows) summary.count(row);
    }

    // The interior air's columns and the wall-force probes read every solve's boundaries (which would otherwise
    // build each diagram again).
    bool needs_boundaries(long) const override {
        return (context_.scene.output.interior_air && context_.scene.free_surface()) ||
               otfluid::probes_need_boundaries(context_.scene.probes);
    }

    void write(StepOutput& out, RunSummary& summary) override {
        MetricsRow row = measure(out.stepper(), out.report(), context_.scene);
        row.output_ms = out.output_ms;
        out.recorded_output_ms = out.output_ms;
        if (!row.finite()) {
            std::cerr << "otfluid-run: metrics row " << row.step << " has non-finite values and is not written\n";
            return;
        }
        file_->append(row);
        summary.count(row);
    }

    std::optional<std::string> written(const RunSummary&) const override {
        std::error_code error;
        if (!std::filesystem::exists(context_.folder / run_entry::metrics, error)) return std::nullopt;
        return run_entry::metrics;
    }

private:
    const SinkContext& context_;
    std::optional<MetricsFile> file_;
};

}  // namespace

std::unique_ptr<OutputSink> make_metrics_sink(const SinkContext& context) {
    return std::make_unique<MetricsSink>(context);
}

}  // namespace otfluid_run
