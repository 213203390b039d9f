// Initial particle positions of a scene's fluids: the relaxed layout (random points spread evenly by
// Lloyd iterations inside each shape), the lattice layout (points of a square or hexagonal lattice
// filling each shape), the file layout (a CSV file or a state dump) and the sine perturbation. The
// hydrostatic layout is in scene_hydrostatic.cpp.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/power_diagram.hpp"
#include "scene_internal.hpp"

namespace otfluid::detail {

namespace {

// Lloyd iterations in one shape: each point moves to the centroid of its Voronoi cell clipped to the
// shape. The diagram's box is the shape's bounding box, so a rectangle's cells are already clipped and a
// disk's are clipped exactly by intersect_polygon_disk (docs/math.md, eq. (G4)-(G7)).
void relax_in_shape(const Shape& shape, std::vector<Vec2>& points, int iterations, DiagramBackend backend) {
    if (points.empty()) return;
    const bool disk = shape.kind == Shape::Kind::disk;
    DiagramDef def;
    def.box = shape.bounds();
    def.backend = backend;
    def.keep_boundaries = disk;
    const std::vector<double> zero_weights(points.size(), 0.0);
    std::vector<Vec2> polygon;
    for (int iteration = 0; iteration < iterations; ++iteration) {
        const PowerDiagram diagram = compute_power_diagram(points, zero_weights, def);
        for (std::size_t i = 0; i < points.size(); ++i) {
            const Cell& cell = diagram.cells[i];
            if (cell.empty()) continue;
            if (!disk) {
                points[i] = cell.centroid;
                continue;
            }
            polygon.clear();
            for (const CellVertex& vertex : cell.boundary) polygon.push_back(vertex.start);
            const DiskIntersection clipped = intersect_polygon_disk(polygon, shape.centre, shape.radius);
            if (clipped.moments.area > 0.0) points[i] = clipped.moments.centroid();
        }
    }
}

Vec2 random_point_in(const Shape& shape, std::mt19937_64& random) {
    const Box bounds = shape.bounds();
    for (;;) {
        const double u = uniform01(random);
        const double v = uniform01(random);
        const Vec2 p{bounds.min.x + u * bounds.width(), bounds.min.y + v * bounds.height()};
        if (shape.contains(p)) return p;
    }
}

std::string number(double v) { return format_number(v); }

constexpr double hexagon_height = 0.86602540378443864676;  // √3/2: a hexagonal lattice's rows per column width

// A rectangle's lattice: c columns of n / c rows, c = round(sqrt(n W / H · aspect)) with aspect 1 (square)
// or √3/2 (hexagonal rows, staggered by half a column). Empty when n is not whole rows, or the rows are
// too far from that aspect.
std::vector<Vec2> rectangle_lattice(const Box& r, long n, LatticeKind kind) {
    const double aspect = kind == LatticeKind::square ? 1.0 : hexagon_height;
    const long columns = std::max(1L, std::lround(std::sqrt(static_cast<double>(n) * aspect * r.width() / r.height())));
    if (n % columns != 0) return {};
    const long rows = n / columns;
    const double a = r.width() / static_cast<double>(columns);
    const double d = r.height() / static_cast<double>(rows);
    const double shape = d / (a * aspect);
    if (shape < 0.8 || shape > 1.25) return {};
    std::vector<Vec2> points;
    for (long k = 0; k < rows; ++k) {
        const double stagger = kind == LatticeKind::square ? 0.0 : (k % 2 == 0 ? -0.25 : 0.25) * a;
        for (long j = 0; j < columns; ++j) points.push_back({r.min.x + (j + 0.5) * a + stagger, r.min.y + (k + 0.5) * d});
    }
    return points;
}

// A disk's lattice: the n lattice points nearest to the centre (one of them on it), scaled so that the
// disk's boundary passes midway between the n-th and the next distance. Empty when those two distances are
// equal (a shell of points would be cut).
struct DiskLattice {
    std::vector<Vec2> points;
    std::vector<double> distances;  // sorted, of the lattice points in units of the spacing
};
DiskLattice disk_lattice_points(long n, LatticeKind kind) {
    const Vec2 u{1.0, 0.0};
    const Vec2 v = kind == LatticeKind::square ? Vec2{0.0, 1.0} : Vec2{0.5, hexagon_height};
    const long range = static_cast<long>(std::sqrt(static_cast<double>(n))) + 3;
    std::vector<Vec2> all;
    for (long i = -2 * range; i <= 2 * range; ++i)
        for (long j = -2 * range; j <= 2 * range; ++j) {
            const Vec2 p = static_cast<double>(i) * u + static_cast<double>(j) * v;
            if (norm(p) <= 1.2 * range) all.push_back(p);
        }
    // By distance, ties by angle: the same order on every platform.
    std::sort(all.begin(), all.end(), [](Vec2 a, Vec2 b) {
        const double da = squared_norm(a), db = squared_norm(b);
        if (std::abs(da - db) > 1e-9) return da < db;
        return std::atan2(a.y, a.x) < std::atan2(b.y, b.x);
    });
    DiskLattice lattice;
    lattice.points = std::move(all);
    for (const Vec2 p : lattice.points) lattice.distances.push_back(norm(p));
    return lattice;
}

// The counts whose shells close nearest to n, below and above: "try 61 or 69".
std::string disk_counts_near(const DiskLattice& lattice, long n) {
    long below = 0, above = 0;
    for (std::size_t k = 1; k < lattice.distances.size(); ++k)
        if (lattice.distances[k] - lattice.distances[k - 1] > 1e-9) {
            const long count = static_cast<long>(k);
            if (count <= n) below = count;
            if (count > n && above == 0) above = count;
        }
    std::string text;
    if (below > 0) text += std::to_string(below);
    if (above > 0) text += (text.empty() ? "" : " or ") + std::to_string(above);
    return text;
}

// The rectangle counts nearest to n whose lattice fills it.
long rectangle_count_near(const Box& r, long n, LatticeKind kind) {
    long best = 0;
    for (long c = 1; c <= 10000; ++c) {
        const double aspect = kind == LatticeKind::square ? 1.0 : hexagon_height;
        const long rows = std::max(1L, std::lround(static_cast<double>(c) * r.height() / (r.width() * aspect)));
        if (rectangle_lattice(r, c * rows, kind).empty()) continue;
        if (best == 0 || std::abs(c * rows - n) < std::abs(best - n)) best = c * rows;
        if (c * rows > 2 * n) break;
    }
    return best;
}

}  // namespace

std::vector<Vec2> lattice_layout(const FluidDef& fluid, std::string_view fluid_key, const KeyLocator& where) {
    const std::vector<int> counts = particles_per_shape(fluid);
    std::vector<Vec2> positions;
    for (std::size_t s = 0; s < fluid.region.size(); ++s) {
        const Shape& shape = fluid.region[s];
        const long n = counts[s];
        const std::string key = std::string(fluid_key) + ".particles";
        const std::string what = std::string(to_string(fluid.lattice)) + " lattice";
        const std::string in = fluid.region.size() > 1 ? " (" + std::to_string(n) + " of them in shape " +
                                                               std::to_string(s) + ", by area)"
                                                       : "";
        if (shape.kind == Shape::Kind::rectangle) {
            const std::vector<Vec2> points = rectangle_lattice(shape.rectangle, n, fluid.lattice);
            if (points.empty())
                throw Error(where(key) + ": " + key + " = " + std::to_string(fluid.particles) + ": " +
                            std::to_string(n) + " particles" + in + " make no " + what + " filling the " +
                            number(shape.rectangle.width()) + " × " + number(shape.rectangle.height()) +
                            " rectangle (whole rows of round(sqrt(n W / H" +
                            (fluid.lattice == LatticeKind::square ? "" : " · √3/2") + ")) columns): try " +
                            std::to_string(rectangle_count_near(shape.rectangle, n, fluid.lattice)));
            positions.insert(positions.end(), points.begin(), points.end());
            continue;
        }
        const DiskLattice lattice = disk_lattice_points(n, fluid.lattice);
        const std::size_t m = static_cast<std::size_t>(n);
        if (lattice.distances.size() <= m || lattice.distances[m] - lattice.distances[m - 1] <= 1e-9)
            throw Error(where(key) + ": " + key + " = " + std::to_string(fluid.particles) + ": " +
                        std::to_string(n) + " particles" + in + " cut a shell of the " + what +
                        " in a disk (a disk holds the points of whole shells around its centre): try " +
                        disk_counts_near(lattice, n));
        const double spacing = shape.radius / (0.5 * (lattice.distances[m - 1] + lattice.distances[m]));
        for (std::size_t k = 0; k < m; ++k) positions.push_back(shape.centre + spacing * lattice.points[k]);
    }
    return positions;
}

FileParticles file_layout(const SceneDef& scene, std::size_t fluid_index, std::string_view fluid_key,
                          const KeyLocator& where) {
    const FluidDef& fluid = scene.fluids[fluid_index];
    const std::string key = std::string(fluid_key) + ".file";
    const auto fail = [&](const std::string& message) -> void {
        throw Error(where(key) + ": " + key + " = " + quoted_string(fluid.file) + ": " + message);
    };
    if (fluid.file.empty()) fail("layout = \"file\" needs the file to read the particles from");
    CsvTable table;
    try {
        table = read_csv(fluid.file);
    } catch (const Error& e) {
        fail(e.what());
    }
    for (const char* column : {"x", "y"})
        if (table.column_index(column) < 0)
            fail("no column \"" + std::string(column) + "\" (a particle file has columns x, y and optionally vx, vy and "
                 "fluid; a state dump has them all)");
    const bool has_velocity = table.column_index("vx") >= 0;
    if (has_velocity != (table.column_index("vy") >= 0)) fail("a file gives both vx and vy, or neither");
    const int fluid_column = table.column_index("fluid");
    const auto at = [&](const char* column) { return static_cast<std::size_t>(table.column_index(column)); };
    FileParticles particles;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
        const std::vector<double>& row = table.rows[r];
        if (fluid_column >= 0 && row[static_cast<std::size_t>(fluid_column)] != static_cast<double>(fluid_index)) continue;
        const Vec2 p{row[at("x")], row[at("y")]};
        if (!scene.box.contains(p))
            fail(table.source.string() + ":" + std::to_string(table.line_numbers[r]) + ": the particle at " + vec_text(p) +
                 " lies outside the box " + vec_text(scene.box.min) + "–" + vec_text(scene.box.max));
        particles.positions.push_back(p);
        if (has_velocity) particles.velocities.push_back({row[at("vx")], row[at("vy")]});
    }
    const long rows = static_cast<long>(particles.positions.size());
    if (rows != fluid.particles)
        fail(std::to_string(rows) + " particles" +
             (fluid_column >= 0 ? " (its rows of fluid " + std::to_string(fluid_index) + ")" : std::string()) +
             ", but " + std::string(fluid_key) + ".particles = " + std::to_string(fluid.particles) + ": set it to " +
             std::to_string(rows));
    return particles;
}

