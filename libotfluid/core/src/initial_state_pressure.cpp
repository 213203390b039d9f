// The pressurised start (docs/math.md, "Pressurised start" (I1)-(I6)): the pressure a flow needs at t = 0,
// from the pressure Poisson problem on the power diagram (finite volumes on the cells, the area Jacobian
// (N1)-(N2) its matrix), the acceleration a = g − ∇p/ρ it gives, and the sites moved so that the springs
// hold it from the first step: x = c(x) − ε² ρ (a − g), by settle_to_rest's fixed-point iteration; with
// surface tension, balanced against its force by damped steps instead ((D1)-(D5)).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "initial_state_internal.hpp"
#include "otfluid/error.hpp"
#include "otfluid/initial_state.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/surface_tension.hpp"

namespace otfluid {

namespace {

// 1/ρ on the face between two cells: the two half-cells in series, 2 / (ρ_i + ρ_j) (eq. (I3)).
double face_mobility(double rho_i, double rho_j) { return 2.0 / (rho_i + rho_j); }

// An arc of cell i's disk (centre x_i, radius r) from angle θ0 over the sweep Δ counter-clockwise: its
// ∫ n ds and ∫ n nᵀ ds, n = (cos θ, sin θ), ds = r dθ (for the arcs' terms of (I5)).
struct ArcIntegrals {
    Vec2 normal;                  // ∫ n ds
    double nxx = 0.0, nxy = 0.0, nyy = 0.0;   // ∫ n nᵀ ds
};
ArcIntegrals arc_integrals(double radius, double theta0, double sweep) {
    const double theta1 = theta0 + sweep;
    const double s0 = std::sin(theta0), c0 = std::cos(theta0), s1 = std::sin(theta1), c1 = std::cos(theta1);
    const double double_sin = 0.25 * (std::sin(2.0 * theta1) - std::sin(2.0 * theta0));
    ArcIntegrals arc;
    arc.normal = radius * Vec2{s1 - s0, c0 - c1};
    arc.nxx = radius * (0.5 * sweep + double_sin);
    arc.nyy = radius * (0.5 * sweep - double_sin);
    arc.nxy = radius * 0.5 * (s1 * s1 - s0 * s0);
    return arc;
}

// The sweep of the arc piece from `start` to `end` about `centre`; a cell with a single arc takes its whole
// arc length (a lone disk's arc starts and ends at one point).
double arc_sweep(const Cell& cell, int arcs, double radius, Vec2 centre, Vec2 start, Vec2 end) {
    if (arcs == 1 && radius > 0.0) return cell.arc_length / radius;
    const Vec2 a = start - centre, b = end - centre;
    double sweep = std::atan2(cross(a, b), dot(a, b));
    if (sweep < 0.0) sweep += 2.0 * std::numbers::pi;
    return sweep;
}

// Whether the arc piece of cell i centred on direction `normal` is air inside the fluid rather than its
// free surface (I4): the fluid is the union of the disks, so the arc faces interior air when the ray from
// its middle outwards meets another disk within `reach` (2 h). Only the cells two edges away are tried.
bool faces_interior_air(std::size_t i, Vec2 middle, Vec2 normal, double reach, std::span<const Vec2> sites,
                        std::span<const double> weights, const std::vector<std::vector<int>>& neighbours) {
    const auto meets = [&](int j) {
        if (static_cast<std::size_t>(j) == i || !(weights[static_cast<std::size_t>(j)] > 0.0)) return false;
        const Vec2 to = sites[static_cast<std::size_t>(j)] - middle;
        const double along = std::clamp(dot(to, normal), 0.0, reach);
        return squared_norm(to - along * normal) <= weights[static_cast<std::size_t>(j)];
    };
    for (const int j : neighbours[i]) {
        if (meets(j)) return true;
        for (const int k : neighbours[static_cast<std::size_t>(j)])
            if (meets(k)) return true;
    }
    return false;
}

// A 2 × 2 matrix, row-major, for the arcs' moments M = ∫ (y − c) nᵀ ds.
struct Matrix2 {
    double xx = 0.0, xy = 0.0, yx = 0.0, yy = 0.0;
};

// The sites at the balance of the springs, the fixed offsets d and the surface-tension force (D2):
//   A_i = (c_i − x_i − d_i) / (ε² ρ_i) + f_i / (ρ_i λ_i) = 0,
// the minimum of the springs' and the surface's energy plus the offsets' linear potential, by FIRE
// (Bitzek et al. 2006): damped inertial steps whose velocity is turned towards the force and reset when it
// climbs (D4). The fixed-point iteration of (I6) diverges here: the capillary waves of the cell size are
// σ k³ ε² ≈ 10–100 times stiffer than the springs at k = π/h (D3).
StackSettling capillary_rest(std::vector<Vec2>& positions, std::vector<double>& weights,
                             std::span<const double> target_areas, std::span<const double> densities,
                             std::span<const Vec2> offsets, const PressurisedStartDef& def, double target_residual) {
    const std::size_t n = positions.size();
    OtDef ot = def.ot;
    ot.keep_boundaries = false;
    ot.edge_midpoints = true;   // (C7)
    double area = 0.0, rho_min = densities.empty() ? 1.0 : densities[0], sigma_max = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        area += target_areas[i];
        rho_min = std::min(rho_min, densities[i]);
        sigma_max = std::max(sigma_max, def.tensions[i]);
    }
    const double h = std::sqrt(area / static_cast<double>(std::max<std::size_t>(n, 1)));
    const double eps2 = def.epsilon * def.epsilon;
    // The fastest mode (D4): the springs' 1/(ε√ρ) or the cell-size capillary wave's sqrt(σ π³/(ρ h³)).
    const double omega = 1.0 / std::min(def.epsilon * std::sqrt(rho_min), capillary_wave_time(rho_min, h, sigma_max));
    // Symplectic Euler is stable for ω dt < 2; 1.5 took the fewest iterations on a disk of 300 (D4).
    const double dt_max = 1.5 / omega, dt_min = 1e-4 / omega;
    // FIRE's constants as its authors give them.
    constexpr int delay = 5;
    constexpr double grow = 1.1, shrink = 0.5, alpha_start = 0.1, alpha_decay = 0.99;
    double dt = 0.1 / omega, alpha = alpha_start;
    int since_climb = 0;
    std::vector<Vec2> velocities(n), accelerations(n), previous = positions;
    std::vector<double> previous_weights = weights;
    OtSolver solver;
    StackSettling settling;
    const double margin = 1e-9 * std::max(ot.box.width(), ot.box.height());
    for (int iteration = 0; iteration <= def.max_capillary_iterations; ++iteration) {
        const OtResult result = solver.solve(positions, target_areas, ot, weights);
        if (!result.converged()) {
            // A step that broke the transport (a cell hidden): back to the last good sites, at rest, half the step.
            positions = previous;
            weights = previous_weights;
            std::fill(velocities.begin(), velocities.end(), Vec2{});
            dt *= shrink;
            alpha = alpha_start;
            since_climb = 0;
            if (iteration == 0 || dt < dt_min) {
                settling.warning = "the OT solve " + std::string(to_string(result.status)) + ": " + result.reason;
                return settling;
            }
            continue;
        }
        weights = result.weights;
        previous = positions;
        previous_weights = weights;
        const std::vector<Vec2> forces = surface_tension_forces(solver, result, positions, target_areas, ot, def.tensions);
        double residual = 0.0, power = 0.0, speed2 = 0.0, force2 = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            const double rho = densities[i];
            const Vec2 spring = result.diagram.cells[i].centroid - positions[i] - offsets[i];
            accelerations[i] = spring / (eps2 * rho) + forces[i] / (rho * target_areas[i]);
            residual = std::max(residual, norm(accelerations[i]) * eps2 * rho / h);
            const double m = rho * target_areas[i];
            power += m * dot(accelerations[i], velocities[i]);
            speed2 += m * squared_norm(velocities[i]);
            force2 += m * squared_norm(accelerations[i]);
        }
        settling.iterations = iteration;
        settling.residual = residual;
        if (residual <= target_residual || iteration == def.max_capillary_iterations) break;
        if (power > 0.0) {
            const double mix = force2 > 0.0 ? alpha * std::sqrt(speed2 / force2) : 0.0;
            for (std::size_t i = 0; i < n; ++i) velocities[i] = (1.0 - alpha) * velocities[i] + mix * accelerations[i];
            if (++since_climb > delay) {
                dt = std::min(grow * dt, dt_max);
                alpha *= alpha_decay;
            }
        } else {
            std::fill(velocities.begin(), velocities.end(), Vec2{});
            dt *= shrink;
            alpha = alpha_start;
            since_climb = 0;
        }
        for (std::size_t i = 0; i < n; ++i) {
            velocities[i] += dt * accelerations[i];
            Vec2& x = positions[i];
            x += dt * velocities[i];
            x.x = std::clamp(x.x, ot.box.min.x + margin, ot.box.max.x - margin);
            x.y = std::clamp(x.y, ot.box.min.y + margin, ot.box.max.y - margin);
        }
    }
    return settling;
}

}  // namespace

