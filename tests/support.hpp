// Shared by the tests: reproducible random inputs (a fixed 64-bit generator and our own uniform
// draw, so the numbers do not depend on the standard library's distributions), scratch files, and
// presets shrunk to a few hundred particles.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/scene.hpp"

namespace otfluid::test {

#ifdef OTFLUID_TEST_TMP
// A fresh, empty folder per test under the build's test scratch area, so listings of it mean something.
inline std::filesystem::path scratch_folder(const std::string& group, const std::string& name) {
    const std::filesystem::path folder = std::filesystem::path(OTFLUID_TEST_TMP) / group / name;
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    return folder;
}
#endif

// Written with a plain stream, not write_file_atomically, so the reader tests do not depend on it.
inline std::filesystem::path write_text(const std::filesystem::path& file, const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
    return file;
}

inline std::string read_text(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The names in a folder (not recursive), in directory order.
inline std::vector<std::filesystem::path> listing(const std::filesystem::path& folder) {
    std::vector<std::filesystem::path> names;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) names.push_back(entry.path().filename());
    return names;
}

class Random {
public:
    explicit Random(std::uint64_t seed) : engine_(seed) {}
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

private:
    std::mt19937_64 engine_;
};

inline std::vector<Vec2> random_sites(std::size_t n, std::uint64_t seed, const Box& box = {}) {
    Random random(seed);
    std::vector<Vec2> sites(n);
    for (Vec2& p : sites) p = {random.uniform(box.min.x, box.max.x), random.uniform(box.min.y, box.max.y)};
    return sites;
}

// Sites squeezed into the corner [0, side]² of the unit box.
inline std::vector<Vec2> clustered_sites(std::size_t n, std::uint64_t seed, double side = 0.05) {
    return random_sites(n, seed, Box{{0.0, 0.0}, {side, side}});
}

// Four Gaussian clusters (σ = 0.07) inside the unit box: strongly non-uniform density, as a fluid that
// has bunched up. Points falling outside are drawn again.
inline std::vector<Vec2> gaussian_clusters(std::size_t n, std::uint64_t seed) {
    Random random(seed);
    const Vec2 centres[] = {{0.25, 0.3}, {0.7, 0.25}, {0.3, 0.75}, {0.72, 0.7}};
    std::vector<Vec2> sites;
    sites.reserve(n);
    while (sites.size() < n) {
        // Box–Muller from two uniforms in (0, 1].
        const double u1 = 1.0 - random.uniform();
        const double u2 = random.uniform();
        const double radius = 0.07 * std::sqrt(-2.0 * std::log(u1));
        const Vec2 p = centres[sites.size() % 4] + Vec2{radius * std::cos(6.283185307179586 * u2),
                                                        radius * std::sin(6.283185307179586 * u2)};
        if (Box{}.contains(p)) sites.push_back(p);
    }
    return sites;
}

// Uniform in the disk of area `area` centred in the unit box, by rejection from its bounding square: a
// compact blob of fluid (the free-surface benchmark of docs/benchmarks.md).
inline std::vector<Vec2> disk_sites(std::size_t n, std::uint64_t seed, double area = 0.5) {
    Random random(seed);
    const double radius = std::sqrt(area / 3.141592653589793);
    std::vector<Vec2> sites;
    sites.reserve(n);
    while (sites.size() < n) {
        const Vec2 p{random.uniform(0.5 - radius, 0.5 + radius), random.uniform(0.5 - radius, 0.5 + radius)};
        if (squared_norm(p - Vec2{0.5, 0.5}) < radius * radius) sites.push_back(p);
    }
    return sites;
}

// A k × k grid with each site moved by up to 30% of the spacing: well spread, as particles of a fluid.
inline std::vector<Vec2> jittered_grid(std::size_t k, std::uint64_t seed) {
    Random random(seed);
    std::vector<Vec2> sites;
    for (std::size_t a = 0; a < k; ++a)
        for (std::size_t b = 0; b < k; ++b)
            sites.push_back({(static_cast<double>(a) + 0.5 + 0.3 * random.uniform(-1.0, 1.0)) / static_cast<double>(k),
                             (static_cast<double>(b) + 0.5 + 0.3 * random.uniform(-1.0, 1.0)) / static_cast<double>(k)});
    return sites;
}

// Overrides that shrink a preset to about `total` particles: shared by area among the fluids; a lattice
// or hydrostatic fluid takes the count its error message suggests ("try N") instead.
inline std::vector<std::string> small_preset_overrides(const std::string& name, long total) {
    const SceneDef scene = preset_scene(name);
    std::vector<std::string> overrides;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f)
        overrides.push_back("fluid." + std::to_string(f) + ".particles=" +
                            std::to_string(std::max(1L, total / static_cast<long>(scene.fluids.size()))));
    for (int attempt = 0; attempt < 8; ++attempt) {
        try {
            (void)preset_scene(name, overrides);
            return overrides;
        } catch (const Error& e) {
            const std::string message = e.what();
            const auto at = message.find("try ");
            const auto key = message.find(": fluid.");
            if (at == std::string::npos || key == std::string::npos) throw;
            const std::size_t f = std::stoul(message.substr(key + 8));
            overrides[f] = "fluid." + std::to_string(f) + ".particles=" + std::to_string(std::stol(message.substr(at + 4)));
        }
    }
    return overrides;
}

}  // namespace otfluid::test
