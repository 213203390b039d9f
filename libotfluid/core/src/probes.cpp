// Probes (otfluid/probes.hpp): front, surface height, pressure and forces of a state and its solve.
#include "otfluid/probes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "otfluid/error.hpp"

namespace otfluid {
namespace {

double half_cell(const StepperDef& def, std::size_t i) { return 0.5 * std::sqrt(def.target_areas[i]); }

// Whether the straight piece a→b lies on `wall` of the box (to 1e-9 of the box's size).
bool on_wall(const Box& box, Wall wall, Vec2 a, Vec2 b) {
    const double t = 1e-9 * std::max(box.width(), box.height());
    const auto both = [&](double u, double v, double at) { return std::abs(u - at) <= t && std::abs(v - at) <= t; };
    switch (wall) {
        case Wall::left: return both(a.x, b.x, box.min.x);
        case Wall::right: return both(a.x, b.x, box.max.x);
        case Wall::floor: return both(a.y, b.y, box.min.y);
        case Wall::ceiling: return both(a.y, b.y, box.max.y);
    }
    return false;
}

}  // namespace

double front_position(const StepperDef& def, const State& state, Vec2 direction) {
    const Vec2 d = direction / norm(direction);
    double front = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < state.positions.size(); ++i)
        front = std::max(front, dot(d, state.positions[i]) + half_cell(def, i));
    return front;
}

double surface_height(const StepperDef& def, const State& state, double station) {
    double height = def.box.min.y;
    for (std::size_t i = 0; i < state.positions.size(); ++i) {
        const double h = half_cell(def, i);
        if (std::abs(state.positions[i].x - station) <= 2.0 * h) height = std::max(height, state.positions[i].y + h);
    }
    return height;
}

double pressure_at(const StepperDef& def, const OtResult& solve, std::span<const Vec2> sites, Vec2 point) {
    double power = std::numeric_limits<double>::infinity();
    std::size_t owner = 0;
    for (std::size_t i = 0; i < sites.size(); ++i) {
        const double p = squared_norm(point - sites[i]) - solve.weights[i];
        if (p < power) power = p, owner = i;
    }
    // With air its weight is 0 (the solver's gauge): a power above 0 is the air's point.
    const Cell& cell = solve.diagram.cells[owner];
    if ((def.free_surface && power > 0.0) || cell.empty()) return 0.0;
    // (O5): the mean of the field over the cell's boundary, w − |c − x|² − 2 J_c/|C| with J_c the second
    // moment about the centroid c (exact for a cell with an inscribed circle about c: squares, hexagons).
    const double from_site = squared_norm(cell.centroid - sites[owner]);
    const double about_centroid = cell.second_moment / cell.area - from_site;
    return (solve.weights[owner] - from_site - 2.0 * about_centroid) / (2.0 * def.epsilon * def.epsilon);
}

Vec2 wall_force(const StepperDef& def, const OtResult& solve, std::span<const Vec2> sites, Wall wall) {
    Vec2 force;
    bool any_boundary = false;
    for (std::size_t i = 0; i < solve.diagram.cells.size(); ++i) {
        const Cell& cell = solve.diagram.cells[i];
        const std::size_t m = cell.boundary.size();
        any_boundary = any_boundary || m > 0;
        if (cell.empty()) continue;
        for (std::size_t k = 0; k < m; ++k) {
            if (cell.boundary[k].neighbour != box_edge) continue;
            const Vec2 a = cell.boundary[k].start;
            const Vec2 b = cell.boundary[(k + 1) % m].start;
            if (!on_wall(def.box, wall, a, b)) continue;
            force += pressure_on_piece(a, b, sites[i], solve.weights[i]);
            // An obstacle against the wall keeps the fluid off that part of it.
            for (const Obstacle& o : def.obstacles) {
                const SegmentPart part = segment_inside(o, a, b);
                if (part.fraction() > 0.0)
                    force -= pressure_on_piece(a + part.t0 * (b - a), a + part.t1 * (b - a), sites[i], solve.weights[i]);
            }
        }
    }
    if (!any_boundary && !solve.diagram.cells.empty())
        throw Error("wall force: the solve kept no cell boundaries (StepOptions::keep_boundaries)");
    return force / (def.epsilon * def.epsilon);
}

Vec2 obstacle_force(const StepperDef& def, const OtResult& solve, int obstacle) {
    const std::size_t count = def.obstacles.size();
    if (obstacle < 0 || static_cast<std::size_t>(obstacle) >= count)
        throw Error("obstacle force: obstacle " + std::to_string(obstacle) + " out of range (there are " +
                    std::to_string(count) + ")");
    const std::vector<Vec2>& terms = solve.diagram.obstacle_terms;
    Vec2 sum;
    // In index order: the same bits whatever the thread count that built the diagram.
    for (std::size_t k = static_cast<std::size_t>(obstacle); k < terms.size(); k += count) sum += terms[k];
    return sum / (def.epsilon * def.epsilon);
}

std::vector<std::string> probe_columns(std::span<const ProbeDef> probes) {
    std::vector<std::string> columns;
    for (const ProbeDef& p : probes) {
        if (p.kind == ProbeKind::wall_force || p.kind == ProbeKind::obstacle_force) {
            columns.push_back(p.name + "_x");
            columns.push_back(p.name + "_y");
        } else {
            columns.push_back(p.name);
        }
    }
    return columns;
}

std::vector<double> probe_values(std::span<const ProbeDef> probes, const StepperDef& def, const State& state,
                                 const OtResult& solve) {
    std::vector<double> values;
    for (const ProbeDef& p : probes) {
        switch (p.kind) {
            case ProbeKind::front: values.push_back(front_position(def, state, p.direction)); break;
            case ProbeKind::height: values.push_back(surface_height(def, state, p.station)); break;
            case ProbeKind::pressure: values.push_back(pressure_at(def, solve, state.positions, p.point)); break;
            case ProbeKind::wall_force:
            case ProbeKind::obstacle_force: {
                const Vec2 f = p.kind == ProbeKind::wall_force ? wall_force(def, solve, state.positions, p.wall)
                                                               : obstacle_force(def, solve, p.obstacle);
                values.push_back(f.x);
                values.push_back(f.y);
                break;
            }
        }
    }
    return values;
}

bool probes_need_boundaries(std::span<const ProbeDef> probes) {
    return std::any_of(probes.begin(), probes.end(), [](const ProbeDef& p) { return p.kind == ProbeKind::wall_force; });
}

}  // namespace otfluid
