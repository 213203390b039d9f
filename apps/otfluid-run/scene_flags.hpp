// The run command's flags that stand for a scene key: `--steps 10` is `--set simulation.steps=10`. One table,
// so that the help texts, the overrides and the test that every key exists (tests/test_cli.cpp) agree.
// Values go to the scene reader as TOML, so they are checked, and reported, like any other key.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>

namespace otfluid_run {

struct SceneFlag {
    std::string_view flag;          // "--steps"
    std::string_view key;           // "simulation.steps"
    std::string_view value_name;    // "N"; empty for a switch
    std::string_view switch_value;  // a switch's value ("false" for --no-frames)
    std::string_view help;
};

inline constexpr std::array<SceneFlag, 14> scene_flags{{
    {"--steps", "simulation.steps", "N", "", "Number of steps"},
    {"--solver", "solver.method", "NAME", "", "OT method"},
    {"--backend", "solver.backend", "NAME", "", "Power diagram backend"},
    {"--tolerance", "solver.tolerance", "T", "", "Max relative area error of the OT solves"},
    {"--linear-solver", "solver.linear_solver", "NAME", "", "How Newton solves its linear systems"},
    {"--seed", "simulation.seed", "S", "", "Random seed of the initial layout"},
    {"--frame-every", "output.frame_every", "N", "", "A frame every N steps; frame 0 is the initial state"},
    {"--image-size", "output.image_size", "PIXELS", "", "Longer image side in pixels"},
    {"--dump-every", "output.dump_every", "N", "", "A state dump every N steps; 0: only the final state"},
    {"--no-frames", "output.frames", "", "false", "Write no PNG frames"},
    {"--no-gif", "output.gif", "", "false", "Write no animation.gif"},
    {"--vtk", "output.vtk", "", "true", "Also write each frame's cells for ParaView (vtk/cells_NNNNN.vtp, vtk/cells.pvd)"},
    {"--vtk-particles", "output.vtk_particles", "", "true",
     "Also write each frame's particles for ParaView (vtk/particles_NNNNN.vtp, vtk/particles.pvd)"},
    {"--vtk-binary", "output.vtk_encoding", "", "binary", "Write the VTK files' data as appended raw binary"},
}};

// An error of the scene reader about an override a flag gave, with the flag named: "... (--tolerance 0
// stands for --set solver.tolerance=0)". flag_names[k] is the flag of overrides[k], or empty for a --set.
inline std::string add_flag_names(std::string message, std::span<const std::string> overrides,
                                   std::span<const std::string> flag_names) {
    for (std::size_t k = 0; k < overrides.size() && k < flag_names.size(); ++k)
        if (!flag_names[k].empty() && message.find("--set " + overrides[k]) != std::string::npos)
            message += " (" + flag_names[k] + " stands for --set " + overrides[k] + ")";
    return message;
}

}  // namespace otfluid_run
