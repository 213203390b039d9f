// A liquid without surface tension, studied (docs/validation.md, "A liquid without surface tension"): can
// the free-fall foam of (A4) go without spoiling the exact free fall (V1)? Candidates, side by side:
//   baseline   the free surface as it is: cells clipped by their disks;
//   epsilon    the same with a scene-level ε from N, h/ε = 0.4 or 0.2;
//   ghosts-*   massless ghost air sites on a hexagonal lattice of the fluid's spacing that moves with the
//              fluid's centre of mass, re-placed every step (the points in the box farther than `exclusion`
//              cell sizes from every particle), so that the fluid and ghost cells tile the box and
//              the fluid cells tile the fluid's region. The ghosts have no mass, no velocity and no spring;
//              each has an equal share of the air's area as its target.
//     -spring        the particles feel the spring of (S1) to the centroids of their cells as tiled;
//     -balanced      as -spring, less the net force of the fluid–ghost faces, −Σ (p̄_f − p_0) ℓ_f n_f over
//              them, shared out as a uniform acceleration (massless air exerts none on a closed body: its
//              pressure is uniform), so that the total force is the walls' and a free fall is exact;
//     -centroidal    as -spring, but the ghosts are kept from step to step and moved to their cells'
//              centroids before each step's final solve (Lloyd: `relax` solves), so that the air they stand
//              for is at rest and force-free, as massless air is;
//     -zero-pressure the fluid's pressure is taken as zero on its faces with ghosts (the free-surface
//              condition of (S6)): particle i feels −Σ (p̄_f − p_0) ℓ_f n_f over its faces with fluid cells
//              and walls, p_0 the mean pressure on the fluid–ghost faces. Inner faces cancel in pairs, so
//              without walls the total force is zero and the centre of mass falls on the closed form (V1).
//   ghosts-band   (docs/math.md (F1)-(F5)) ghosts only in a band `layers` cell sizes wide outside the
//              exclusion distance, all at ONE fixed weight w_g = `weight` · λ, with no area target and no
//              Newton unknown: the free surface (disks, air weight 0) stays on and clips every cell, ghosts
//              included, so the air beyond the band is the free surface's. The band is a container at the
//              pressure w_g sets: the fluid's weights sit near w_g, above the R² of (A4), so the fluid's own
//              disks cover their cells. Newton runs on the fluid's weights alone (solve_fluid_weights); the
//              forces are -balanced's, with p_0 the mean pressure on the fluid–ghost faces (F4).
//     -fade          as -band, a ghost's weight lowered towards the fluid so that ghosts fade in and out
//              instead of appearing and vanishing at full size (F6);
//     -mirror        as -band, the ghosts put along each surface particle's outward normal (F5);
//     -uniform       as -fade, the surface particles feel p_0 on their ghost faces instead of the
//              balancing acceleration (F7).
// Unlike "air as matter" (case_air_remedy.cpp) the air has no mass to drag the drop and no springs to
// hold it. Measured on the drop in free fall (and weightless for 2 s): the centre of mass against the
// closed form, the fluid fraction inside the fluid's outline, the growth of the drop's outline (a·b/R² from
// its inertia), the particles' speed relative to the centre of mass and the wall time; then the balanced
// ghosts on the elliptical drop and the dam break of case_air_remedy.cpp.
#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <unordered_map>

#include "otfluid/diagnostics.hpp"
#include "otfluid/format.hpp"
#include "validate.hpp"

