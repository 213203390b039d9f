// What the initial-state sources share. Not installed.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "otfluid/initial_state.hpp"
#include "otfluid/ot_solver.hpp"

namespace otfluid::detail {

// A number in a layout message as a scene file writes it: shortest round-trip form, always with a '.' or
// an exponent ("1.0", "0.3", "1e-06"), non-finite values spelled out.
std::string layout_number(double value);

// The fixed point x = c(x) − d (docs/math.md (H9), (I6), (I7)) by Anderson-accelerated iteration, as
// settle_to_rest describes, for offsets d_i held fixed over the iteration, until the residual
// max |c − x − d| / h is at most `target_residual`. `def` is used without boundaries, with Newton at a
// tolerance of at most 1e-11.
StackSettling settle_to_offsets(std::vector<Vec2>& positions, std::vector<double>& weights,
                                std::span<const double> target_areas, const OtDef& def, int max_iterations,
                                std::span<const Vec2> offsets, double target_residual = 1e-9);

}  // namespace otfluid::detail