FlowPressure flow_pressure(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                           bool free_surface, std::span<const double> densities,
                           std::span<const VelocityGradient> gradients, Vec2 g) {
    const std::size_t n = sites.size();
    if (diagram.cells.size() != n || weights.size() != n || densities.size() != n || gradients.size() != n)
        throw Error("flow pressure: " + std::to_string(n) + " sites but " + std::to_string(diagram.cells.size()) +
                    " cells, " + std::to_string(weights.size()) + " weights, " + std::to_string(densities.size()) +
                    " densities and " + std::to_string(gradients.size()) + " velocity gradients");
    if (!diagram.obstacle_terms.empty()) throw Error("flow pressure: a diagram with obstacles is not supported");
    double fluid_area = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        if (!diagram.cells[i].empty() && diagram.cells[i].boundary.empty())
            throw Error("flow pressure: cell " + std::to_string(i) + " has no boundary (build the diagram with keep_boundaries)");
        fluid_area += diagram.cells[i].area;
    }
    const double reach = 2.0 * std::sqrt(fluid_area / static_cast<double>(std::max<std::size_t>(n, 1)));
    std::vector<std::vector<int>> neighbours(n);
    for (const SharedEdge& e : diagram.edges) {
        neighbours[static_cast<std::size_t>(e.i)].push_back(e.j);
        neighbours[static_cast<std::size_t>(e.j)].push_back(e.i);
    }

    // Each cell's boundary pieces other than shared edges (I4): walls (no flux of a), arcs of the free surface
    // (p = 0 at distance r_i) and arcs that face air inside the fluid (no flux of ∇p).
    struct Outline {
        Vec2 wall_normal;          // ∮_walls n ds
        Vec2 wall_moment;          // ∮_walls (y − c)(−g·n) ds
        double surface_length = 0.0;
        Vec2 surface_normal;       // ∫_surface arcs n ds
        Matrix2 interior;          // ∫_interior arcs (y − c) nᵀ ds
    };
    std::vector<Outline> outlines(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        Outline& o = outlines[i];
        const Vec2 x = sites[i], c = cell.centroid;
        const double radius = std::sqrt(std::max(weights[i], 0.0));
        const std::size_t m = cell.boundary.size();
        int arcs = 0;
        for (const CellVertex& v : cell.boundary) arcs += v.neighbour == arc_edge;
        for (std::size_t k = 0; k < m; ++k) {
            const CellVertex& v = cell.boundary[k];
            const Vec2 a = v.start, b = cell.boundary[(k + 1) % m].start;
            if (v.neighbour == box_edge) {
                const Vec2 normal_length{b.y - a.y, a.x - b.x};   // ℓ n, outward of a counter-clockwise boundary
                o.wall_normal += normal_length;
                o.wall_moment += (-dot(g, normal_length)) * (0.5 * (a + b) - c);
            } else if (v.neighbour == arc_edge && free_surface && radius > 0.0) {
                const Vec2 from = a - x;
                const double theta0 = std::atan2(from.y, from.x);
                const double sweep = arc_sweep(cell, arcs, radius, x, a, b);
                const ArcIntegrals arc = arc_integrals(radius, theta0, sweep);
                const double middle_angle = theta0 + 0.5 * sweep;
                const Vec2 middle_normal{std::cos(middle_angle), std::sin(middle_angle)};
                if (faces_interior_air(i, x + radius * middle_normal, middle_normal, reach, sites, weights, neighbours)) {
                    // ∫ (y − c) nᵀ ds with y = x_i + r n: (x_i − c) Nᵀ + r ∫ n nᵀ ds.
                    const Vec2 d = x - c;
                    o.interior.xx += d.x * arc.normal.x + radius * arc.nxx;
                    o.interior.xy += d.x * arc.normal.y + radius * arc.nxy;
                    o.interior.yx += d.y * arc.normal.x + radius * arc.nxy;
                    o.interior.yy += d.y * arc.normal.y + radius * arc.nyy;
                } else {
                    o.surface_length += radius * sweep;
                    o.surface_normal += arc.normal;
                }
            }
        }
    }

    // The matrix of (I3): off the diagonal 4 J_ij / (ρ_i + ρ_j) = −ℓ_ij / (ρ_ij d_ij) from the area Jacobian
    // (N1); on the diagonal the negated row sum plus L_i^surface / (ρ_i r_i), the free surface's arcs (N2).
    const std::vector<JacobianEntry> jacobian = area_jacobian(diagram, sites, weights, free_surface);
    std::vector<double> diagonal(n, 0.0);
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(jacobian.size() + n);
    for (const JacobianEntry& e : jacobian) {
        if (e.row == e.col) continue;
        const auto i = static_cast<std::size_t>(e.row), j = static_cast<std::size_t>(e.col);
        const double value = 2.0 * e.value * face_mobility(densities[i], densities[j]);
        triplets.emplace_back(e.row, e.col, value);
        diagonal[i] -= value;
    }
    // The right-hand side of (I3): λ_i tr((∇u)²)_i + g · ∮_walls n ds (the walls hold the fluid up).
    Eigen::VectorXd rhs(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = diagram.cells[i];
        const double radius = std::sqrt(std::max(weights[i], 0.0));
        if (outlines[i].surface_length > 0.0) diagonal[i] += outlines[i].surface_length / (densities[i] * radius);
        rhs[static_cast<Eigen::Index>(i)] = cell.area * gradients[i].trace_of_square() + dot(g, outlines[i].wall_normal);
        if (cell.empty() || !(diagonal[i] > 0.0)) {
            diagonal[i] = 1.0;   // an empty cell, or one without neighbours or surface: p = 0
            rhs[static_cast<Eigen::Index>(i)] = 0.0;
        }
    }
    // Without a free surface p is known up to a constant: the right-hand side made compatible (mean 0) and
    // p_0 = 0 pinned.
    if (!free_surface) {
        const double mean = rhs.mean();
        rhs.array() -= mean;
        rhs[0] = 0.0;
        diagonal[0] = 1.0;
        std::erase_if(triplets, [](const Eigen::Triplet<double>& t) { return t.row() == 0 || t.col() == 0; });
    }
    for (std::size_t i = 0; i < n; ++i) triplets.emplace_back(static_cast<int>(i), static_cast<int>(i), diagonal[i]);
    Eigen::SparseMatrix<double> matrix(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    matrix.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(matrix);
    if (solver.info() != Eigen::Success) throw Error("flow pressure: the pressure Poisson matrix is singular");
    const Eigen::VectorXd p = solver.solve(rhs);
    if (solver.info() != Eigen::Success || !p.allFinite()) throw Error("flow pressure: the pressure Poisson solve failed");

    FlowPressure flow;
    flow.pressure.assign(p.data(), p.data() + n);
    flow.accelerations.assign(n, g);
    // a_i = g + b_i, b = −∇p/ρ averaged over the cell by Green–Gauss about the centroid (I5):
    // λ_i b_i = ∮ (y − c_i)(b·n) ds, b·n from the fluxes of (I3) on the faces and the surface arcs, −g·n on
    // the walls (a·n = 0), b_i·n on the arcs facing interior air; exact for a linear p.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        const Outline& o = outlines[i];
        const Vec2 x = sites[i], c = cell.centroid;
        const double rho = densities[i], p_i = flow.pressure[i];
        const std::size_t m = cell.boundary.size();
        Vec2 sum = o.wall_moment;
        for (std::size_t k = 0; k < m; ++k) {
            const CellVertex& v = cell.boundary[k];
            if (v.neighbour < 0) continue;
            const Vec2 a = v.start, b = cell.boundary[(k + 1) % m].start;
            const auto j = static_cast<std::size_t>(v.neighbour);
            const double distance = norm(sites[j] - x);
            if (!(distance > 0.0)) continue;
            const double flux = -(flow.pressure[j] - p_i) * face_mobility(rho, densities[j]) / distance;
            sum += (norm(b - a) * flux) * (0.5 * (a + b) - c);
        }
        if (o.surface_length > 0.0) {
            // b·n = p_i / (ρ_i r_i) on the surface arcs, y = x_i + r n.
            const double radius = std::sqrt(std::max(weights[i], 0.0));
            const double beta = p_i / (rho * radius);
            sum += beta * (o.surface_length * (x - c) + radius * o.surface_normal);
        }
        // (λ I − M_interior) b = sum.
        const double axx = cell.area - o.interior.xx, axy = -o.interior.xy, ayx = -o.interior.yx,
                     ayy = cell.area - o.interior.yy;
        const double det = axx * ayy - axy * ayx;
        const Vec2 b = det != 0.0 ? Vec2{(ayy * sum.x - axy * sum.y) / det, (axx * sum.y - ayx * sum.x) / det}
                                  : sum / cell.area;
        flow.accelerations[i] = g + b;
    }
    return flow;
}

