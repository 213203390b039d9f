// What the initial-state sources share. Not installed.
#pragma once

#include <string>

namespace otfluid::detail {

// A number in a layout message as a scene file writes it: shortest round-trip form, always with a '.' or
// an exponent ("1.0", "0.3", "1e-06"), non-finite values spelled out.
std::string layout_number(double value);

}  // namespace otfluid::detail
