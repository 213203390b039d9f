// What fuzz_scene.cpp and fuzz_overrides.cpp check of a scene text with overrides.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <span>
#include <string>
#include <string_view>

#include "otfluid/error.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/stepper.hpp"

namespace otfluid::fuzz {

inline void check_scene_text(std::string_view text, std::span<const std::string> overrides) {
    SceneDef scene;
    try {
        scene = parse_scene(text, "fuzz.toml", overrides);
    } catch (const Error&) {
        return;   // bad input, reported as such: what must happen
    }
    // The resolved scene reads back equal.
    if (!(parse_scene(to_toml(scene), "again.toml") == scene)) std::abort();
    // A small scene is laid out and stepped, its solves capped.
    if (scene.particle_count() > 64) return;
    scene.initial.relax_iterations = std::min(scene.initial.relax_iterations, 2);
    scene.solver.max_evaluations = std::min(scene.solver.max_evaluations, 40);
    scene.solver.lbfgs_memory = std::min(scene.solver.lbfgs_memory, 5);
    try {
        const Simulation simulation = make_simulation(scene);
        Stepper stepper(simulation.stepper, simulation.state);
        for (int k = 0; k < 2; ++k)
            if (!stepper.step().ok()) break;
    } catch (const Error&) {
    }
}

}  // namespace otfluid::fuzz
