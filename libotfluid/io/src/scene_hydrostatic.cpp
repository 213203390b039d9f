// The scene's hydrostatic stack: its hydrostatic fluids as the core's layers (otfluid/initial_state.hpp,
// docs/math.md (H1)-(H9)), after the conditions a scene states in its keys: each layer one rectangle, all
// on one lattice. The stack itself, its checks and its settling are the core's.
#include <string>

#include "otfluid/error.hpp"
#include "scene_internal.hpp"

namespace otfluid::detail {

SceneStack scene_stack(const SceneDef& scene, const KeyLocator& where) {
    SceneStack stack;
    stack.def.box = scene.box;
    stack.def.gravity = scene.simulation.gravity;
    stack.def.epsilon = scene.simulation.epsilon;
    bool first = true;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        if (fluid.layout != Layout::hydrostatic) continue;
        const std::string key = fluid_key(f);
        if (fluid.region.size() != 1 || fluid.region[0].kind != Shape::Kind::rectangle)
            throw Error(where(key + ".region") + ": " + key + ".region: a hydrostatic layer's region is one rectangle");
        if (first) stack.def.lattice = fluid.lattice;
        if (fluid.lattice != stack.def.lattice)
            throw Error(where(key + ".lattice") + ": " + key + ".lattice: hydrostatic layers share their lattice: this one is " +
                        std::string(to_string(fluid.lattice)) + ", the first one " +
                        std::string(to_string(stack.def.lattice)));
        first = false;
        stack.def.layers.push_back({fluid.region[0].rectangle, fluid.density, fluid.particles, key});
        stack.fluids.push_back(f);
    }
    return stack;
}

}  // namespace otfluid::detail
