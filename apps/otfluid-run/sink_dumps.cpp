// state/step_NNNNN.csv: the state dumps (otfluid/state_io.hpp), every output.dump_every steps, at the last
// step and where a run stops early. The sink comes last in a step, so a dump of step k means that every
// other file holds step k: `--resume` goes on from the last dump (resume.hpp).
#include <iostream>
#include <system_error>

#include "otfluid/state_io.hpp"
#include "output_sink.hpp"
#include "run_folder.hpp"

namespace otfluid_run {

namespace {

namespace fs = std::filesystem;

class DumpSink final : public OutputSink {
public:
    explicit DumpSink(const SinkContext& context) : context_(context) {}

    void open(RunSummary&) override { create_sink_folder(context_.folder / run_entry::state); }

    // A solve that did not converge is not dumped: a run resumed from it would start from a state its own
    // solve cannot reproduce.
    void write(StepOutput& out, RunSummary&) override {
        if (context_.schedule.dumps(out.step()) && out.solve().converged()) dump(out.stepper());
    }

    // The last good state (or the initial state whose solve failed), unless it is dumped already or has
    // non-finite values.
    void stopped(const otfluid::Stepper* stepper, RunSummary&) override {
        if (!stepper || dumped_step_ == stepper->state().step) return;
        if (!otfluid::make_state_dump(*stepper).complete_and_finite()) {
            std::cerr << "otfluid-run: no state with a finite solve to dump\n";
            return;
        }
        try {
            dump(*stepper);
        } catch (const std::exception& e) {
            std::cerr << "otfluid-run: " << e.what() << "\n";
        }
    }

    void finish(RunSummary& summary) override {
        tidy(summary);
        summary.dumps.clear();
        summary.final_state.reset();
        for (const auto& [step, file] : state_dumps(context_.folder)) {
            const std::string name = std::string(run_entry::state) + "/" + file.filename().string();
            summary.dumps.push_back(name);
            if (step == summary.steps_completed) summary.final_state = name;
        }
    }

    std::optional<std::string> written(const RunSummary& summary) const override {
        if (summary.status == RunStatus::interrupted && summary.final_state) return *summary.final_state;
        if (!summary.dumps.empty()) return std::string(run_entry::state) + "/";
        return std::nullopt;
    }

private:
    void dump(const otfluid::Stepper& stepper) {
        const long step = stepper.state().step;
        otfluid::write_state_dump(context_.folder / run_entry::state / otfluid::state_dump_name(step),
                                  otfluid::make_state_dump(stepper));
        dumped_step_ = step;
    }

    // Dumps this run's schedule would not have written (the final state of an earlier, shorter or
    // interrupted run) are removed once a later dump exists: the folder then holds what an uninterrupted
    // run would, plus the final state.
    void tidy(const RunSummary& summary) const {
        const auto dumps = state_dumps(context_.folder);
        if (dumps.empty() || dumps.back().first != summary.steps_completed) return;
        for (const auto& [step, file] : dumps) {
            if (step == dumps.back().first || context_.schedule.dumps(step)) continue;
            std::error_code error;
            fs::remove(file, error);
        }
    }

    const SinkContext& context_;
    long dumped_step_ = -1;
};

}  // namespace

std::unique_ptr<OutputSink> make_dump_sink(const SinkContext& context) { return std::make_unique<DumpSink>(context); }

}  // namespace otfluid_run
