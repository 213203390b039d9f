// The scheme's pressure (docs/math.md (S6)), the foaming regime (A4), and the interior air of a free-surface
// diagram (A1)-(A3): the free-surface arcs and the cells' pieces of box edge are joined end to start into
// closed loops; with the fluid on their left, loops around fluid run counter-clockwise and loops around
// enclosed air clockwise (negative signed area).
#include "otfluid/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid {

namespace {

// One piece of the union's boundary: an arc of a cell's disk, or a cell's piece of box edge.
struct FreePiece {
    Vec2 start;
    Vec2 end;
    int cell = 0;
    bool arc = false;
    bool whole = false;  // the cell's only piece: it closes on itself (a lone disk)
    double sweep = 0.0;  // arcs: the angle swept counter-clockwise about the site
};

// Buckets of piece starts on a grid of `size`, to find the start that continues a piece's end.
class StartIndex {
public:
    StartIndex(const std::vector<FreePiece>& pieces, double size) : pieces_(pieces), size_(size) {
        for (std::size_t p = 0; p < pieces.size(); ++p) buckets_[key(cell_of(pieces[p].start))].push_back(static_cast<int>(p));
    }
    // The piece other than `exclude` whose start is nearest to `point` within `tolerance`, or −1.
    int nearest(Vec2 point, double tolerance, int exclude) const {
        const auto [cx, cy] = cell_of(point);
        int best = -1;
        double best_distance = tolerance * tolerance;
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy) {
                const auto found = buckets_.find(key({cx + dx, cy + dy}));
                if (found == buckets_.end()) continue;
                for (const int p : found->second) {
                    if (p == exclude) continue;
                    const double d = squared_norm(pieces_[static_cast<std::size_t>(p)].start - point);
                    if (d <= best_distance) {
                        best_distance = d;
                        best = p;
                    }
                }
            }
        return best;
    }

private:
    std::pair<std::int64_t, std::int64_t> cell_of(Vec2 p) const {
        return {static_cast<std::int64_t>(std::floor(p.x / size_)), static_cast<std::int64_t>(std::floor(p.y / size_))};
    }
    static std::uint64_t key(std::pair<std::int64_t, std::int64_t> c) {
        return (static_cast<std::uint64_t>(c.first) << 32) ^ static_cast<std::uint64_t>(c.second & 0xffffffff);
    }

    const std::vector<FreePiece>& pieces_;
    double size_;
    std::unordered_map<std::uint64_t, std::vector<int>> buckets_;
};

double inverse_two_epsilon_squared(double epsilon) {
    if (!(std::isfinite(epsilon) && epsilon > 0.0)) throw Error("pressure: ε = " + number_text(epsilon) + " is not positive and finite");
    return 0.5 / (epsilon * epsilon);
}

}  // namespace

std::vector<double> site_pressures(std::span<const double> weights, double epsilon, double air_weight) {
    const double scale = inverse_two_epsilon_squared(epsilon);
    std::vector<double> pressure(weights.size());
    for (std::size_t i = 0; i < weights.size(); ++i) pressure[i] = scale * (weights[i] - air_weight);
    return pressure;
}

double face_pressure(Vec2 site, double weight, Vec2 a, Vec2 b, double epsilon, double air_weight) {
    const Vec2 p = a - site;
    const Vec2 q = b - site;
    // The mean of |x − x_i|² along the segment: ∫₀¹ |p + t(q − p)|² dt.
    return (weight - air_weight - (dot(p, p) + dot(p, q) + dot(q, q)) / 3.0) * inverse_two_epsilon_squared(epsilon);
}

