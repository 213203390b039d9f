// Initial states: the relaxed layout (random points spread evenly by Lloyd iterations inside each shape),
// the lattice layout (points of a square or hexagonal lattice filling each shape) and the perturbations.
// The hydrostatic stack is in initial_state_hydrostatic.cpp, settling to rest in initial_state_settling.cpp.
#include "otfluid/initial_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "initial_state_internal.hpp"
#include "otfluid/format.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

namespace detail {

std::string layout_number(double value) {
    if (!std::isfinite(value)) return number_text(value);
    std::string text = format_double(value);
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
}

}  // namespace detail

namespace {

std::string error_text(std::size_t layer, std::size_t shape, const std::string& reason) {
    std::string text = "layer " + std::to_string(layer);
    if (shape != InitialStateError::no_shape) text += " (shape " + std::to_string(shape) + ")";
    return text + ": " + reason;
}

std::string number(double v) { return detail::layout_number(v); }

}  // namespace

InitialStateError::InitialStateError(LayoutInput input_, std::size_t layer_, std::string reason_, std::size_t shape_)
    : Error(error_text(layer_, shape_, reason_)), input(input_), layer(layer_), shape(shape_), reason(std::move(reason_)) {}

std::vector<int> particles_per_shape(std::span<const Shape> region, long particles) {
    double total = 0.0;
    for (const Shape& shape : region) total += shape.area();
    std::vector<int> counts(region.size(), 0);
    std::vector<double> remainder(region.size(), 0.0);
    long given = 0;
    for (std::size_t s = 0; s < region.size(); ++s) {
        // The area's share first: particles × area could overflow where the share cannot exceed 1.
        const double quota = static_cast<double>(particles) * (region[s].area() / total);
        counts[s] = static_cast<int>(std::floor(quota));
        remainder[s] = quota - counts[s];
        given += counts[s];
    }
    std::vector<std::size_t> order(region.size());
    for (std::size_t s = 0; s < order.size(); ++s) order[s] = s;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return remainder[a] > remainder[b]; });
    for (std::size_t k = 0; given < particles && !order.empty(); ++given, k = (k + 1) % order.size()) counts[order[k]] += 1;
    return counts;
}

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

// The lattice of one shape with n points, or InitialStateError.
std::vector<Vec2> shape_lattice(std::span<const Shape> region, std::size_t s, long n, long particles, LatticeKind kind,
                                std::size_t layer) {
    const Shape& shape = region[s];
    const std::string what = std::string(to_string(kind)) + " lattice";
    const std::string in =
        region.size() > 1 ? " (" + std::to_string(n) + " of them in shape " + std::to_string(s) + ", by area)" : "";
    (void)particles;
    if (shape.kind == Shape::Kind::rectangle) {
        std::vector<Vec2> points = rectangle_lattice(shape.rectangle, n, kind);
        if (points.empty())
            throw InitialStateError(LayoutInput::particles, layer,
                                    std::to_string(n) + " particles" + in + " make no " + what + " filling the " +
                                        number(shape.rectangle.width()) + " × " + number(shape.rectangle.height()) +
                                        " rectangle (whole rows of round(sqrt(n W / H" +
                                        (kind == LatticeKind::square ? "" : " · √3/2") + ")) columns): try " +
                                        std::to_string(rectangle_count_near(shape.rectangle, n, kind)),
                                    s);
        return points;
    }
    const DiskLattice lattice = disk_lattice_points(n, kind);
    const std::size_t m = static_cast<std::size_t>(n);
    if (m == 0 || lattice.distances.size() <= m || lattice.distances[m] - lattice.distances[m - 1] <= 1e-9)
        throw InitialStateError(LayoutInput::particles, layer,
                                std::to_string(n) + " particles" + in + " cut a shell of the " + what +
                                    " in a disk (a disk holds the points of whole shells around its centre): try " +
                                    disk_counts_near(lattice, n),
                                s);
    const double spacing = shape.radius / (0.5 * (lattice.distances[m - 1] + lattice.distances[m]));
    std::vector<Vec2> points;
    for (std::size_t k = 0; k < m; ++k) points.push_back(shape.centre + spacing * lattice.points[k]);
    return points;
}

}  // namespace

std::vector<Vec2> relaxed_layout(std::span<const Shape> region, long particles, int lloyd_iterations,
                                 DiagramBackend backend, std::mt19937_64& random) {
    const std::vector<int> counts = particles_per_shape(region, particles);
    std::vector<Vec2> positions;
    positions.reserve(static_cast<std::size_t>(particles));
    std::vector<Vec2> points;
    for (std::size_t s = 0; s < region.size(); ++s) {
        points.clear();
        for (int i = 0; i < counts[s]; ++i) points.push_back(random_point_in(region[s], random));
        relax_in_shape(region[s], points, lloyd_iterations, backend);
        positions.insert(positions.end(), points.begin(), points.end());
    }
    return positions;
}

void check_lattice(std::span<const Shape> region, long particles, LatticeKind kind, std::size_t layer) {
    (void)lattice_layout(region, particles, kind, layer);
}

std::vector<Vec2> lattice_layout(std::span<const Shape> region, long particles, LatticeKind kind, std::size_t layer) {
    const std::vector<int> counts = particles_per_shape(region, particles);
    std::vector<Vec2> positions;
    for (std::size_t s = 0; s < region.size(); ++s) {
        const std::vector<Vec2> points = shape_lattice(region, s, counts[s], particles, kind, layer);
        positions.insert(positions.end(), points.begin(), points.end());
    }
    return positions;
}