namespace otfluid_validate {

using otfluid::Vec2;

namespace {

constexpr double g = 9.81;

// The header's ghost variants.
enum class GhostMode { spring, balanced, centroidal, zero_pressure, band };

// The band of -band: its width beyond the exclusion distance and the ghosts' shared weight, in cell sizes
// h = sqrt(λ) and in λ.
struct Band {
    double layers = 0.0;
    double weight = 0.0;
    bool mirror = false;   // -mirror: the ghosts mirror the surface particles instead (F5)
    double fade = 0.0;     // -fade: over this many cell sizes outside the exclusion distance, a ghost's weight
                           // falls towards the fluid, so that it vanishes before it is taken out (F6)
    bool uniform_surface = false;   // -uniform: p_0 on every fluid–ghost face instead of the balancing
                                    // acceleration (F7)
};

// x solving A x = b by conjugate gradients preconditioned by A's diagonal, A symmetric positive definite
// given as its diagonal and, per row, its off-diagonal entries; to a residual of `tolerance` · |b|.
std::vector<double> conjugate_gradient(std::span<const double> diagonal, const std::vector<std::vector<std::pair<std::size_t, double>>>& rows,
                                       std::span<const double> b, double tolerance) {
    const std::size_t n = b.size();
    const auto apply = [&](const std::vector<double>& x, std::vector<double>& y) {
        for (std::size_t i = 0; i < n; ++i) {
            double sum = diagonal[i] * x[i];
            for (const auto& [j, a] : rows[i]) sum += a * x[j];
            y[i] = sum;
        }
    };
    const auto dot = [&](const std::vector<double>& u, const std::vector<double>& v) {
        double sum = 0.0;
        for (std::size_t i = 0; i < n; ++i) sum += u[i] * v[i];
        return sum;
    };
    std::vector<double> x(n, 0.0), r(b.begin(), b.end()), z(n), p(n), q(n);
    for (std::size_t i = 0; i < n; ++i) z[i] = r[i] / diagonal[i];
    p = z;
    double rz = dot(r, z);
    const double stop = tolerance * tolerance * dot(r, r);
    for (std::size_t k = 0; k < 4 * n + 100 && dot(r, r) > stop; ++k) {
        apply(p, q);
        const double alpha = rz / dot(p, q);
        for (std::size_t i = 0; i < n; ++i) {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
            z[i] = r[i] / diagonal[i];
        }
        const double next = dot(r, z);
        for (std::size_t i = 0; i < n; ++i) p[i] = z[i] + (next / rz) * p[i];
        rz = next;
    }
    return x;
}

// (F3) The weights of the first targets.size() sites (the fluid) for which their cells have their target
// areas, the other sites' weights (the ghosts') held where they are given: damped Newton, with the area
// Jacobian of (N1)-(N2) restricted to the fluid's rows and columns, which is the derivative at fixed ghost
// weights (the ghosts' couplings stay on the diagonal). Diagonally dominant, strictly in the rows of the
// cells that touch a ghost or an arc, so positive definite; a step is halved until no fluid cell is empty
// and the relative ℓ2 area error falls by (1 − α/2) (Kitagawa, Mérigot & Thibert's test).
otfluid::OtResult solve_fluid_weights(std::span<const Vec2> sites, std::vector<double> weights, std::span<const double> targets,
                                      const otfluid::DiagramDef& diagram_def, double tolerance, int max_evaluations) {
    const std::size_t n = targets.size();
    otfluid::OtResult result;
    const auto errors = [&](const otfluid::PowerDiagram& diagram, double& max_error, bool& hidden) {
        double sum = 0.0;
        max_error = 0.0;
        hidden = false;
        for (std::size_t i = 0; i < n; ++i) {
            const double e = (diagram.cells[i].area - targets[i]) / targets[i];
            sum += e * e;
            max_error = std::max(max_error, std::abs(e));
            hidden = hidden || diagram.cells[i].empty();
        }
        return std::sqrt(sum);
    };
    result.diagram = otfluid::compute_power_diagram(sites, weights, diagram_def);
    result.evaluations = 1;
    double max_error = 0.0;
    bool hidden = false;
    double error = errors(result.diagram, max_error, hidden);
    if (hidden) {
        result.status = otfluid::OtStatus::failed;
        result.reason = "the start hides a fluid cell";
        return result;
    }
    while (max_error > tolerance) {
        if (result.evaluations >= max_evaluations) {
            result.status = otfluid::OtStatus::limit_reached;
            result.reason = "limit reached";
            break;
        }
        std::vector<double> diagonal(n, 0.0), rhs(n);
        std::vector<std::vector<std::pair<std::size_t, double>>> rows(n);
        for (const otfluid::SharedEdge& e : result.diagram.edges) {
            const std::size_t i = static_cast<std::size_t>(e.i), j = static_cast<std::size_t>(e.j);
            const double distance = otfluid::norm(sites[j] - sites[i]);
            if (!(e.length > 0.0) || !(distance > 0.0)) continue;
            const double c = e.length / (2.0 * distance);   // −∂|C_i|/∂w_j (N1)
            if (i < n) diagonal[i] += c;
            if (j < n) diagonal[j] += c;
            if (i < n && j < n) {
                rows[i].emplace_back(j, -c);
                rows[j].emplace_back(i, -c);
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            const otfluid::Cell& cell = result.diagram.cells[i];
            if (cell.arc_length > 0.0 && weights[i] > 0.0) diagonal[i] += cell.arc_length / (2.0 * std::sqrt(weights[i]));   // (N2)
            rhs[i] = targets[i] - cell.area;
        }
        const std::vector<double> step = conjugate_gradient(diagonal, rows, rhs, 1e-3 * std::min(1.0, max_error));
        bool accepted = false;
        for (double alpha = 1.0; alpha > 1e-6 && result.evaluations < max_evaluations; alpha /= 2.0) {
            std::vector<double> trial = weights;
            for (std::size_t i = 0; i < n; ++i) trial[i] += alpha * step[i];
            otfluid::PowerDiagram diagram = otfluid::compute_power_diagram(sites, trial, diagram_def);
            ++result.evaluations;
            double trial_max = 0.0;
            const double trial_error = errors(diagram, trial_max, hidden);
            if (hidden || trial_error > (1.0 - alpha / 2.0) * error) continue;
            weights = std::move(trial);
            result.diagram = std::move(diagram);
            error = trial_error;
            max_error = trial_max;
            ++result.newton_steps;
            accepted = true;
            break;
        }
        if (!accepted) {
            result.status = otfluid::OtStatus::stopped_early;
            result.reason = "the damping failed";
            break;
        }
    }
    if (max_error <= tolerance) result.status = otfluid::OtStatus::converged;
    result.max_relative_area_error = max_error;
    result.weights = std::move(weights);
    return result;
}

// Steps a simulation's fluid with ghost air sites instead of a free surface (the header's "ghosts"), by
// symplectic Euler as (S1)-(S2), one fluid.
class GhostAir {
public:
    static constexpr int relax = 2;           // Lloyd solves per step (centroidal)
    static constexpr int initial_relax = 10;  // and before the first step

    GhostAir(const otfluid::Simulation& simulation, double exclusion, GhostMode mode, Band band = {})
        : mode_(mode), def_(simulation.stepper), positions_(simulation.state.positions), velocities_(simulation.state.velocities) {
        fluid_count_ = positions_.size();
        double area = 0.0;
        for (const double a : def_.target_areas) area += a;
        cell_ = std::sqrt(area / static_cast<double>(fluid_count_));
        fluid_area_ = area;
        exclusion_ = exclusion * cell_;
        // Over the box grown by its size on every side, so that the lattice moved with the fluid covers it.
        const Vec2 size{def_.box.width(), def_.box.height()};
        lattice_ = hexagonal_points(otfluid::Box{def_.box.min - size, def_.box.max + size},
                                   std::sqrt(area / static_cast<double>(fluid_count_) / (std::sqrt(3.0) / 2.0)));
        origin_ = centre_of_mass();
        lattice_weights_.assign(lattice_.size(), 0.0);
        ot_ = otfluid::ot_def(def_, true);
        ot_.free_surface = false;
        ot_.edge_midpoints = false;
        if (mode_ == GhostMode::band) {
            reach_ = exclusion_ + band.layers * cell_;
            mirror_ = band.mirror;
            fade_ = band.fade * cell_;
            uniform_surface_ = band.uniform_surface;
            ghost_weight_ = band.weight * area / static_cast<double>(fluid_count_);
            band_diagram_.box = def_.box;
            band_diagram_.air_weight = 0.0;
            band_diagram_.backend = ot_.solver.backend;
            band_diagram_.keep_boundaries = true;
        }
        solve();
    }

    bool ok() const { return result_.converged(); }
    const std::string& reason() const { return result_.reason; }
    const otfluid::OtResult& result() const { return result_; }
    std::span<const Vec2> sites() const { return sites_; }
    std::span<const Vec2> positions() const { return positions_; }
    std::span<const Vec2> velocities() const { return velocities_; }
    std::span<const int> labels() const { return labels_; }
    long ghosts() const { return static_cast<long>(sites_.size() - fluid_count_); }
    long diagrams() const { return diagrams_; }
    double mass_of(std::size_t i) const { return def_.densities[0] * def_.target_areas[i]; }

    // Fluid area over fluid plus the ghost cells it encloses (those with no wall and only fluid neighbours).
    double fluid_fraction() const {
        double enclosed = 0.0;
        // -band keeps a free surface: the air pockets of the union of all cells count too (those that touch
        // a ghost included, which overstates the fluid's own).
        if (mode_ == GhostMode::band) enclosed = otfluid::interior_air(result_.diagram, sites_, result_.weights).interior_air;
        for (std::size_t i = fluid_count_; i < sites_.size(); ++i) {
            const otfluid::Cell& cell = result_.diagram.cells[i];
            bool inside = !cell.boundary.empty();
            for (const otfluid::CellVertex& v : cell.boundary)
                inside = inside && v.neighbour >= 0 && static_cast<std::size_t>(v.neighbour) < fluid_count_;
            if (inside) enclosed += cell.area;
        }
        return fluid_area_ / (fluid_area_ + enclosed);
    }

    // One step: v += dt (g + F_i / m_i), x += dt v, walls mirror, ghosts re-placed, solve.
    void step() {
        const std::vector<Vec2> forces = fluid_forces();
        for (std::size_t i = 0; i < fluid_count_; ++i) {
            velocities_[i] += def_.dt * (def_.gravity + (1.0 / mass_of(i)) * forces[i]);
            positions_[i] += def_.dt * velocities_[i];
            for (int axis = 0; axis < 2; ++axis) {
                double& x = axis == 0 ? positions_[i].x : positions_[i].y;
                double& v = axis == 0 ? velocities_[i].x : velocities_[i].y;
                const double lo = axis == 0 ? def_.box.min.x : def_.box.min.y;
                const double hi = axis == 0 ? def_.box.max.x : def_.box.max.y;
                if (x < lo || x > hi) {
                    x = x < lo ? 2.0 * lo - x : 2.0 * hi - x;
                    v *= -def_.restitution;
                }
            }
        }
        solve();
    }

private:
    // −Σ (p̄_f − p_0) ℓ_f n_f over each fluid cell's faces but those with ghosts (header).
    std::vector<Vec2> fluid_forces() const {
        if (mode_ == GhostMode::band) return band_forces();
        const auto& cells = result_.diagram.cells;
        std::vector<Vec2> forces(fluid_count_);
        if (mode_ != GhostMode::zero_pressure) {
            for (std::size_t i = 0; i < fluid_count_; ++i)
                forces[i] = (def_.target_areas[i] / (def_.epsilon * def_.epsilon)) * (cells[i].centroid - sites_[i]);
            if (mode_ != GhostMode::balanced) return forces;
        }
        const auto face = [&](std::size_t i, std::size_t k) {
            const auto& b = cells[i].boundary;
            return std::pair{b[k].start, b[(k + 1) % b.size()].start};
        };
        double ghost_force = 0.0, ghost_length = 0.0;
        for (std::size_t i = 0; i < fluid_count_; ++i)
            for (std::size_t k = 0; k < cells[i].boundary.size(); ++k) {
                const int j = cells[i].boundary[k].neighbour;
                if (j < 0 || static_cast<std::size_t>(j) < fluid_count_) continue;
                const auto [a, b] = face(i, k);
                ghost_force += otfluid::norm(b - a) * otfluid::face_pressure(sites_[i], result_.weights[i], a, b, def_.epsilon);
                ghost_length += otfluid::norm(b - a);
            }
        const double p0 = ghost_length > 0.0 ? ghost_force / ghost_length : 0.0;
        if (mode_ == GhostMode::balanced) {
            // The spring of (S1) is −∮ p n over the cell with |C_i| for λ_i (S6): the faces' share is taken
            // out at the cells' areas, so that the sum cancels to rounding.
            Vec2 net;
            double mass = 0.0;
            for (std::size_t i = 0; i < fluid_count_; ++i) {
                forces[i] = (cells[i].area / (def_.epsilon * def_.epsilon)) * (cells[i].centroid - sites_[i]);
                mass += mass_of(i);
                for (std::size_t k = 0; k < cells[i].boundary.size(); ++k) {
                    const int j = cells[i].boundary[k].neighbour;
                    if (j < 0 || static_cast<std::size_t>(j) < fluid_count_) continue;
                    const auto [a, b] = face(i, k);
                    const double p = otfluid::face_pressure(sites_[i], result_.weights[i], a, b, def_.epsilon) - p0;
                    net -= p * Vec2{b.y - a.y, a.x - b.x};
                }
            }
            for (std::size_t i = 0; i < fluid_count_; ++i) forces[i] -= (mass_of(i) / mass) * net;
            return forces;
        }
        for (std::size_t i = 0; i < fluid_count_; ++i)
            for (std::size_t k = 0; k < cells[i].boundary.size(); ++k) {
                const int j = cells[i].boundary[k].neighbour;
                if (j >= 0 && static_cast<std::size_t>(j) >= fluid_count_) continue;
                const auto [a, b] = face(i, k);
                const double p = otfluid::face_pressure(sites_[i], result_.weights[i], a, b, def_.epsilon) - p0;
                forces[i] -= p * Vec2{b.y - a.y, a.x - b.x};   // ccw: the outward normal times the length
            }
        return forces;
    }

    // (F4) The spring of (S1) at the cells' areas, −∮ p n over each cell (S6), less the net force of the air
    // on the fluid, shared out as a uniform acceleration. The air is at one pressure p_0, the mean on the
    // fluid–ghost faces: its net force is −p_0 ∮ n over the fluid's air boundary, p_0 ∮ n over the walls it
    // touches, so the total is −Σ (p̄_f − p_0) ℓ_f n_f over the wall faces; the arcs carry p = 0 (A1).
    // Without walls the forces sum to zero to rounding: the centre of mass falls on the closed form (V1).
    std::vector<Vec2> band_forces() const {
        const auto& cells = result_.diagram.cells;
        const auto faces = [&](auto&& visit) {
            for (std::size_t i = 0; i < fluid_count_; ++i) {
                const auto& b = cells[i].boundary;
                for (std::size_t k = 0; k < b.size(); ++k) {
                    const int j = b[k].neighbour;
                    if (j == otfluid::arc_edge || (j >= 0 && static_cast<std::size_t>(j) < fluid_count_)) continue;
                    const Vec2 a = b[k].start, e = b[(k + 1) % b.size()].start;
                    visit(i, j >= 0, a, e, otfluid::face_pressure(sites_[i], result_.weights[i], a, e, def_.epsilon));
                }
            }
        };
        double ghost_force = 0.0, ghost_length = 0.0;
        faces([&](std::size_t, bool ghost, Vec2 a, Vec2 b, double p) {
            if (!ghost) return;
            ghost_force += otfluid::norm(b - a) * p;
            ghost_length += otfluid::norm(b - a);
        });
        const double p0 = ghost_length > 0.0 ? ghost_force / ghost_length : 0.0;
        std::vector<Vec2> forces(fluid_count_);
        Vec2 net;
        double mass = 0.0;
        for (std::size_t i = 0; i < fluid_count_; ++i) {
            forces[i] = (cells[i].area / (def_.epsilon * def_.epsilon)) * (cells[i].centroid - sites_[i]);
            net += forces[i];
            mass += mass_of(i);
        }
        // net − the wanted total: + Σ (p̄_f − p_0) ℓ_f n_f over the wall faces (ccw: n ℓ = (b − a) turned right).
        faces([&](std::size_t, bool ghost, Vec2 a, Vec2 b, double p) {
            if (!ghost) net += (p - p0) * Vec2{b.y - a.y, a.x - b.x};
        });
        if (uniform_surface_) {
            faces([&](std::size_t i, bool ghost, Vec2 a, Vec2 b, double p) {
                if (ghost) forces[i] += (p - p0) * Vec2{b.y - a.y, a.x - b.x};
            });
            return forces;
        }
        for (std::size_t i = 0; i < fluid_count_; ++i) forces[i] -= (mass_of(i) / mass) * net;
        return forces;
    }

    Vec2 centre_of_mass() const {
        Vec2 com;
        for (std::size_t i = 0; i < fluid_count_; ++i) com += (def_.target_areas[i] / fluid_area_) * positions_[i];
        return com;
    }

    // The ghosts: the points of the lattice, moved with the fluid's centre of mass, that lie in the box and
    // farther than exclusion_ from every particle (a grid of that size).
    void place_ghosts() {
        // -band: the points nearer than reach_ to some particle and not nearer than exclusion_ to any.
        const double reach = mode_ == GhostMode::band ? reach_ : exclusion_;
        shift_ = centre_of_mass() - origin_;
        std::unordered_map<long long, std::vector<std::size_t>> grid;
        const auto key = [&](long long cx, long long cy) { return cx * 1000003LL + cy; };
        const auto cell_of = [&](Vec2 p) {
            return std::pair{static_cast<long long>(std::floor(p.x / reach)), static_cast<long long>(std::floor(p.y / reach))};
        };
        for (std::size_t i = 0; i < fluid_count_; ++i) {
            const auto [cx, cy] = cell_of(positions_[i]);
            grid[key(cx, cy)].push_back(i);
        }
        ghost_of_.clear();
        ghost_distance_.clear();
        for (std::size_t l = 0; l < lattice_.size(); ++l) {
            const Vec2 point = lattice_[l] + shift_;
            if (!(point.x > def_.box.min.x && point.x < def_.box.max.x && point.y > def_.box.min.y && point.y < def_.box.max.y))
                continue;
            const auto [cx, cy] = cell_of(point);
            double nearest = std::numeric_limits<double>::infinity();
            for (long long dx = -1; dx <= 1 && nearest >= exclusion_; ++dx)
                for (long long dy = -1; dy <= 1 && nearest >= exclusion_; ++dy) {
                    const auto found = grid.find(key(cx + dx, cy + dy));
                    if (found == grid.end()) continue;
                    for (const std::size_t i : found->second) nearest = std::min(nearest, otfluid::norm(positions_[i] - point));
                }
            if (nearest >= exclusion_ && (mode_ != GhostMode::band || nearest < reach_)) {
                ghost_of_.push_back(l);
                ghost_distance_.push_back(nearest);
            }
        }
    }

    // Centroidal: the particles' sites moved, the ghosts' moved to their centroids `iterations` times.
    void relax_ghosts(int iterations) {
        std::copy(positions_.begin(), positions_.end(), sites_.begin());
        for (int r = 0; r <= iterations && result_.converged(); ++r) {
            if (r > 0)
                for (std::size_t k = fluid_count_; k < sites_.size(); ++k) sites_[k] = result_.diagram.cells[k].centroid;
            const std::vector<double> start = result_.weights;
            result_ = solver_.solve(sites_, targets_, ot_, start);
            diagrams_ += result_.evaluations;
        }
    }

    // (F3) -band: the ghosts re-placed, the fluid's weights solved from the last step's (from w_g, where all
    // cells are the Voronoi cells clipped by disks of radius sqrt(w_g), none empty, at the first solve and
    // when the last ones hide a cell).
    void solve_band() {
        std::vector<double> weights(result_.weights.begin(), result_.weights.begin() + static_cast<long>(result_.weights.empty() ? 0 : fluid_count_));
        if (weights.empty()) weights.assign(fluid_count_, ghost_weight_);
        place_ghosts();
        sites_.assign(positions_.begin(), positions_.end());
        labels_.assign(fluid_count_, 0);
        if (mirror_ && result_.diagram.cells.size() > fluid_count_) {
            const std::vector<Vec2> ghosts = mirror_ghosts();
            sites_.insert(sites_.end(), ghosts.begin(), ghosts.end());
        } else {
            for (const std::size_t l : ghost_of_) sites_.push_back(lattice_[l] + shift_);
        }
        labels_.resize(sites_.size(), 1);
        weights.resize(sites_.size(), ghost_weight_);
        // (F6) w_k = w_g − d_0² ((d_1 − d)/(d_1 − d_0))² between d_0 = exclusion_ and d_1 = d_0 + fade: at
        // d_0 the ghost's site lies in its particle's power cell (d² − w_i < −w_k with w_i ≈ w_g), its cell
        // about gone, so that taking it out, or putting it in as the fluid recedes, changes little.
        if (fade_ > 0.0 && !(mirror_ && result_.diagram.cells.size() > fluid_count_))
            for (std::size_t k = 0; k < ghost_of_.size(); ++k) {
                const double x = std::max(0.0, (exclusion_ + fade_ - ghost_distance_[k]) / fade_);
                weights[fluid_count_ + k] = ghost_weight_ - exclusion_ * exclusion_ * x * x;
            }
        const double tolerance = ot_.solver.tolerance;
        const int limit = ot_.solver.max_evaluations;
        result_ = solve_fluid_weights(sites_, weights, def_.target_areas, band_diagram_, tolerance, limit);
        diagrams_ += result_.evaluations;
        if (!result_.converged() && result_.reason == "the start hides a fluid cell") {
            std::fill(weights.begin(), weights.begin() + static_cast<long>(fluid_count_), ghost_weight_);
            result_ = solve_fluid_weights(sites_, weights, def_.target_areas, band_diagram_, tolerance, limit);
            diagrams_ += result_.evaluations;
        }
    }

    // (F5) -mirror: each surface particle (a fluid cell of the last diagram with a face on a ghost or an
    // arc) gets ghosts at k · exclusion_ along its outward normal (the sum of those faces' ℓ n and its arc
    // normal), k = 1 .. layers, the fluid's positions already moved; a ghost nearer than 0.75 exclusion_
    // to a particle, or nearer than half a cell size to a ghost already placed, is left out.
    std::vector<Vec2> mirror_ghosts() const {
        const auto& cells = result_.diagram.cells;
        std::unordered_map<long long, std::vector<Vec2>> grid;   // ghosts and particles, cells of reach_
        const auto key = [&](Vec2 p) {
            return static_cast<long long>(std::floor(p.x / reach_)) * 1000003LL + static_cast<long long>(std::floor(p.y / reach_));
        };
        const auto nearest = [&](const std::unordered_map<long long, std::vector<Vec2>>& points, Vec2 q) {
            double d = std::numeric_limits<double>::infinity();
            for (double dx = -1.0; dx <= 1.0; dx += 1.0)
                for (double dy = -1.0; dy <= 1.0; dy += 1.0) {
                    const auto found = points.find(key(q + Vec2{dx * reach_, dy * reach_}));
                    if (found == points.end()) continue;
                    for (const Vec2 p : found->second) d = std::min(d, otfluid::norm(p - q));
                }
            return d;
        };
        for (std::size_t i = 0; i < fluid_count_; ++i) grid[key(positions_[i])].push_back(positions_[i]);
        std::unordered_map<long long, std::vector<Vec2>> placed;
        std::vector<Vec2> ghosts;
        const int layers = std::max(1, static_cast<int>(std::lround(reach_ / exclusion_ - 1.0)));
        for (std::size_t i = 0; i < fluid_count_; ++i) {
            Vec2 normal = cells[i].arc_normal;
            const auto& b = cells[i].boundary;
            bool surface = cells[i].arc_length > 0.0;
            for (std::size_t k = 0; k < b.size(); ++k) {
                if (b[k].neighbour < 0 || static_cast<std::size_t>(b[k].neighbour) < fluid_count_) continue;
                const Vec2 a = b[k].start, e = b[(k + 1) % b.size()].start;
                normal += Vec2{e.y - a.y, a.x - e.x};
                surface = true;
            }
            if (!surface || !(otfluid::norm(normal) > 0.0)) continue;
            normal = (1.0 / otfluid::norm(normal)) * normal;
            for (int layer = 1; layer <= layers; ++layer) {
                const Vec2 g = positions_[i] + (layer * exclusion_) * normal;
                if (!(g.x > def_.box.min.x && g.x < def_.box.max.x && g.y > def_.box.min.y && g.y < def_.box.max.y)) continue;
                if (nearest(grid, g) < 0.75 * exclusion_ || nearest(placed, g) < 0.5 * cell_) continue;
                ghosts.push_back(g);
                placed[key(g)].push_back(g);
            }
        }
        return ghosts;
    }

    void solve() {
        if (mode_ == GhostMode::band) {
            solve_band();
            return;
        }
        if (mode_ == GhostMode::centroidal && !result_.weights.empty()) {
            relax_ghosts(relax);
            return;
        }
        // Ghost weights are kept per lattice point; a new ghost starts from the mean of the others.
        if (!result_.weights.empty()) {
            for (std::size_t k = 0; k < ghost_of_.size(); ++k) lattice_weights_[ghost_of_[k]] = result_.weights[fluid_count_ + k];
        }
        const std::vector<double> previous_fluid =
            result_.weights.empty() ? std::vector<double>{}
                                    : std::vector<double>(result_.weights.begin(), result_.weights.begin() + static_cast<long>(fluid_count_));
        std::vector<char> was_ghost(lattice_.size(), 0);
        for (const std::size_t l : ghost_of_) was_ghost[l] = 1;
        double ghost_mean = 0.0;
        for (std::size_t k = 0; k < ghost_of_.size(); ++k) ghost_mean += lattice_weights_[ghost_of_[k]];
        if (!ghost_of_.empty()) ghost_mean /= static_cast<double>(ghost_of_.size());
        place_ghosts();
        sites_.assign(positions_.begin(), positions_.end());
        targets_.assign(def_.target_areas.begin(), def_.target_areas.end());
        labels_.assign(fluid_count_, 0);
        const double ghost_target = (def_.box.area() - fluid_area_) / static_cast<double>(ghost_of_.size());
        std::vector<double> start = previous_fluid;
        for (const std::size_t l : ghost_of_) {
            sites_.push_back(lattice_[l] + shift_);
            targets_.push_back(ghost_target);
            labels_.push_back(1);
            if (!previous_fluid.empty()) start.push_back(was_ghost[l] ? lattice_weights_[l] : ghost_mean);
        }
        result_ = solver_.solve(sites_, targets_, ot_, start);
        diagrams_ += result_.evaluations;
        if (mode_ == GhostMode::centroidal) relax_ghosts(initial_relax);
    }

    GhostMode mode_ = GhostMode::spring;
    otfluid::StepperDef def_;
    otfluid::OtDef ot_;
    otfluid::OtSolver solver_;
    std::vector<Vec2> positions_, velocities_;
    std::size_t fluid_count_ = 0;
    double cell_ = 0.0, fluid_area_ = 0.0, exclusion_ = 0.0;
    double reach_ = 0.0, ghost_weight_ = 0.0;   // -band
    bool mirror_ = false;
    double fade_ = 0.0;
    bool uniform_surface_ = false;
    std::vector<double> ghost_distance_;   // each ghost's distance to the nearest particle
    otfluid::DiagramDef band_diagram_;
    long diagrams_ = 0;
    std::vector<Vec2> lattice_;
    Vec2 origin_, shift_;
    std::vector<double> lattice_weights_;
    std::vector<std::size_t> ghost_of_;
    std::vector<Vec2> sites_;
    std::vector<double> targets_;
    std::vector<int> labels_;
    otfluid::OtResult result_;
};

struct Outcome {
    std::string name;              // free-fall or weightless
    std::string variant;
    long particles = 0;
    double epsilon = 0.0;
    double h_over_epsilon = 0.0;
    double exclusion = 0.0;
    long steps = 0;
    double seconds = 0.0;
    std::string measure = "centre-of-mass error against the closed form / (g t²/2)";
    double com_error = 0.0;        // the case's error: free fall the centre of mass's, max over steps, relative
                                   // to the fall (V1); elliptical drop b / exact − 1; dam break T(Z = 3) − 2.51
    double min_fraction = 1.0;
    double final_fraction = 1.0;
    double max_area_ratio = 0.0;   // max over steps of a·b/R² − 1 (free fall: the drop's outline inflated)
    double max_internal_speed = 0.0;   // max over steps of the RMS speed relative to the centre of mass, / g t_end
    long ghosts = 0;               // at the end
    long diagrams = 0;             // power diagrams built, the first solve's included
    Band band;                     // -band's
    double particle_b_error = 0.0; // elliptical drop: b / exact − 1 from the particles' positions alone
    std::string status = "ok";
};

// The drop in free fall to t = 0.3 s (case_free_fall's), by the stepper or with ghosts (exclusion > 0).
// Steps with ghosts until `steps` or until `observe` returns false; the outcome's steps, ghosts, status and
// wall time (the first solve included: the stepper's set-up solve is not in run_steps' time either way).
void run_ghosts(const otfluid::Simulation& simulation, long steps, double exclusion, GhostMode mode, Outcome& outcome,
                const std::function<bool(const GhostAir&, long)>& observe) {
    const auto start = std::chrono::steady_clock::now();
    GhostAir ghosts(simulation, exclusion, mode, outcome.band);
    for (long k = 0;; ++k) {
        if (!ghosts.ok()) {
            outcome.status = "solve_failed: " + ghosts.reason();
            break;
        }
        outcome.steps = k;
        outcome.ghosts = ghosts.ghosts();
        outcome.diagrams = ghosts.diagrams();
        outcome.min_fraction = std::min(outcome.min_fraction, ghosts.fluid_fraction());
        if (!observe(ghosts, k) || k == steps) break;
        ghosts.step();
    }
    outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Steps by the stepper, keeping boundaries: the interior-air fraction (A3) into the outcome, and its steps,
// wall time and status.
void run_stepper(const otfluid::Simulation& simulation, long steps, Outcome& outcome,
                 const std::function<bool(const otfluid::Stepper&, double)>& observe) {
    const RunResult result = run_steps(
        simulation, steps,
        [&](const otfluid::Stepper& stepper) {
            const otfluid::OtResult& ot = stepper.solve();
            const double fraction = otfluid::interior_air(ot.diagram, stepper.state().positions, ot.weights).fluid_fraction();
            outcome.min_fraction = std::min(outcome.min_fraction, fraction);
            return observe(stepper, fraction);
        },
        true);
    outcome.steps = result.steps;
    outcome.seconds = result.seconds;
    outcome.diagrams = result.evaluations;
    outcome.status = std::string(otfluid::to_string(result.status));
}

// With `weightless` > 0: the same drop without gravity in the middle of the box for that long, which is the
// free fall seen from the falling frame (V1) carried on long after the drop would have landed.
Outcome free_fall(const std::string& variant, long particles, double h_over_epsilon, double exclusion,
                  GhostMode mode = GhostMode::spring, double weightless = 0.0, Band band = {}) {
    // case_free_fall's drop (S = 0.1) at tolerance 1e-6, or with ε = h / (h/ε) at the same ω dt.
    otfluid::SceneDef scene = free_fall_scene(particles, 0.1);
    apply(SolveSettings{}, scene);
    if (h_over_epsilon > 0.0) {
        scene.simulation.epsilon = std::sqrt(M_PI * 0.15 * 0.15 / static_cast<double>(particles)) / h_over_epsilon;
        scene.simulation.dt = 0.25 * scene.simulation.epsilon;
    }
    const double fall = weightless > 0.0 ? 0.0 : g;
    if (weightless > 0.0) {
        scene.simulation.gravity = {0.0, 0.0};
        scene.fluids[0].region[0].centre = {0.5, 0.5};
    }
    const otfluid::Simulation simulation = otfluid::make_simulation(scene);
    const double dt = scene.simulation.dt;
    const double r2 = 0.15 * 0.15;
    Outcome outcome;
    outcome.name = weightless > 0.0 ? "weightless" : "free-fall";
    if (weightless > 0.0) outcome.measure = "centre-of-mass drift / R";
    outcome.variant = variant;
    outcome.particles = particles;
    outcome.epsilon = scene.simulation.epsilon;
    outcome.h_over_epsilon = std::sqrt(simulation.stepper.target_areas[0]) / scene.simulation.epsilon;
    outcome.exclusion = exclusion;
    outcome.band = band;
    double mass = 0.0;
    Vec2 x0;
    for (const double a : simulation.stepper.target_areas) mass += a;
    for (std::size_t i = 0; i < simulation.state.positions.size(); ++i)
        x0 += simulation.stepper.target_areas[i] / mass * simulation.state.positions[i];
    const double t_end = weightless > 0.0 ? weightless : 0.3;
    const long steps = std::lround(t_end / dt);
    // The measurements of one state: centre of mass, fraction, shape.
    const auto observe = [&](std::span<const Vec2> positions, std::span<const Vec2> velocities, long k, const otfluid::PowerDiagram& diagram,
                             std::span<const Vec2> sites, std::span<const double> weights, std::span<const int> labels,
                             double fraction) {
        Vec2 com;
        for (std::size_t i = 0; i < positions.size(); ++i) com += simulation.stepper.target_areas[i] / mass * positions[i];
        if (k > 0) {
            const double kk = static_cast<double>(k);
            // Relative to the fall g t²/2, or weightless to the radius.
            const Vec2 closed{x0.x, x0.y - fall * dt * dt * kk * (kk + 1.0) / 2.0};
            const double scale = fall > 0.0 ? fall * kk * dt * kk * dt / 2.0 : 0.15;
            outcome.com_error = std::max(outcome.com_error, otfluid::norm(com - closed) / scale);
        }
        Vec2 mean;
        for (std::size_t i = 0; i < velocities.size(); ++i) mean += simulation.stepper.target_areas[i] / mass * velocities[i];
        double spread = 0.0;
        for (std::size_t i = 0; i < velocities.size(); ++i)
            spread += simulation.stepper.target_areas[i] / mass * otfluid::squared_norm(velocities[i] - mean);
        outcome.max_internal_speed = std::max(outcome.max_internal_speed, std::sqrt(spread) / (g * 0.3));   // / g·0.3 s
        outcome.min_fraction = std::min(outcome.min_fraction, fraction);
        outcome.final_fraction = fraction;
        const auto [a, b] = semi_axes(fluid_inertia(diagram, sites, weights, labels, labels.empty() ? -1 : 0));
        outcome.max_area_ratio = std::max(outcome.max_area_ratio, a * b / r2 - 1.0);
    };
    if (exclusion <= 0.0) {
        run_stepper(simulation, steps, outcome, [&](const otfluid::Stepper& stepper, double fraction) {
            const otfluid::OtResult& ot = stepper.solve();
            observe(stepper.state().positions, stepper.state().velocities, stepper.state().step, ot.diagram,
                    stepper.state().positions, ot.weights, {}, fraction);
            return true;
        });
    } else {
        run_ghosts(simulation, steps, exclusion, mode, outcome, [&](const GhostAir& ghosts, long k) {
            observe(ghosts.positions(), ghosts.velocities(), k, ghosts.result().diagram, ghosts.sites(), ghosts.result().weights,
                    ghosts.labels(), ghosts.fluid_fraction());
            return true;
        });
    }
    return outcome;
}

// The name of a ghost variant on the elliptical drop and the dam break.
std::string band_variant(GhostMode mode, const Band& band) {
    if (mode != GhostMode::band) return "ghosts-balanced";
    return band.uniform_surface ? "ghosts-band-uniform" : band.fade > 0.0 ? "ghosts-band-fade" : "ghosts-band";
}

// Monaghan's drop as case_air_remedy runs it (N = 1003, ε = 0.001): b(0.0076) against the ODE (V5), and
// a·b/R² − 1 at the end; by the stepper (exclusion 0) or with balanced ghosts.
// `omega_dt` ω dt (0.25; 0.125 to see which part of b is the step's).
Outcome stretching_drop(double exclusion, GhostMode mode = GhostMode::balanced, Band band = {}, double omega_dt = 0.25) {
    otfluid::SceneDef scene = stretching_drop_scene();
    apply(SolveSettings{}, scene);
    scene.simulation.dt = omega_dt * scene.simulation.epsilon;
    const otfluid::Simulation simulation = otfluid::make_simulation(scene);
    const long steps = std::lround(0.0076 / scene.simulation.dt);
    Outcome outcome;
    outcome.name = "elliptical-drop";
    outcome.variant = std::string(exclusion > 0.0 ? band_variant(mode, band) : "baseline") + (omega_dt != 0.25 ? "-dt/2" : "");
    outcome.band = band;
    outcome.measure = "b(0.0076) / exact − 1";
    outcome.particles = 1003;
    outcome.epsilon = scene.simulation.epsilon;
    outcome.h_over_epsilon = std::sqrt(simulation.stepper.target_areas[0]) / scene.simulation.epsilon;
    outcome.exclusion = exclusion;
    const auto measure = [&](const otfluid::PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                             std::span<const int> labels) {
        const auto [a, b] = semi_axes(fluid_inertia(diagram, sites, weights, labels, 0));
        outcome.com_error = b / 1.944517 - 1.0;  // b(0.0076) of the ODE (V5)
        outcome.max_area_ratio = a * b - 1.0;
        // The same from the particles alone (point masses: their cells' own inertia, λ/(4π) per axis, is
        // 0.03 % of b²/4): whether the cells' b or the particles' motion differs between variants.
        Inertia points;
        const auto& areas = simulation.stepper.target_areas;
        for (std::size_t i = 0; i < areas.size(); ++i) {
            points.area += areas[i];
            points.centroid += areas[i] * sites[i];
        }
        points.centroid = (1.0 / points.area) * points.centroid;
        for (std::size_t i = 0; i < areas.size(); ++i) {
            const Vec2 d = sites[i] - points.centroid;
            points.xx += areas[i] * d.x * d.x / points.area;
            points.yy += areas[i] * d.y * d.y / points.area;
            points.xy += areas[i] * d.x * d.y / points.area;
        }
        outcome.particle_b_error = semi_axes(points).second / 1.944517 - 1.0;
    };
    if (exclusion <= 0.0) {
        run_stepper(simulation, steps, outcome, [&](const otfluid::Stepper& stepper, double) {
            const otfluid::OtResult& ot = stepper.solve();
            if (stepper.state().step == steps) measure(ot.diagram, stepper.state().positions, ot.weights, stepper.state().fluid);
            return true;
        });
    } else {
        run_ghosts(simulation, steps, exclusion, mode, outcome, [&](const GhostAir& ghosts, long k) {
            if (k == steps) measure(ghosts.result().diagram, ghosts.sites(), ghosts.result().weights, ghosts.labels());
            return true;
        });
    }
    return outcome;
}

// Martin & Moyce's dam break as case_air_remedy runs it (about 500 particles, S = 0.1): the time the front
// passes Z = 3 against the experiment's T = 2.51.
Outcome dam_break(double exclusion, GhostMode mode = GhostMode::balanced, Band band = {}) {
    otfluid::SceneDef scene = martin_moyce_scene(500, 0.1);
    const long n = scene.particle_count();
    const double epsilon = scene.simulation.epsilon;
    const double h = std::sqrt(0.125 / static_cast<double>(n));
    apply(SolveSettings{}, scene);
    const otfluid::Simulation simulation = otfluid::make_simulation(scene);
    const double time_scale = std::sqrt(2.0 * g / 0.25);
    Outcome outcome;
    outcome.name = "dam-break";
    outcome.variant = exclusion > 0.0 ? band_variant(mode, band) : "baseline";
    outcome.band = band;
    outcome.measure = "T(Z = 3) − 2.51 (Martin & Moyce)";
    outcome.particles = n;
    outcome.epsilon = epsilon;
    outcome.h_over_epsilon = h / epsilon;
    outcome.exclusion = exclusion;
    outcome.com_error = -1.0;   // not reached
    FrontCrossing crossing;
    const auto front = [&](const otfluid::PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                           std::span<const int> labels, double time) {
        const double z = floor_front(diagram, sites, weights, 0.0, labels, 0) / 0.25;
        if (const auto t = crossing.at(time * time_scale, z, 3.0)) {
            outcome.com_error = *t - 2.51;
            return false;
        }
        return true;
    };
    const long steps = std::lround(0.4 / scene.simulation.dt);
    if (exclusion <= 0.0) {
        run_stepper(simulation, steps, outcome, [&](const otfluid::Stepper& stepper, double) {
            const otfluid::OtResult& ot = stepper.solve();
            return front(ot.diagram, stepper.state().positions, ot.weights, stepper.state().fluid, stepper.state().time);
        });
    } else {
        run_ghosts(simulation, steps, exclusion, mode, outcome, [&](const GhostAir& ghosts, long k) {
            return front(ghosts.result().diagram, ghosts.sites(), ghosts.result().weights, ghosts.labels(),
                         static_cast<double>(k) * scene.simulation.dt);
        });
    }
    return outcome;
}

// The band's Newton (F3) against the library's: without ghosts it is the free-surface problem (T2), so on
// the free-fall drop both must find the same weights to the solve's accuracy (3e-7 λ measured). Throws when they differ,
// so that the quick suite (ctest validation_quick) fails if solve_fluid_weights breaks.
void check_fluid_weights() {
    otfluid::SceneDef scene = free_fall_scene(100, 0.1);
    apply(SolveSettings{}, scene);
    const otfluid::Simulation simulation = otfluid::make_simulation(scene);
    const otfluid::OtDef ot = otfluid::ot_def(simulation.stepper, true);
    const auto& sites = simulation.state.positions;
    const auto& targets = simulation.stepper.target_areas;
    const otfluid::OtResult reference = otfluid::solve_ot(sites, targets, ot);
    otfluid::DiagramDef diagram;
    diagram.box = ot.box;
    diagram.air_weight = 0.0;
    const otfluid::OtResult band = solve_fluid_weights(sites, otfluid::cold_start_weights(targets, true), targets, diagram,
                                                       ot.solver.tolerance, ot.solver.max_evaluations);
    double difference = 0.0;
    for (std::size_t i = 0; band.converged() && i < sites.size(); ++i)
        difference = std::max(difference, std::abs(band.weights[i] - reference.weights[i]) / targets[i]);
    if (!reference.converged() || !band.converged() || !(difference <= 1e-5))
        throw otfluid::Error("ghost-air: the band's Newton " + std::string(otfluid::to_string(band.status)) + " and the library's " +
                             std::string(otfluid::to_string(reference.status)) + " differ by " + otfluid::rounded_text(difference, 3) +
                             " λ in the weights (at most 1e-5)");
}

}  // namespace

void case_ghost_air(const CaseOptions& options) {
    Table table({"case", "error_measure", "variant", "particles", "epsilon", "h_over_epsilon", "exclusion", "steps", "seconds", "error",
                 "min_fluid_fraction", "final_fluid_fraction", "max_area_inflation", "max_internal_speed", "ghosts", "status",
                 "diagrams", "band_layers", "ghost_weight", "fade", "particle_b_error"});
    std::vector<Outcome> outcomes;
    // The stepper's variants at two sizes; the ghosts (a few solves of 10-15 times the sites per step) at
    // the smaller one.
    const std::vector<long> sizes = options.quick ? std::vector<long>{100} : std::vector<long>{250, 1000};
    for (const long n : sizes) {
        outcomes.push_back(free_fall("baseline", n, 0.0, 0.0));
        for (const double ratio : options.quick ? std::vector<double>{0.4} : std::vector<double>{0.4, 0.2})
            outcomes.push_back(free_fall("epsilon", n, ratio, 0.0));
        if (n != sizes.front()) continue;
        // How the foam grows when nothing stops it: 2 s weightless (the stepper's variants are cheap).
        for (const double ratio : options.quick ? std::vector<double>{} : std::vector<double>{0.0, 0.4, 0.2})
            outcomes.push_back(free_fall(ratio > 0.0 ? "epsilon" : "baseline", n, ratio, 0.0, GhostMode::spring, 2.0));
        outcomes.push_back(free_fall("ghosts-balanced", n, 0.0, 1.0, GhostMode::balanced));
        if (options.quick) continue;
        for (const double exclusion : {0.75, 1.0}) {
            outcomes.push_back(free_fall("ghosts-spring", n, 0.0, exclusion, GhostMode::spring));
            if (exclusion != 1.0) outcomes.push_back(free_fall("ghosts-balanced", n, 0.0, exclusion, GhostMode::balanced));
            outcomes.push_back(free_fall("ghosts-centroidal", n, 0.0, exclusion, GhostMode::centroidal));
            outcomes.push_back(free_fall("ghosts-zero-pressure", n, 0.0, exclusion, GhostMode::zero_pressure));
        }
    }
    // The winner of the free fall on the other free-surface cases (wall contact, a stretching flow).
    if (!options.quick)
        for (const double exclusion : {0.0, 1.0}) {
            outcomes.push_back(stretching_drop(exclusion));
            outcomes.push_back(dam_break(exclusion));
        }
    // The band (F1)-(F7): the shared weight w_g swept, then the variants of the ghosts' placement and of the
    // surface's force, all at exclusion 1; the faded band also at N = 1000, and the band's variants
    // weightless and on the elliptical drop and the dam break.
    const Band band{1.0, 3.0};
    const Band faded{1.5, 3.0, false, 0.5};
    const Band mirror{2.0, 3.0, true};
    const Band uniform{1.5, 3.0, false, 0.5, true};
    if (options.quick) {
        check_fluid_weights();
        outcomes.push_back(free_fall("ghosts-band-fade", sizes.front(), 0.0, 1.0, GhostMode::band, 0.0, faded));
    } else {
        for (const double weight : {1.0, 2.0})
            outcomes.push_back(free_fall("ghosts-band", 250, 0.0, 1.0, GhostMode::band, 0.0, Band{1.0, weight}));
        for (const double weight : {3.0, 4.0})
            outcomes.push_back(free_fall("ghosts-band", 250, 0.0, 1.0, GhostMode::band, 0.0, Band{1.0, weight}));
        outcomes.push_back(free_fall("ghosts-band-fade", 250, 0.0, 1.0, GhostMode::band, 0.0, faded));
        outcomes.push_back(free_fall("ghosts-band-mirror", 250, 0.0, 1.0, GhostMode::band, 0.0, mirror));
        outcomes.push_back(free_fall("ghosts-band-uniform", 250, 0.0, 1.0, GhostMode::band, 0.0, uniform));
        outcomes.push_back(free_fall("ghosts-band-fade", 1000, 0.0, 1.0, GhostMode::band, 0.0, faded));
        outcomes.push_back(free_fall("ghosts-band", 250, 0.0, 1.0, GhostMode::band, 2.0, band));
        outcomes.push_back(free_fall("ghosts-band-fade", 250, 0.0, 1.0, GhostMode::band, 2.0, faded));
        outcomes.push_back(free_fall("ghosts-band-uniform", 250, 0.0, 1.0, GhostMode::band, 2.0, uniform));
        for (const Band& b : {band, faded, uniform}) {
            outcomes.push_back(stretching_drop(1.0, GhostMode::band, b));
            outcomes.push_back(dam_break(1.0, GhostMode::band, b));
        }
        // What b depends on: the exclusion distance and w_g.
        for (const double exclusion : {0.75, 1.25}) outcomes.push_back(stretching_drop(exclusion, GhostMode::band, faded));
        outcomes.push_back(stretching_drop(1.0, GhostMode::band, Band{1.5, 6.0, false, 0.5}));
        // And the step's share: both at half the step.
        outcomes.push_back(stretching_drop(0.0, GhostMode::balanced, {}, 0.125));
        outcomes.push_back(stretching_drop(1.0, GhostMode::band, faded, 0.125));
    }
    for (const Outcome& o : outcomes) {
        table.row().add(o.name).add(o.measure).add(o.variant).add(o.particles).add(o.epsilon).add(o.h_over_epsilon).add(o.exclusion)
            .add(o.steps).add(o.seconds).add(o.com_error).add(o.min_fraction).add(o.final_fraction).add(o.max_area_ratio)
            .add(o.max_internal_speed).add(o.ghosts).add(o.status).add(o.diagrams).add(o.band.layers).add(o.band.weight).add(o.band.fade).add(o.particle_b_error);
        std::cout << "ghost-air: " << o.name << " " << o.variant << " N = " << o.particles << " h/ε " << otfluid::rounded_text(o.h_over_epsilon, 3)
                  << (o.exclusion > 0.0 ? " exclusion " + otfluid::rounded_text(o.exclusion, 3) : std::string())
                  << ": error " << otfluid::rounded_text(o.com_error, 3) << ", fluid fraction ≥ "
                  << otfluid::rounded_text(o.min_fraction, 4) << ", a·b/R² − 1 ≤ " << otfluid::rounded_text(o.max_area_ratio, 3)
                  << ", internal speed ≤ " << otfluid::rounded_text(o.max_internal_speed, 3)
                  << ", " << otfluid::rounded_text(o.seconds, 3) << " s, " << o.diagrams << " diagrams, " << o.ghosts << " ghosts, " << o.status << std::endl;
    }
    table.write(options.out / "ghost_air.csv");
}

}  // namespace otfluid_validate
