// The umbrella header: everything otfluid offers, layer by layer (link otfluid::otfluid).
//   geometry -> power diagram -> OT solver -> stepper          (otfluid::core, <otfluid/core.hpp>)
//   -> scenes, CSV, state dumps, pictures, VTK                 (otfluid::io)
#pragma once

#include "otfluid/core.hpp"
#include "otfluid/files.hpp"
#include "otfluid/csv.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "otfluid/render.hpp"
#include "otfluid/vtk.hpp"
#include "otfluid/cell_outline.hpp"