FoamingRegime foaming_regime(const RegimeScales& s) {
    const double inverse_eps2 = 2.0 * inverse_two_epsilon_squared(s.epsilon);
    constexpr double infinity = std::numeric_limits<double>::infinity();
    FoamingRegime r;
    r.free_surface = s.free_surface;
    r.threshold = hexagonal_foaming_constant * s.cell_size * s.cell_size * inverse_eps2;
    r.hydrostatic_pressure = s.density * s.gravity * s.height;
    r.dynamic_pressure = s.density * s.speed * s.speed;
    r.pressure_scale = std::max(r.hydrostatic_pressure, r.dynamic_pressure);
    r.threshold_ratio = r.pressure_scale > 0.0 ? r.threshold / r.pressure_scale : infinity;
    const double weight_per_cell = s.density * s.gravity * s.cell_size;
    r.skin_cells = weight_per_cell > 0.0 ? r.threshold / weight_per_cell : infinity;
    r.h_over_epsilon = s.cell_size / s.epsilon;
    r.epsilon_speed = s.length > 0.0 ? s.epsilon * std::sqrt(s.density) * s.speed / s.length : 0.0;
    r.omega_dt = s.dt / (s.epsilon * std::sqrt(s.lightest_density));
    return r;
}

FoamingRegime foaming_regime(const Stepper& stepper) {
    const StepperDef& def = stepper.def();
    const State& state = stepper.state();
    const std::size_t n = state.positions.size();
    RegimeScales s;
    s.epsilon = def.epsilon;
    s.dt = def.dt;
    s.free_surface = def.free_surface;
    s.gravity = norm(def.gravity);
    s.density = *std::max_element(def.densities.begin(), def.densities.end());
    s.lightest_density = *std::min_element(def.densities.begin(), def.densities.end());
    double area = 0.0;
    for (const double a : def.target_areas) area += a;
    s.cell_size = std::sqrt(area / static_cast<double>(std::max<std::size_t>(n, 1)));
    // Extents along g (the depth) and across it; without gravity, along the axes.
    const Vec2 down = s.gravity > 0.0 ? (1.0 / s.gravity) * def.gravity : Vec2{0.0, -1.0};
    const Vec2 across{-down.y, down.x};
    double low = std::numeric_limits<double>::infinity(), high = -low, left = low, right = -low;
    for (std::size_t i = 0; i < n; ++i) {
        const double depth = dot(state.positions[i], down);
        const double side = dot(state.positions[i], across);
        low = std::min(low, depth);
        high = std::max(high, depth);
        left = std::min(left, side);
        right = std::max(right, side);
        s.speed = std::max(s.speed, norm(state.velocities[i]));
    }
    s.height = n > 0 ? high - low + s.cell_size : 0.0;
    s.length = n > 0 ? std::max(s.height, right - left + s.cell_size) : 0.0;
    FoamingRegime r = foaming_regime(s);
    const std::vector<Cell>& cells = stepper.solve().diagram.cells;
    int fluid = 0, cut = 0;
    for (const Cell& cell : cells) {
        if (cell.empty()) continue;
        ++fluid;
        cut += cell.arc_length > 0.0;
    }
    if (fluid > 0) r.cut_fraction = static_cast<double>(cut) / fluid;
    return r;
}

std::string FoamingRegime::meaning() const {
    const auto text = [](double x) { return rounded_text(x, 3); };
    const std::string scales = "Δp* = " + text(threshold) + " (h/ε = " + text(h_over_epsilon) + ", ε√ρU/L = " +
                               text(epsilon_speed) + ", ω dt = " + text(omega_dt) + ")";
    if (!free_surface) return scales + ": the fluid fills the box, so no air can open inside it";
    const std::string where = "; it foams wherever the pressure falls below Δp* (free fall, a stretching drop's "
                              "tips, a dam break's toe), at any N at this h/ε";
    if (!(threshold_ratio < 1.0))
        return scales + " is at least the pressure scale P = " + text(pressure_scale) +
               ": the whole fluid is below the foaming threshold" + where;
    std::string skin = std::isfinite(skin_cells) && hydrostatic_pressure >= dynamic_pressure
                           ? ", at rest a skin about " + text(skin_cells) + " cells deep under the free surface"
                           : "";
    return scales + " against the pressure scale P = " + text(pressure_scale) + " (Δp*/P = " + text(threshold_ratio) +
           "): air opens only where the pressure is that low" + skin + where;
}

