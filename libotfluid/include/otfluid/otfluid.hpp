// The umbrella header: everything otfluid offers, layer by layer.
//   geometry -> power diagram -> OT solver -> stepper -> scene / output
#pragma once

#include "otfluid/version.hpp"
#include "otfluid/error.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/stepper.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/atomic_file.hpp"
#include "otfluid/render.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/threads.hpp"
