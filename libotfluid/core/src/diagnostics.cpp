// Interior air of a free-surface diagram (docs/math.md, "Interior air" (A1)-(A3)): the free-surface arcs and
// the cells' pieces of box edge are joined end to start into closed loops; with the fluid on their left,
// loops around fluid run counter-clockwise and loops around enclosed air clockwise (negative signed area).
#include "otfluid/diagnostics.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include "otfluid/error.hpp"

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

}  // namespace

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
