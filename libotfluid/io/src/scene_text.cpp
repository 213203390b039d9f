// The text of a scene's keys and values: dotted keys, numbers and vectors as TOML writes them, and the
// core's layout errors (by layer and shape index) as messages naming the scene's keys.
#include <charconv>
#include <cmath>
#include <string>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "scene_internal.hpp"
#include "scene_schema.hpp"

namespace otfluid::detail {

std::string dotted(std::string_view prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : std::string(prefix) + "." + std::string(key);
}

std::string format_number(double value) {
    // Non-finite values only appear in error messages (the checks reject them), in TOML spelling.
    if (!std::isfinite(value)) return number_text(value);
    std::string text = format_double(value);
    // "1" or "-9" would read back as TOML integers; "1e-06" and "0.5" are already floats.
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
}

std::string velocity_component_text(const std::string& component) {
    double value = 0.0;
    const char* end = component.data() + component.size();
    const auto [stop, error] = std::from_chars(component.data(), end, value);
    if (error == std::errc{} && stop == end && std::isfinite(value) && format_number(value) == component)
        return component;
    return quoted_string(component);
}

std::string pair_text(const std::string& a, const std::string& b) {
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "[" + std::string temporaries.
    std::string text = "[";
    text += a;
    text += ", ";
    text += b;
    text += "]";
    return text;
}

std::string vec_text(Vec2 v) { return pair_text(format_number(v.x), format_number(v.y)); }

std::string fluid_key(std::size_t f) { return "fluid." + std::to_string(f); }
std::string shape_key(std::size_t f, std::size_t s) { return fluid_key(f) + ".region." + std::to_string(s); }

void throw_at_key(const InitialStateError& error, std::span<const std::size_t> fluids, const KeyLocator& where,
                  const std::string& value) {
    const std::size_t fluid = fluids.empty() ? error.layer : fluids[error.layer];
    std::string key;
    switch (error.input) {
        case LayoutInput::region:
            key = error.shape == InitialStateError::no_shape ? dotted(fluid_key(fluid), "region")
                                                              : shape_key(fluid, error.shape);
            break;
        case LayoutInput::particles: key = dotted(fluid_key(fluid), "particles"); break;
        case LayoutInput::softness: key = dotted(fluid_key(fluid), "layout"); break;
        case LayoutInput::gravity: key = "simulation.gravity"; break;
        case LayoutInput::perturbation_amplitude: key = "initial.perturbation_amplitude"; break;
        case LayoutInput::perturbation_wavenumber: key = "initial.perturbation_wavenumber"; break;
    }
    throw Error(where(key) + ": " + key + (value.empty() ? "" : " = " + value) + ": " + error.reason);
}

}  // namespace otfluid::detail
