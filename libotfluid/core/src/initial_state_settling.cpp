// Settling sites to rest: the fixed point x = c(x) − s ŷ of docs/math.md (H9), every particle its sag below
// its cell's centroid, by Anderson-accelerated iteration; and the square stack's closed form checked on
// its real diagram.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "initial_state_internal.hpp"
#include "otfluid/error.hpp"
#include "otfluid/initial_state.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

namespace {

std::string number(double v) { return detail::layout_number(v); }

}  // namespace

namespace {

// The square lattice's derivation checked on the real diagram: every cell of area λ with its centroid its
// row's sag above its site.
void check_square_stack(const HydrostaticStack& stack, DiagramBackend backend) {
    DiagramDef def;
    def.box = stack.box;
    if (stack.free_surface) def.air_weight = 0.0;
    def.backend = backend;
    def.keep_boundaries = false;
    const PowerDiagram diagram = compute_power_diagram(stack.positions, stack.weights, def);
    const double h = stack.spacing;
    for (std::size_t i = 0; i < stack.positions.size(); ++i) {
        const Cell& cell = diagram.cells[i];
        const std::size_t row = i / static_cast<std::size_t>(stack.columns);
        const double lambda = stack.target_areas[i];
        const Vec2 offset = cell.centroid - stack.positions[i];
        if (std::abs(cell.area - lambda) > 1e-8 * lambda || norm(offset - Vec2{0.0, stack.sags[i]}) > 1e-8 * h)
            throw Error("hydrostatic layout: cell " + std::to_string(i) + " (row " +
                        std::to_string(row) + " of " + std::to_string(stack.positions.size() / stack.columns) +
                        ") has area " + number(cell.area) + " and centroid offset [" + number(offset.x) + ", " +
                        number(offset.y) + "], not " + number(lambda) + " and [0.0, " + number(stack.sags[i]) +
                        "]: the top row's disks cut the rows below (the layer is too soft)");
    }
}

}  // namespace

namespace {

// Anderson acceleration of a fixed-point iteration x ← G(x) (Walker & Ni, SIAM J. Numer. Anal. 49 (2011)):
// from the last m differences of the residuals f = G(x) − x and of G, the next iterate
// G(x_k) − ΔG γ with γ = argmin |f_k − ΔF γ| (normal equations, m ≤ 8). Unlike the plain iteration it
// converges at saddles too (a Rayleigh–Taylor stack is one) and does not stall on the slow modes.
class AndersonMixer {
public:
    explicit AndersonMixer(std::size_t memory) : memory_(memory) {}
    void reset() {
        delta_f_.clear();
        delta_g_.clear();
        has_last_ = false;
    }
    // x_next from the current g = G(x) and f = g − x.
    std::vector<double> next(const std::vector<double>& g, const std::vector<double>& f) {
        if (has_last_) {
            delta_f_.push_back(difference(f, last_f_));
            delta_g_.push_back(difference(g, last_g_));
            if (delta_f_.size() > memory_) {
                delta_f_.erase(delta_f_.begin());
                delta_g_.erase(delta_g_.begin());
            }
        }
        last_f_ = f;
        last_g_ = g;
        has_last_ = true;
        std::vector<double> x = g;
        const std::size_t m = delta_f_.size();
        if (m == 0) return x;
        std::vector<double> normal(m * m), rhs(m);
        double trace = 0.0;
        for (std::size_t i = 0; i < m; ++i) {
            for (std::size_t j = 0; j < m; ++j) normal[i * m + j] = dot(delta_f_[i], delta_f_[j]);
            rhs[i] = dot(delta_f_[i], f);
            trace += normal[i * m + i];
        }
        for (std::size_t i = 0; i < m; ++i) normal[i * m + i] += 1e-12 * trace;
        const std::vector<double> gamma = solve(normal, rhs, m);
        for (std::size_t j = 0; j < m; ++j)
            for (std::size_t i = 0; i < x.size(); ++i) x[i] -= gamma[j] * delta_g_[j][i];
        return x;
    }

private:
    static std::vector<double> difference(const std::vector<double>& a, const std::vector<double>& b) {
        std::vector<double> d(a.size());
        for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
        return d;
    }
    static double dot(const std::vector<double>& a, const std::vector<double>& b) {
        double sum = 0.0;
        for (std::size_t i = 0; i < a.size(); ++i) sum += a[i] * b[i];
        return sum;
    }
    // Gaussian elimination with partial pivoting on the small symmetric system.
    static std::vector<double> solve(std::vector<double> a, std::vector<double> b, std::size_t m) {
        for (std::size_t c = 0; c < m; ++c) {
            std::size_t pivot = c;
            for (std::size_t r = c + 1; r < m; ++r)
                if (std::abs(a[r * m + c]) > std::abs(a[pivot * m + c])) pivot = r;
            for (std::size_t k = 0; k < m; ++k) std::swap(a[c * m + k], a[pivot * m + k]);
            std::swap(b[c], b[pivot]);
            if (a[c * m + c] == 0.0) continue;
            for (std::size_t r = c + 1; r < m; ++r) {
                const double factor = a[r * m + c] / a[c * m + c];
                for (std::size_t k = c; k < m; ++k) a[r * m + k] -= factor * a[c * m + k];
                b[r] -= factor * b[c];
            }
        }
        std::vector<double> x(m, 0.0);
        for (std::size_t c = m; c-- > 0;) {
            double sum = b[c];
            for (std::size_t k = c + 1; k < m; ++k) sum -= a[c * m + k] * x[k];
            x[c] = a[c * m + c] != 0.0 ? sum / a[c * m + c] : 0.0;
        }
        return x;
    }