namespace {

// Where the settlings of (I6) and (I7) stop: 10⁻⁶ h of a site is 10⁻⁶ h/ε² of acceleration, far below the
// discretisation of a (I5).
constexpr double settled_residual = 1e-6;

// (I7): a fluid at rest among obstacles. Its acceleration is 0 whatever the obstacles' shapes, so the springs
// hold d_i = −ε² ρ_i g everywhere and no Poisson problem is needed (flow_pressure's has no obstacle faces):
// the sites settle to x = c(x) − d by the iteration of (I6), in one pass since d does not depend on them.
PressurisedStart start_at_rest_among_obstacles(std::vector<Vec2>& positions, std::vector<double>& weights,
                                               std::span<const double> target_areas, std::span<const double> densities,
                                               std::span<const VelocityGradient> gradients,
                                               const PressurisedStartDef& def) {
    const auto moving = [](const VelocityGradient& d) { return d.xx != 0.0 || d.xy != 0.0 || d.yx != 0.0 || d.yy != 0.0; };
    if (std::any_of(gradients.begin(), gradients.end(), moving))
        throw Error("pressurised start: with obstacles only a fluid at rest is supported (its velocity gradient is not 0)");
    const double eps2 = def.epsilon * def.epsilon;
    std::vector<Vec2> offsets(positions.size());
    for (std::size_t i = 0; i < offsets.size(); ++i) offsets[i] = -(eps2 * densities[i]) * def.gravity;
    PressurisedStart start;
    start.settling = detail::settle_to_offsets(positions, weights, target_areas, def.ot, def.max_iterations, offsets,
                                               settled_residual);
    start.flow.accelerations.assign(positions.size(), Vec2{});
    return start;
}

}  // namespace