void keep_inside(const Shape& shape, Vec2& p) {
    if (shape.contains(p)) return;
    if (shape.kind == Shape::Kind::rectangle) {
        const Box& r = shape.rectangle;
        p = {std::clamp(p.x, r.min.x, r.max.x), std::clamp(p.y, r.min.y, r.max.y)};
        return;
    }
    const Vec2 offset = p - shape.centre;
    p = shape.centre + (shape.radius * (1.0 - 1e-12) / norm(offset)) * offset;
}

std::vector<Vec2> relaxed_layout(const SceneDef& scene, const FluidDef& fluid, std::mt19937_64& random) {
    const std::vector<int> counts = particles_per_shape(fluid);
    std::vector<Vec2> positions;
    positions.reserve(static_cast<std::size_t>(fluid.particles));
    std::vector<Vec2> points;
    for (std::size_t s = 0; s < fluid.region.size(); ++s) {
        points.clear();
        for (int i = 0; i < counts[s]; ++i) points.push_back(random_point_in(fluid.region[s], random));
        relax_in_shape(fluid.region[s], points, scene.initial.relax_iterations, scene.solver.backend);
        positions.insert(positions.end(), points.begin(), points.end());
    }
    return positions;
}

void apply_perturbation(const SceneDef& scene, std::span<Vec2> positions) {
    const Box& box = scene.box;
    const double a = scene.initial.perturbation_amplitude;
    const double k = scene.initial.perturbation_wavenumber;
    const double margin = 1e-9 * box.height();  // strictly inside: a particle on a wall is ambiguous
    for (Vec2& p : positions) {
        p.y += a * std::cos(2.0 * std::numbers::pi * k * (p.x - box.min.x) / box.width()) *
               std::sin(std::numbers::pi * (p.y - box.min.y) / box.height());
        p.y = std::clamp(p.y, box.min.y + margin, box.max.y - margin);
    }
}

}  // namespace otfluid::detail
