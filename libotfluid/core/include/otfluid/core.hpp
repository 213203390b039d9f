// The umbrella header of otfluid::core, the numerical layers in order:
//   geometry -> power diagram -> OT solver -> stepper, and the initial states they start from
// (for scenes, files and pictures as well, include <otfluid/otfluid.hpp> and link otfluid::otfluid).
#pragma once

#include "otfluid/version.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/names.hpp"
#include "otfluid/threads.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/obstacles.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/diagnostics.hpp"
#include "otfluid/initial_state.hpp"
