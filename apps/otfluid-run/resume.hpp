// Resuming a run (`otfluid-run --resume DIR`): from the folder of a run that stopped (interrupted, killed,
// or finished and now asked for more steps), the state it goes on from and what of its files it keeps, so
// that its metrics, dumps, frames and animation end up as an uninterrupted run's would be.
//
// The resume point is the last state dump, state/step_K.csv (without one, the run starts over). A dump is
// written after the metrics row, frame and animation frame of its step (run_command.cpp), so whatever
// stopped the run, the files hold everything up to step K: each output sink (output_sink.hpp) keeps what
// it wrote up to step K and removes the rest (rows, frames, VTK cells; the animation goes on from its first
// frames, GifContinuation). Docs: docs/cli.md, "Resuming a run".
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/stepper.hpp"
#include "run_output.hpp"

namespace otfluid_run {

struct ResumePoint {
    long step = 0;                          // the step the run goes on from
    std::optional<otfluid::StateDump> dump; // that step's dump; empty: the run starts over
    std::string dump_name;                  // "state/step_00057.csv"
    std::optional<otfluid::StepperDef> stepper;
    MetricsPrefix metrics;                  // the rows kept, and where metrics.csv is cut
    int frames = 0;                         // frames kept, in frames/ and the animation
    std::optional<std::filesystem::path> gif_source;   // where the animation's first frames are

    bool from_dump() const { return dump.has_value(); }
};

// The scene of the run in `folder` (its scene.toml) with `overrides` (only simulation.steps may change).
// Throws otfluid::Error if the folder holds no run.
otfluid::SceneDef resumed_scene(const std::filesystem::path& folder, const std::vector<std::string>& overrides);

// Where the run in `folder`, with the (possibly longer) `scene`, goes on from. Throws otfluid::Error (bad
// input, exit 2) saying why the folder cannot be resumed: a failed run, a dump that does not read or does
// not belong to the scene, fewer steps than already done, rows, frames, VTK cells or animation frames missing.
ResumePoint find_resume_point(const std::filesystem::path& folder, const otfluid::SceneDef& scene);

}  // namespace otfluid_run
