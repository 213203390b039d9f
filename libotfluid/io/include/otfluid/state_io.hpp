// State dumps: the full state of a run at one step, with the OT solve at it, as a CSV file that reads back
// bit for bit (doubles in shortest round-trip form). otfluid-run writes them under state/ and resumes a run
// from the last one (docs/cli.md, "Resuming a run"); an analysis script reads them. Format: docs/cli.md,
// "state/step_NNNNN.csv".
//
//   # free_surface=true                             (only with a free surface; the air weight is 0)
//   # step=42
//   # time=0.105
//   id,fluid,x,y,vx,vy,weight,area,centroid_x,centroid_y,target_area
//   0,0,0.25,0.125,0,-0.5,0.0031,0.0049,0.251,0.127,0.0049
//
// Everything in otfluid::State is dumped (the fields of visit_state_fields, stepper.hpp): together with the
// scene, that is all the next step depends on. The solve at the state is not needed to go on, since a solve
// started from its own weights returns them and the same diagram bit for bit; its areas and centroids are
// in the dump for analysis and as a check.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/stepper.hpp"

namespace otfluid {

// One row per particle, by particle index. `state` is x_k, v_k, the fluid indices, the weights of the
// solve at x_k, and step k with its time; areas and centroids are that solve's cells; target_areas are
// the λ_i of the run.
struct StateDump {
    State state;
    std::vector<double> areas;
    std::vector<Vec2> centroids;
    std::vector<double> target_areas;
    bool free_surface = false;            // written as the "# free_surface=true" line

    std::size_t size() const { return state.positions.size(); }
    // Every per-particle column has size() entries and every value is finite: only such a dump is written.
    bool complete_and_finite() const;
};

// The dump of the stepper's state and the solve at it. After a failed solve the weights, areas and
// centroids are that solve's last iterate (for diagnosis), and missing values are NaN, so that
// complete_and_finite() tells whether the dump can be written.
StateDump make_state_dump(const Stepper& stepper);

// The file's text. Throws otfluid::Error unless dump.complete_and_finite().
std::string format_state_dump(const StateDump& dump);

// Writes the dump atomically (write_file_atomically). Throws otfluid::Error.
void write_state_dump(const std::filesystem::path& file, const StateDump& dump);

// Reads a dump written by write_state_dump (columns in any order, extra columns ignored). Throws
// otfluid::Error naming the file, line and value: a missing column or "# name=" line, an id out of
// sequence, a fluid index or step that is not a non-negative integer, a non-positive target area, a
// negative area, a bad free_surface line.
StateDump read_state_dump(const std::filesystem::path& file);
// The same from text already in memory; `source` names it in messages.
StateDump parse_state_dump(std::string_view text, const std::filesystem::path& source);

// "step_00042.csv": the name of the dump of step k under a run's state/ folder (at least five digits).
std::string state_dump_name(long step);

// The State a dump describes, ready for a Stepper. `fluid_count` is the scene's number of fluids; throws
// otfluid::Error if a particle's fluid index is not below it.
State state_from_dump(const StateDump& dump, std::size_t fluid_count);

}  // namespace otfluid