InteriorAirReport interior_air(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights) {
    const std::size_t n = diagram.cells.size();
    if (sites.size() != n || weights.size() != n)
        throw Error("interior air: " + std::to_string(n) + " cells, " + std::to_string(sites.size()) + " sites and " +
                    std::to_string(weights.size()) + " weights");
    InteriorAirReport report;
    std::vector<int> edges_of(n, 0);
    for (const SharedEdge& edge : diagram.edges)
        if (edge.length > 0.0) {
            ++edges_of[static_cast<std::size_t>(edge.i)];
            ++edges_of[static_cast<std::size_t>(edge.j)];
        }
    std::vector<FreePiece> pieces;
    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        ++report.fluid_cells;
        report.fluid_area += cell.area;
        if (edges_of[i] == 0) ++report.isolated_cells;
        if (cell.arc_length > 0.0) ++report.surface_cells;
        if (cell.boundary.empty())
            throw Error("interior air: cell " + std::to_string(i) + " has no boundary (build the diagram with keep_boundaries)");
        const double radius = std::sqrt(std::max(weights[i], 0.0));
        int arcs = 0;
        for (const CellVertex& v : cell.boundary) arcs += v.neighbour == arc_edge;
        const std::size_t m = cell.boundary.size();
        for (std::size_t k = 0; k < m; ++k) {
            const CellVertex& v = cell.boundary[k];
            if (v.neighbour != arc_edge && v.neighbour != box_edge) continue;
            FreePiece piece;
            piece.start = v.start;
            piece.end = cell.boundary[(k + 1) % m].start;
            piece.cell = static_cast<int>(i);
            piece.arc = v.neighbour == arc_edge;
            piece.whole = m == 1;
            if (piece.arc) {
                // One arc takes the cell's whole arc length (a lone disk's starts and ends at one point).
                if (arcs == 1 && radius > 0.0) {
                    piece.sweep = cell.arc_length / radius;
                } else {
                    const Vec2 a = piece.start - sites[i];
                    const Vec2 b = piece.end - sites[i];
                    piece.sweep = std::atan2(cross(a, b), dot(a, b));
                    if (piece.sweep < 0.0) piece.sweep += 2.0 * std::numbers::pi;
                }
            }
            pieces.push_back(piece);
        }
    }
    if (pieces.empty()) return report;

    // Join each piece to the piece starting where it ends (the next cell along the surface, by the radical
    // axis of (P2) at the same point up to rounding), and walk the loops.
    const double h = std::sqrt(report.fluid_area / std::max(report.fluid_cells, 1));
    const double tolerance = 1e-7 * h;
    const StartIndex index(pieces, h);
    std::vector<int> next(pieces.size(), -1);
    for (std::size_t p = 0; p < pieces.size(); ++p)
        next[p] = pieces[p].whole ? static_cast<int>(p) : index.nearest(pieces[p].end, tolerance, static_cast<int>(p));
    std::vector<char> visited(pieces.size(), 0);
    for (std::size_t first = 0; first < pieces.size(); ++first) {
        if (visited[first]) continue;
        const Vec2 origin = pieces[first].start;
        double area = 0.0;  // signed, ∮ (x dy − y dx) / 2 about `origin`
        bool closed = false;
        for (int p = static_cast<int>(first); p >= 0;) {
            const std::size_t q = static_cast<std::size_t>(p);
            if (visited[q]) {
                closed = q == first;
                break;
            }
            visited[q] = 1;
            const FreePiece& piece = pieces[q];
            if (piece.arc) {
                const Vec2 centre = sites[static_cast<std::size_t>(piece.cell)];
                const double r2 = std::max(weights[static_cast<std::size_t>(piece.cell)], 0.0);
                area += 0.5 * (cross(centre - origin, piece.end - piece.start) + r2 * piece.sweep);
            } else {
                area += 0.5 * cross(piece.start - origin, piece.end - origin);
            }
            p = next[q];
        }
        if (!closed) {
            ++report.open_loops;
        } else if (area < 0.0) {
            ++report.air_pockets;
            report.interior_air -= area;
        }
    }
    return report;
}

}  // namespace otfluid
