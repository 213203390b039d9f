// What the initial-state sources share. Not installed.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "otfluid/initial_state.hpp"
#include "otfluid/ot_solver.hpp"

namespace otfluid::detail {

// A number in a layout message as a scene file writes it: shortest round-trip form, always with a '.' or
// an exponent ("1.0", "0.3", "1e-06"), non-finite values spelled out.
std::string layout_number(double value);

// The offsets d_i of the iterate whose OT solve is `ot` at `positions`, written to `offsets`; false when
// they cannot be computed (the iterate then counts as a failed one).
using SiteOffsets = std::function<bool(const OtResult& ot, std::span<const Vec2> positions, std::span<Vec2> offsets)>;
// The fixed point x = c(x) − d(x) (docs/math.md (H9), (I6)) by Anderson-accelerated iteration, as
// settle_to_rest describes, for offsets that may depend on the iterate's diagram, until the residual
// max |c − x − d| / h is at most `target_residual`. `def` is used as given (keep_boundaries included), with
// Newton at a tolerance of at most 1e-11.
StackSettling settle_to_offsets(std::vector<Vec2>& positions, std::vector<double>& weights,
                                std::span<const double> target_areas, const OtDef& def, int max_iterations,
                                const SiteOffsets& offsets_of, double target_residual = 1e-9);

}  // namespace otfluid::detail