PressurisedStart pressurised_start(std::vector<Vec2>& positions, std::vector<double>& weights,
                                   std::span<const double> target_areas, std::span<const double> densities,
                                   std::span<const VelocityGradient> gradients, const PressurisedStartDef& def) {
    if (!(def.epsilon > 0.0) || !std::isfinite(def.epsilon)) throw Error("pressurised start: ε must be positive");
    if (!def.tensions.empty() && def.tensions.size() != positions.size())
        throw Error("pressurised start: " + std::to_string(def.tensions.size()) + " surface tensions for " +
                    std::to_string(positions.size()) + " particles");
    const bool capillary = std::any_of(def.tensions.begin(), def.tensions.end(), [](double s) { return s > 0.0; });
    if (!def.ot.obstacles.empty()) {
        if (capillary) throw Error("pressurised start: surface tension with obstacles is not supported");
        return start_at_rest_among_obstacles(positions, weights, target_areas, densities, gradients, def);
    }
    // The pressure and acceleration on the OT diagram at the current sites (boundaries kept for (I4)-(I5)).
    OtDef flow_def = def.ot;
    flow_def.keep_boundaries = true;
    flow_def.solver.method = OtMethod::newton;
    flow_def.solver.tolerance = std::min(flow_def.solver.tolerance, 1e-11);
    OtSolver solver;
    PressurisedStart start;
    const auto flow_at = [&](std::vector<Vec2>& sites) {
        const OtResult result = solver.solve(sites, target_areas, flow_def, weights);
        if (!result.converged()) {
            start.settling.warning = "the OT solve " + std::string(to_string(result.status)) + ": " + result.reason;
            return false;
        }
        weights = result.weights;
        start.flow = flow_pressure(result.diagram, sites, result.weights, def.ot.free_surface, densities, gradients,
                                   def.gravity);
        return true;
    };
    // (I6) with the offsets d_i = ε² ρ_i (a_i − g) of the diagram the pass starts from, held fixed while the
    // sites settle (as the sags of (H9)): with offsets recomputed at every iterate any outline of the fluid
    // would be a fixed point (its a accelerating it there), and the iteration drifts along them. Fixed
    // offsets pin the outline to the one whose pressure they hold; a second pass takes a from the settled
    // diagram (the layout's has air inside, (I4)).
    constexpr int passes = 2;
    const double eps2 = def.epsilon * def.epsilon;
    // 10⁻³ h: the balance with the surface force is a minimum found by damped steps (D4), which creep
    // below that where a few cells sit near tangent circles; 10⁻³ h left a kinetic energy below 10⁻⁵ of the
    // surface's on the disk of (D5).
    constexpr double capillary_residual = 1e-3;
    std::vector<Vec2> offsets(positions.size());
    int iterations = 0;
    for (int pass = 0; pass < passes; ++pass) {
        if (!flow_at(positions)) return start;
        for (std::size_t i = 0; i < offsets.size(); ++i)
            offsets[i] = (eps2 * densities[i]) * (start.flow.accelerations[i] - def.gravity);
        start.settling = capillary
                             ? capillary_rest(positions, weights, target_areas, densities, offsets, def, capillary_residual)
                             : detail::settle_to_offsets(positions, weights, target_areas, def.ot, def.max_iterations,
                                                         offsets, settled_residual);
        iterations += start.settling.iterations;
        start.settling.iterations = iterations;
        if (!start.settling.warning.empty()) return start;
    }
    // The pressure and acceleration at the sites the run starts from, and its weights.
    (void)flow_at(positions);
    return start;
}

}  // namespace otfluid
