// Surface tension (docs/math.md, "Surface tension", (C1)-(C10)): the free-surface arcs of each cell, the
// energy E = Σ σ_i L_i^arc with its partial derivatives in closed form, and the force through the transport.
#include "otfluid/surface_tension.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/stepper.hpp"
#include "cell_clipping.hpp"

namespace otfluid {

namespace {

constexpr double two_pi = 2.0 * std::numbers::pi;

double wrapped(double angle) {
    double a = std::fmod(angle, two_pi);
    if (a < 0.0) a += two_pi;
    return a;
}

// The arcs intersected with the allowed arc [start, start + angle] (0 < angle < 2π) whose ends are
// `from` and `to`: each arc meets it in at most two pieces (C2).
void clip_arcs(std::vector<SurfaceArc>& arcs, double start, double angle, SurfaceArcEnd from, SurfaceArcEnd to,
               std::vector<SurfaceArc>& scratch) {
    scratch.clear();
    for (const SurfaceArc& a : arcs) {
        if (a.full) {
            scratch.push_back({wrapped(start), angle, from, to, false});
            continue;
        }
        const double t0 = wrapped(start - a.start);
        for (const double shift : {t0, t0 - two_pi}) {
            const double lo = std::max(0.0, shift);
            const double hi = std::min(a.angle, shift + angle);
            if (!(hi > lo)) continue;
            scratch.push_back({wrapped(a.start + lo), hi - lo, shift > 0.0 ? from : a.from,
                               shift + angle < a.angle ? to : a.to, false});
        }
    }
    arcs.swap(scratch);
}

// Clips the circle's arcs to {u : u·d ≤ c} with d a unit direction, u the circle's outward normal: the
// arc |φ − φ_d| ≥ acos(c). False when nothing of the circle is left.
bool clip_to_half_plane(std::vector<SurfaceArc>& arcs, Vec2 d, double c, SurfaceArcEnd end,
                        std::vector<SurfaceArc>& scratch) {
    if (c >= 1.0) return true;
    if (c <= -1.0) {
        arcs.clear();
        return false;
    }
    const double beta = std::acos(c);
    const double direction = std::atan2(d.y, d.x);
    clip_arcs(arcs, direction + beta, two_pi - 2.0 * beta, end, end, scratch);
    return !arcs.empty();
}

Vec2 unit_at(double angle) { return {std::cos(angle), std::sin(angle)}; }
Vec2 tangent_of(Vec2 u) { return {-u.y, u.x}; }

// Each cell's neighbours in the diagram (both directions of every shared edge).
struct Neighbours {
    std::vector<int> first;   // cell i's neighbours are list[first[i] .. first[i + 1])
    std::vector<int> list;
};
Neighbours neighbours_of(const PowerDiagram& diagram) {
    Neighbours n;
    const std::size_t cells = diagram.cells.size();
    n.first.assign(cells + 1, 0);
    for (const SharedEdge& e : diagram.edges) {
        ++n.first[static_cast<std::size_t>(e.i) + 1];
        ++n.first[static_cast<std::size_t>(e.j) + 1];
    }
    for (std::size_t i = 0; i < cells; ++i) n.first[i + 1] += n.first[i];
    n.list.resize(static_cast<std::size_t>(n.first[cells]));
    std::vector<int> fill(n.first.begin(), n.first.end() - 1);
    for (const SharedEdge& e : diagram.edges) {
        n.list[static_cast<std::size_t>(fill[static_cast<std::size_t>(e.i)]++)] = e.j;
        n.list[static_cast<std::size_t>(fill[static_cast<std::size_t>(e.j)]++)] = e.i;
    }
    return n;
}

// Cell i's arcs into `arcs` (`scratch`: working memory, so that a loop over the cells allocates once).
void arcs_of(std::span<const Vec2> sites, std::span<const double> weights, const Box& box, std::size_t i,
             std::span<const int> neighbours, std::vector<SurfaceArc>& arcs, std::vector<SurfaceArc>& scratch) {
    arcs.clear();
    if (!(weights[i] > 0.0)) return;
    const double r = std::sqrt(weights[i]);
    const Vec2 y = sites[i];
    arcs.push_back({0.0, two_pi, {}, {}, true});
    // The power cell's half-plane against j on the circle (C2): u·d̂ ≤ (|d|² + w_i − w_j) / (2 r |d|).
    for (const int j : neighbours) {
        const Vec2 d = sites[static_cast<std::size_t>(j)] - y;
        const double distance = norm(d);
        if (!(distance > 0.0)) continue;
        const double c = (distance * distance + weights[i] - weights[static_cast<std::size_t>(j)]) / (2.0 * r * distance);
        if (!clip_to_half_plane(arcs, d / distance, c, {j, {}}, scratch)) return;
    }
    // The box's walls: n·(y + r u) ≤ n·wall.
    const std::array<std::pair<Vec2, double>, 4> walls{{{{-1.0, 0.0}, y.x - box.min.x},
                                                        {{1.0, 0.0}, box.max.x - y.x},
                                                        {{0.0, -1.0}, y.y - box.min.y},
                                                        {{0.0, 1.0}, box.max.y - y.y}}};
    for (const auto& [normal, distance] : walls)
        if (!clip_to_half_plane(arcs, normal, distance / r, {box_edge, normal}, scratch)) return;
}

std::span<const int> neighbours_of_cell(const Neighbours& n, std::size_t i) {
    return std::span<const int>(n.list).subspan(static_cast<std::size_t>(n.first[i]),
                                                static_cast<std::size_t>(n.first[i + 1] - n.first[i]));
}

}  // namespace

std::vector<SurfaceArc> free_surface_arcs(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                          std::span<const double> weights, const Box& box, std::size_t i) {
    if (diagram.cells.size() != sites.size() || weights.size() != sites.size() || i >= sites.size())
        throw Error("free-surface arcs: cell " + std::to_string(i) + " of a diagram of " +
                    std::to_string(diagram.cells.size()) + " cells, " + std::to_string(sites.size()) + " sites and " +
                    std::to_string(weights.size()) + " weights");
    std::vector<SurfaceArc> arcs, scratch;
    arcs_of(sites, weights, box, i, neighbours_of_cell(neighbours_of(diagram), i), arcs, scratch);
    return arcs;
}

SurfaceEnergy surface_energy(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                             const Box& box, std::span<const double> tension) {
    const std::size_t count = sites.size();
    if (diagram.cells.size() != count || weights.size() != count || tension.size() != count)
        throw Error("surface energy: a diagram of " + std::to_string(diagram.cells.size()) + " cells, " +
                    std::to_string(count) + " sites, " + std::to_string(weights.size()) + " weights and " +
                    std::to_string(tension.size()) + " tensions");
    // Each cell's terms first, in parallel: its own (∂E/∂r_i, ∂E/∂y_i) and those of the neighbours its
    // arcs end on; then summed in cell order, so that the result does not depend on the threads.
    struct Term {
        std::size_t j = 0;
        double d_radius = 0.0;   // ∂E/∂r_j; ∂E/∂w_j = ∂E/∂r_j / (2 r_j) at the end (C4)
        Vec2 d_site;
    };
    struct CellTerms {
        double energy = 0.0;
        Term own;
        std::size_t first = 0;   // its neighbours' terms: ends[first .. first + ends)
        std::size_t ends = 0;
    };
    const Neighbours n = neighbours_of(diagram);
    // A convex cell of m sides meets its circle in at most m arcs: at most 2 m ends on neighbours.
    std::vector<CellTerms> terms(count);
    std::size_t capacity = 0;
    for (std::size_t i = 0; i < count; ++i) {
        terms[i].first = capacity;
        capacity += 2 * (static_cast<std::size_t>(n.first[i + 1] - n.first[i]) + 4);
    }
    std::vector<Term> ends(capacity);
    const int cells = static_cast<int>(count);
#pragma omp parallel if (cells >= detail::parallel_min_cells)
    {
        std::vector<SurfaceArc> arcs, scratch;
#pragma omp for schedule(dynamic, 64)
        for (int c = 0; c < cells; ++c) {
            const std::size_t i = static_cast<std::size_t>(c);
            const double sigma = tension[i];
            if (!(sigma > 0.0) || !(diagram.cells[i].arc_length > 0.0)) continue;
            arcs_of(sites, weights, box, i, neighbours_of_cell(n, i), arcs, scratch);
            CellTerms& cell = terms[i];
            cell.own.j = i;
            const double r = std::sqrt(weights[i]);
            for (const SurfaceArc& arc : arcs) {
                // L = r θ: the radius at fixed ends (C3) ...
                cell.energy += sigma * r * arc.angle;
                cell.own.d_radius += sigma * arc.angle;
                if (arc.full) continue;
                // ... and each end's slide along the circle, r dφ = t·(dp − dy_i) (C5): +1 at the arc's end,
                // −1 at its start.
                for (const auto& [angle, end, sign] : {std::tuple{arc.start, arc.from, -1.0},
                                                       std::tuple{arc.start + arc.angle, arc.to, 1.0}}) {
                    const Vec2 u = unit_at(angle);
                    const Vec2 t = tangent_of(u);
                    const double s = sign * sigma;
                    // The end moves on circle i and on circle j (u·dp = dr_i + u·dy_i, u_j·dp = dr_j + u_j·dy_j)
                    // or on a wall (n·dp = 0).
                    Vec2 other = end.wall_normal;
                    if (end.neighbour >= 0) {
                        const std::size_t j = static_cast<std::size_t>(end.neighbour);
                        if (!(weights[j] > 0.0)) continue;
                        other = (sites[i] + r * u - sites[j]) / std::sqrt(weights[j]);
                    }
                    const double det = cross(u, other);
                    if (!(std::abs(det) > 1e-12)) continue;   // tangent: the end is not a crossing
                    const double c = dot(u, other);
                    if (end.neighbour >= 0)
                        ends[cell.first + cell.ends++] = {static_cast<std::size_t>(end.neighbour), s / det, (s / det) * other};
                    cell.own.d_radius -= s * c / det;
                    cell.own.d_site -= s * ((c / det) * u + t);
                }
            }
        }
    }
    SurfaceEnergy e;
    e.d_weights.assign(count, 0.0);
    e.d_sites.assign(count, Vec2{});
    std::vector<double> d_radius(count, 0.0);
    for (const CellTerms& cell : terms) {
        e.energy += cell.energy;
        for (std::size_t k = cell.first; k < cell.first + cell.ends; ++k) {
            const Term& term = ends[k];
            d_radius[term.j] += term.d_radius;
            e.d_sites[term.j] += term.d_site;
        }
        d_radius[cell.own.j] += cell.own.d_radius;
        e.d_sites[cell.own.j] += cell.own.d_site;
    }
    for (std::size_t i = 0; i < count; ++i)
        if (d_radius[i] != 0.0) e.d_weights[i] = d_radius[i] / (2.0 * std::sqrt(weights[i]));
    return e;
}

std::vector<Vec2> surface_tension_forces(OtSolver& solver, const OtResult& solve, std::span<const Vec2> sites,
                                         std::span<const double> target_areas, const OtDef& def,
                                         std::span<const double> tension) {
    const SurfaceEnergy e = surface_energy(solve.diagram, sites, solve.weights, def.box, tension);
    // (C6): the weights' response to the sites, by one solve with J_w (symmetric).
    const std::vector<double> multipliers = solver.solve_area_jacobian(solve, sites, e.d_weights, target_areas, def);
    if (multipliers.size() != sites.size())
        throw Error("surface tension: the area Jacobian could not be factorised or solved at " +
                    std::to_string(sites.size()) + " sites");
    const std::vector<Vec2> through = area_change_of_moves_transposed(solve.diagram, sites, multipliers);
    std::vector<Vec2> forces(sites.size());
    for (std::size_t i = 0; i < forces.size(); ++i) forces[i] = through[i] - e.d_sites[i];
    return forces;
}

// ---- The stepper's rule (stepper.hpp).

bool has_surface_tension(const StepperDef& def) {
    return std::any_of(def.surface_tensions.begin(), def.surface_tensions.end(), [](double s) { return s > 0.0; });
}

void check_surface_tension(const StepperDef& def) {
    const std::size_t count = def.surface_tensions.size();
    if (count != 0 && count != 1 && count != def.densities.size())
        throw Error("stepper: " + std::to_string(count) + " surface tensions for " +
                    std::to_string(def.densities.size()) + " fluids");
    for (std::size_t f = 0; f < count; ++f) {
        const double sigma = def.surface_tensions[f];
        if (!std::isfinite(sigma) || sigma < 0.0)
            throw Error("stepper: the surface tension of fluid " + std::to_string(f) + " is " + format_double(sigma) +
                        "; it must be finite and ≥ 0");
    }
    if (!has_surface_tension(def)) return;
    if (!def.free_surface)
        throw Error("stepper: surface tension needs a free surface, but the fluid fills the box");
    if (!def.obstacles.empty()) throw Error("stepper: surface tension with obstacles is not supported");
}

std::vector<double> site_tensions(const StepperDef& def, std::span<const int> fluid) {
    std::vector<double> tension(def.target_areas.size(), 0.0);
    if (def.surface_tensions.empty()) return tension;
    for (std::size_t i = 0; i < tension.size(); ++i)
        tension[i] = def.surface_tensions.size() == 1 ? def.surface_tensions[0]
                                                      : def.surface_tensions[static_cast<std::size_t>(fluid[i])];
    return tension;
}

void add_surface_tension(const StepperDef& def, std::span<const int> fluid, OtSolver& solver, const OtResult& solve,
                         std::span<const Vec2> positions, std::span<Vec2> accelerations) {
    if (!has_surface_tension(def)) return;
    const std::vector<double> tension = site_tensions(def, fluid);
    const std::vector<Vec2> forces =
        surface_tension_forces(solver, solve, positions, def.target_areas, ot_def(def), tension);
    for (std::size_t i = 0; i < accelerations.size(); ++i)
        accelerations[i] += forces[i] / (density_of(def, fluid, i) * def.target_areas[i]);
}

double surface_energy_of(const StepperDef& def, std::span<const int> fluid, const PowerDiagram& diagram) {
    if (!has_surface_tension(def)) return 0.0;
    const std::vector<double> tension = site_tensions(def, fluid);
    double energy = 0.0;
    for (std::size_t i = 0; i < tension.size(); ++i) energy += tension[i] * diagram.cells[i].arc_length;
    return energy;
}

double capillary_wave_time(double density, double cell_size, double tension) {
    const double h = cell_size;
    return std::sqrt(density * h * h * h / (std::numbers::pi * std::numbers::pi * std::numbers::pi * tension));
}

}  // namespace otfluid