void apply_sine_perturbation(const Box& box, double amplitude, int wavenumber, std::span<Vec2> positions) {
    const double a = amplitude;
    const double k = wavenumber;
    const double margin = 1e-9 * box.height();  // strictly inside: a particle on a wall is ambiguous
    for (Vec2& p : positions) {
        p.y += a * std::cos(2.0 * std::numbers::pi * k * (p.x - box.min.x) / box.width()) *
               std::sin(std::numbers::pi * (p.y - box.min.y) / box.height());
        p.y = std::clamp(p.y, box.min.y + margin, box.max.y - margin);
    }
}

std::size_t perturbed_interface(const HydrostaticStack& stack) {
    std::size_t best = 0;
    double jump = 0.0;
    for (std::size_t j = 1; j < stack.layers.size(); ++j) {
        const double d = stack.layers[j].density - stack.layers[j - 1].density;
        if (best == 0 || d > jump) {
            best = j;
            jump = d;
        }
    }
    return best;
}

namespace {

// sinh(κ d), cosh(κ d) and sinh(κ D) for 0 ≤ d ≤ D, all scaled alike so that none overflows: as written
// while sinh(κ D) is finite (the results then stay those of every earlier build), else times 2 e^{−κ D}.
struct ModeTerms {
    double sinh_d = 0.0;
    double cosh_d = 0.0;
    double sinh_depth = 1.0;
};
ModeTerms mode_terms(double kappa, double d, double depth) {
    const double s = std::sinh(kappa * depth);
    if (std::isfinite(s)) return {std::sinh(kappa * d), std::cosh(kappa * d), s};
    const double decay = std::exp(kappa * (d - depth));
    const double tail = std::exp(-2.0 * kappa * d);
    return {decay * (1.0 - tail), decay * (1.0 + tail), -std::expm1(-2.0 * kappa * depth)};
}

}  // namespace

void check_interface_perturbation(const HydrostaticStack& stack, double amplitude, int wavenumber) {
    const std::size_t above = perturbed_interface(stack);
    const std::size_t layer = stack.layers[above].layer;
    if (above == 0)
        throw InitialStateError(LayoutInput::perturbation_wavenumber, layer,
                                "the interface perturbation displaces the interface of a stack of two or more "
                                "hydrostatic layers, and this one has one");
    if (wavenumber < 1)
        throw InitialStateError(LayoutInput::perturbation_wavenumber, layer,
                                "the interface perturbation needs a wavenumber of at least 1");
    // A mode finer than two columns per wave is not one the lattice can carry (it aliases).
    if (wavenumber > stack.columns / 2)
        throw InitialStateError(LayoutInput::perturbation_wavenumber, layer,
                                "the interface perturbation's wave must span at least two of the stack's " +
                                    std::to_string(stack.columns) + " columns: at most " +
                                    std::to_string(stack.columns / 2));
    // Every entry of the displacement's gradient is at most a κ coth(κ d) (d the shallower side's depth);
    // below 1/2 the map x → x + ξ(x) is one to one and, ξ being tangent to the floor, walls and top, keeps
    // every particle inside the stack's box (no duplicate sites, none outside).
    const double kappa = 2.0 * std::numbers::pi * wavenumber / stack.box.width();
    const double depth = std::min(stack.layers[above].bottom - stack.layers.front().bottom,
                                  stack.layers.back().top - stack.layers[above].bottom);
    const double gradient = std::abs(amplitude) * kappa / std::tanh(kappa * depth);
    if (!(gradient < 0.5))
        throw InitialStateError(LayoutInput::perturbation_amplitude, layer,
                                "too large for the linear eigenmode it displaces: its gradient a κ coth(κ d) = " +
                                    rounded_text(gradient) + " must stay below 0.5 (so that no particle crosses "
                                    "another or leaves the stack): at most " +
                                    rounded_text(0.5 * std::tanh(kappa * depth) / kappa) + " at this wavenumber");
}

void apply_interface_perturbation(const HydrostaticStack& stack, double amplitude, int wavenumber,
                                  std::span<const int> layer_of_particle, std::span<Vec2> positions) {
    const std::size_t above = perturbed_interface(stack);
    if (above == 0) return;
    // ξ = (−(a/κ) sin κx̃ F'(y), a cos κx̃ F(y)) = ∇⊥ of the stream function −(a/κ) sin κx̃ F(y): divergence
    // free, no flux through the walls, the floor and the top, F(y_I) = 1 (eq. (H8)).
    const double a = amplitude;
    const double kappa = 2.0 * std::numbers::pi * wavenumber / stack.box.width();
    const double floor = stack.layers.front().bottom;
    const double y_interface = stack.layers[above].bottom;
    const double top = stack.layers.back().top;
    const double below_depth = y_interface - floor;
    const double above_depth = top - y_interface;
    for (std::size_t i = 0; i < positions.size(); ++i) {
        if (layer_of_particle[i] == no_layer || stack.layer_of(static_cast<std::size_t>(layer_of_particle[i])) == nullptr)
            continue;
        Vec2& p = positions[i];
        const double x = p.x - stack.box.min.x;
        const double y = p.y - y_interface;
        double f = 0.0, df = 0.0;
        if (y >= 0.0) {
            const ModeTerms m = mode_terms(kappa, std::clamp(above_depth - y, 0.0, above_depth), above_depth);
            f = m.sinh_d / m.sinh_depth;
            df = -kappa * m.cosh_d / m.sinh_depth;
        } else {
            const ModeTerms m = mode_terms(kappa, std::clamp(y + below_depth, 0.0, below_depth), below_depth);
            f = m.sinh_d / m.sinh_depth;
            df = kappa * m.cosh_d / m.sinh_depth;
        }
        p += Vec2{-(a / kappa) * std::sin(kappa * x) * df, a * std::cos(kappa * x) * f};
    }
}

}  // namespace otfluid