    std::size_t memory_;
    std::vector<std::vector<double>> delta_f_, delta_g_;
    std::vector<double> last_f_, last_g_;
    bool has_last_ = false;
};

}  // namespace

StackSettling settle_to_rest(std::vector<Vec2>& positions, std::vector<double>& weights,
                             std::span<const double> target_areas, std::span<const double> sags, const OtDef& ot_def,
                             int max_iterations) {
    // The fixed point of x ← G(x) = c(x) − s ŷ (eq. (H9)) is the rest state: every particle its sag below
    // its cell's centroid: the offsets d_i = s_i ŷ of settle_to_offsets, the same whatever the diagram.
    std::vector<Vec2> offsets(sags.size());
    for (std::size_t i = 0; i < offsets.size(); ++i) offsets[i] = Vec2{0.0, sags[i]};
    return detail::settle_to_offsets(positions, weights, target_areas, ot_def, max_iterations, offsets);
}

namespace detail {

StackSettling settle_to_offsets(std::vector<Vec2>& positions, std::vector<double>& weights,
                                std::span<const double> target_areas, const OtDef& ot_def, int max_iterations,
                                std::span<const Vec2> offsets, double target_residual) {
    // The fixed point of x ← G(x) = c(x) − d(x): every particle its offset below its cell's centroid (eq.
    // (H9), (I6)). Accelerated by Anderson mixing; restarted from the best iterate when a step makes things
    // worse or its solve fails. Centroids are as accurate as the areas, hence the tight solves.
    StackSettling settling;
    // Newton whatever the run's method: L-BFGS stops near 1e-8 (docs/math.md (T4)), short of these solves.
    OtDef def = ot_def;
    def.keep_boundaries = false;
    def.solver.method = OtMethod::newton;
    def.solver.tolerance = std::min(def.solver.tolerance, 1e-11);
    OtSolver solver;
    constexpr int stall_iterations = 60;
    int last_progress = 0;
    const std::size_t n = positions.size();
    double mean_area = 0.0;
    for (const double a : target_areas) mean_area += a / static_cast<double>(n);
    const double h = std::sqrt(mean_area);
    AndersonMixer mixer(8);
    std::vector<Vec2> best_positions = positions;
    std::vector<double> best_weights = weights;
    double best = std::numeric_limits<double>::infinity();
    std::vector<double> g(2 * n), f(2 * n);
    for (;; ++settling.iterations) {
        const OtResult ot = solver.solve(positions, target_areas, def, weights);
        double residual = std::numeric_limits<double>::infinity();
        if (ot.converged()) {
            residual = 0.0;
            for (std::size_t i = 0; i < n; ++i) {
                const Vec2 target = ot.diagram.cells[i].centroid - offsets[i];
                g[2 * i] = target.x;
                g[2 * i + 1] = target.y;
                f[2 * i] = target.x - positions[i].x;
                f[2 * i + 1] = target.y - positions[i].y;
                residual = std::max(residual, norm(target - positions[i]) / h);
            }
        } else if (settling.iterations == 0) {
            settling.warning = "the OT solve " + std::string(to_string(ot.status)) + ": " + ot.reason;
            return settling;
        }
        if (residual < best) {
            if (residual < 0.5 * best) last_progress = settling.iterations;
            best = residual;
            best_positions = positions;
            best_weights = ot.weights;
        }
        // Done at rest to round-off, or when the residual has not halved in a while: the non-smooth parts
        // (cells cut by the free surface, a Rayleigh–Taylor interface) can stall it a little above.
        if (best <= target_residual || settling.iterations == max_iterations ||
            settling.iterations - last_progress > stall_iterations)
            break;
        if (!(residual < 10.0 * best)) {
            // Worse (or failed): back to the best iterate, a plain step from there.
            positions = best_positions;
            weights = best_weights;
            mixer.reset();
            continue;
        }
        weights = ot.weights;
        const std::vector<double> x = mixer.next(g, f);
        for (std::size_t i = 0; i < n; ++i) positions[i] = {x[2 * i], x[2 * i + 1]};
    }
    positions = best_positions;
    weights = best_weights;
    settling.residual = best;
    return settling;
}

}  // namespace detail

StackSettling settle_hydrostatic_stack(HydrostaticStack& stack, const SolverDef& solver) {
    if (stack.lattice == LatticeKind::square) {
        check_square_stack(stack, solver.backend);
        return {};
    }
    OtDef def;
    def.box = stack.box;
    def.free_surface = stack.free_surface;
    def.solver = solver;
    constexpr int max_iterations = 300;
    constexpr double warning_residual = 1e-3;
    StackSettling settling =
        settle_to_rest(stack.positions, stack.weights, stack.target_areas, stack.sags, def, max_iterations);
    if (!settling.warning.empty())
        settling.warning = "settling the hydrostatic layers failed at once: " + settling.warning;
    else if (!(settling.residual <= warning_residual))
        settling.warning = "settling the hydrostatic layers stopped after " + std::to_string(settling.iterations) +
                           " iterations " + number(settling.residual) +
                           " of a cell from rest (docs/scenes.md, \"Hydrostatic layout\")";
    return settling;
}

}  // namespace otfluid
