// The hydrostatic layout: the scene's hydrostatic fluids as layers of a square lattice stacked on the floor,
// each at its own discrete hydrostatic equilibrium with the pressure continuous across the interfaces
// (docs/math.md, "Hydrostatic layout" (H1)-(H4) for one layer, "Stratified layers" (H5)-(H8) for several),
// and the "interface" perturbation, the solenoidal Rayleigh–Taylor eigenmode of the stack's interface.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"
#include "scene_internal.hpp"

namespace otfluid::detail {

namespace {

struct AreaCentroid {
    double area = 0.0;
    double centroid_y = 0.0;
};

// The top-row cell [−h/2, h/2] × [bottom, bottom + 10 h] ∩ disk(0, radius); the strip is taller than any
// disk the search reaches, so its lid never clips.
AreaCentroid top_cell(double spacing, double bottom, double radius) {
    const double half = 0.5 * spacing;
    const double top = bottom + 10.0 * spacing;
    const Vec2 polygon[] = {{-half, bottom}, {half, bottom}, {half, top}, {-half, top}};
    const DiskIntersection clipped = intersect_polygon_disk(polygon, Vec2{}, radius);
    return {clipped.moments.area, clipped.moments.centroid().y};
}

// Bisection until the bracket stops shrinking in floating point: ~60 halvings of a bracket of width h.
template <class Below>
double bisect(double lo, double hi, Below below) {
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        (below(mid) ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// The radius for which the top cell with this bottom holds h²: the area grows with the radius.
double radius_for_area(double spacing, double bottom) {
    const double target = spacing * spacing;
    const double lo = std::max(bottom, 0.0);
    double hi = lo + spacing;
    for (int i = 0; top_cell(spacing, bottom, hi).area < target; ++i) {
        if (i == 60) throw Error("hydrostatic layout: no top-row radius holds the cell area");
        hi = lo + 2.0 * (hi - lo);
    }
    return bisect(lo, hi, [&](double r) { return top_cell(spacing, bottom, r).area < target; });
}

std::string number(double v) { return format_number(v); }

// The particle count closest to n that makes a lattice of square cells filling a W × H layer, at rest for
// the sag s: c columns and r rows with c = r W / H a whole number (to 1e-9), so that round(sqrt(c r W / H))
// = c, and a spacing h = W / c with s < h/2 and, for two rows or more, s ≥ h/12 (eq. (H4)). 0 if none
// with at most 10⁴ rows.
long nearest_lattice_count(long n, double width, double height, double sag) {
    long best = 0;
    for (long rows = 1; rows <= 10000; ++rows) {
        const long columns = std::lround(static_cast<double>(rows) * width / height);
        if (columns < 1) continue;
        const double spacing = width / static_cast<double>(columns);
        if (std::abs(static_cast<double>(rows) * spacing - height) > 1e-9 * height) continue;
        if (!(sag < 0.5 * spacing) || (rows > 1 && sag < spacing / 12.0)) continue;
        const long count = columns * rows;
        if (best == 0 || std::abs(count - n) < std::abs(best - n)) best = count;
        if (count > n) break;
    }
    return best;
}

std::string fluid_key(std::size_t f) { return "fluid." + std::to_string(f); }

}  // namespace

TopRowCell solve_top_row(double spacing, double sag) {
    if (!(spacing > 0.0) || !(sag > 0.0)) throw Error("hydrostatic layout: spacing and sag must be positive");
    // The centroid height rises with the bottom: from 0 while the bottom lies below the disk (a bottom of
    // −h does, the disk's radius being about 0.58 h), without bound as the cell becomes a thin cap.
    const auto centroid_at = [&](double bottom) {
        return top_cell(spacing, bottom, radius_for_area(spacing, bottom)).centroid_y;
    };
    const double lo = -spacing;
    double hi = spacing;
    for (int i = 0; centroid_at(hi) < sag; ++i) {
        if (i == 60) throw Error("hydrostatic layout: no top-row cell has its centroid " + number(sag) + " up");
        hi = lo + 2.0 * (hi - lo);
    }
    TopRowCell cell;
    cell.bottom = bisect(lo, hi, [&](double bottom) { return centroid_at(bottom) < sag; });
    cell.radius = radius_for_area(spacing, cell.bottom);
    return cell;
}

const HydrostaticLayer* HydrostaticStack::layer_of(std::size_t fluid) const {
    for (const HydrostaticLayer& layer : layers)
        if (layer.fluid == fluid) return &layer;
    return nullptr;
}

HydrostaticStack hydrostatic_stack(const SceneDef& scene, const KeyLocator& where) {
    const auto fail = [&](const std::string& at, const std::string& message) -> void {
        throw Error(where(at) + ": " + at + ": " + message);
    };
    const Box& box = scene.box;
    const double t = 1e-12 * std::max(box.width(), box.height());
    const Vec2 g = scene.simulation.gravity;
    const double g_norm = norm(g);

    // The layers, by height.
    HydrostaticStack stack;
    bool first = true;
    for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
        const FluidDef& fluid = scene.fluids[f];
        if (fluid.layout != Layout::hydrostatic) continue;
        const std::string key = fluid_key(f);
        if (fluid.region.size() != 1 || fluid.region[0].kind != Shape::Kind::rectangle)
            fail(key + ".region", "a hydrostatic layer's region is one rectangle");
        if (g.x != 0.0 || !(g.y < 0.0)) fail("simulation.gravity", "a hydrostatic layer needs gravity pointing straight down");
        if (first) stack.lattice = fluid.lattice;
        if (fluid.lattice != stack.lattice)
            fail(key + ".lattice", "hydrostatic layers share their lattice: this one is " +
                                       std::string(to_string(fluid.lattice)) + ", the first one " +
                                       std::string(to_string(stack.lattice)));
        first = false;
        HydrostaticLayer layer;
        layer.fluid = f;
        layer.bottom = fluid.region[0].rectangle.min.y;
        layer.top = fluid.region[0].rectangle.max.y;
        layer.sag = scene.simulation.epsilon * scene.simulation.epsilon * fluid.density * g_norm;
        stack.layers.push_back(layer);
    }
    std::stable_sort(stack.layers.begin(), stack.layers.end(),
                     [](const HydrostaticLayer& a, const HydrostaticLayer& b) { return a.bottom < b.bottom; });

    // One column range for all, on the floor, each layer on the one below.
    const Box& base = scene.fluids[stack.layers[0].fluid].region[0].rectangle;
    stack.box = Box{{base.min.x, box.min.y}, {base.max.x, box.max.y}};
    for (std::size_t j = 0; j < stack.layers.size(); ++j) {
        const HydrostaticLayer& layer = stack.layers[j];
        const Box& rectangle = scene.fluids[layer.fluid].region[0].rectangle;
        const std::string key = fluid_key(layer.fluid) + ".region.0";
        if (j == 0 && std::abs(layer.bottom - box.min.y) > t)
            fail(key, "a hydrostatic layer rests on its floor or on another hydrostatic layer: the lowest one has min.y = " +
                          number(layer.bottom) + ", not the box's floor " + number(box.min.y));
        if (j > 0 && std::abs(layer.bottom - stack.layers[j - 1].top) > t)
            fail(key, "a hydrostatic layer rests on its floor or on another hydrostatic layer: min.y = " +
                          number(layer.bottom) + " is not the top " + number(stack.layers[j - 1].top) + " of " +
                          fluid_key(stack.layers[j - 1].fluid));
        if (std::abs(rectangle.min.x - base.min.x) > t || std::abs(rectangle.max.x - base.max.x) > t)
            fail(key, "hydrostatic layers share their columns: x from " + number(base.min.x) + " to " +
                          number(base.max.x) + " as " + fluid_key(stack.layers[0].fluid) + ", not " +
                          number(rectangle.min.x) + " to " + number(rectangle.max.x));
    }
    stack.free_surface = stack.layers.back().top < box.max.y - t;
    const bool square = stack.lattice == LatticeKind::square;

    // Columns from the lowest layer; every layer then needs whole rows of that many cells, square ones on a
    // square lattice, of a height near √3/2 of their width on a hexagonal one (eq. (H9)).
    const double width = stack.box.width();
    const double aspect = square ? 1.0 : std::sqrt(3.0) / 2.0;
    for (std::size_t j = 0; j < stack.layers.size(); ++j) {
        HydrostaticLayer& layer = stack.layers[j];
        const FluidDef& fluid = scene.fluids[layer.fluid];
        const std::string key = fluid_key(layer.fluid) + ".particles";
        const long n = fluid.particles;
        const double height = layer.top - layer.bottom;
        if (j == 0) {
            stack.columns =
                std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n) * aspect * width / height))));
            stack.spacing = width / static_cast<double>(stack.columns);
        }
        const double h = stack.spacing;
        const double ideal_rows = std::max(1.0, std::round(height / (aspect * h)));
        const std::string columns_text =
            j == 0 ? std::to_string(stack.columns) + " columns (round(sqrt(n W / H" + (square ? "" : " · √3/2") + ")))"
                   : "the " + std::to_string(stack.columns) + " columns hydrostatic layers share (those of " +
                         fluid_key(stack.layers[0].fluid) + ")";
        const bool whole_rows = n % stack.columns == 0;
        layer.rows = static_cast<int>(n / stack.columns);
        layer.row_height = height / std::max(layer.rows, 1);
        const bool fills = whole_rows && (square ? std::abs(layer.rows * h - height) <= 1e-9 * height
                                                 : layer.row_height >= 0.7 * h && layer.row_height <= 1.05 * h);
        if (!fills) {
            long suggestion = stack.columns * static_cast<long>(ideal_rows);
            if (j == 0 && stack.layers.size() == 1 && square) suggestion = nearest_lattice_count(n, width, height, layer.sag);
            if (square && std::abs(ideal_rows * h - height) > 1e-9 * height && (j > 0 || stack.layers.size() > 1))
                suggestion = 0;
            const std::string why =
                !whole_rows ? std::to_string(n) + " particles are not whole rows of " + columns_text
                : square ? std::to_string(layer.rows) + " rows of " + std::to_string(stack.columns) +
                               " square cells of side " + number(h) + " are " + number(layer.rows * h) +
                               " high, not the layer's " + number(height)
                         : std::to_string(layer.rows) + " rows of " + std::to_string(stack.columns) +
                               " hexagonal cells are " + number(layer.row_height / h) +
                               " of a cell's width high, not between 0.7 and 1.05";
            fail(key, why + " for a " + number(width) + " × " + number(height) + " layer: " +
                          (suggestion > 0 ? "try " + std::to_string(suggestion) +
                                                " particles (the nearest count whose lattice fills it" +
                                                (square ? " and rests at this ε)" : ")")
                                          : "no lattice of square cells at this ε fills it: change its height, its "
                                            "particles or ε"));
        }
    }

    // Bounds on the softness S = s / h, as bounds on ε (eq. (H3), (H4), (H6)): every site lies inside its cell
    // only if s < h/2 (the lowest row's sites above the floor), and under a free surface the top row's
    // disks of a square lattice cover the bottom corners of their cells (so the row below stays square) only
    // if s ≥ h/12.
    int total_rows = 0;
    for (const HydrostaticLayer& layer : stack.layers) total_rows += layer.rows;
    for (const HydrostaticLayer& layer : stack.layers) {
        const double h = layer.row_height;
        const double rho_g = scene.fluids[layer.fluid].density * g_norm;
        const double s = layer.sag;
        const std::string key = fluid_key(layer.fluid) + ".layout";
        const std::string softness_text = "the sag s = ε²ρ|g| = " + number(s) + " is " + number(s / h) +
                                          " cells (h = " + number(h) + ")";
        if (!(s < 0.5 * h))
            fail(key, "too soft for a resting lattice: " + softness_text + "; it must stay below h/2: make ε smaller than " +
                          number(std::sqrt(0.5 * h / rho_g)));
        const bool top = &layer == &stack.layers.back();
        if (square && top && stack.free_surface && total_rows > 1 && s < h / 12.0)
            fail(key, "too stiff for a square lattice under a free surface: " + softness_text +
                          "; below h/12 the top row's disks would cut the row below: make ε at least " +
                          number(std::sqrt(h / 12.0 / rho_g)) + " or use a single row");
    }

    // Rows from the bottom (eq. (H5)): row k's cell is [β_{k−1}, β_k], its site its sag below the cell's
    // middle; under a free surface the top row of a square lattice is the cell of (H4).
    std::vector<double> row_y, row_sag, row_bisector;
    std::vector<int> row_layer;
    for (std::size_t j = 0; j < stack.layers.size(); ++j) {
        const HydrostaticLayer& layer = stack.layers[j];
        for (int r = 0; r < layer.rows; ++r) {
            row_y.push_back(layer.bottom + (r + 0.5) * layer.row_height - layer.sag);
            row_bisector.push_back(layer.bottom + (r + 1) * layer.row_height);
            row_sag.push_back(layer.sag);
            row_layer.push_back(static_cast<int>(j));
        }
    }
    const std::size_t T = row_y.size() - 1;
    std::vector<double> row_weights(T + 1, 0.0);
    if (square) {
        const double h = stack.spacing;
        if (stack.free_surface) {
            const HydrostaticLayer& top_layer = stack.layers.back();
            stack.top = solve_top_row(h, top_layer.sag);
            const double r = stack.top.radius;
            const double top_base = T == 0 ? box.min.y : row_bisector[T - 1];  // where the rows below end
            row_y[T] = top_base - stack.top.bottom;
            const std::string key = fluid_key(top_layer.fluid);
            if (row_y[T] + r > box.max.y + t)
                fail(key + ".region.0", "the layer's free surface (top-row disks up to y = " + number(row_y[T] + r) +
                                            ") reaches the box's lid: make the box taller");
            if (!(row_y[T] > box.min.y))
                fail(key + ".layout", "too soft for a one-row layer: the sag s = ε²ρ|g| = " + number(top_layer.sag) +
                                          " is " + number(top_layer.sag / h) + " cells (h = " + number(h) + ")");
            row_weights[T] = r * r;
        }
        // Downwards from the top: the bisector of rows k and k + 1 at β_k needs
        // w_k − w_{k+1} = 2 (y_{k+1} − y_k) (β_k − (y_k + y_{k+1}) / 2) (eq. (H2), (H6)).
        for (std::size_t k = T; k-- > 0;) {
            const double gap = row_y[k + 1] - row_y[k];
            row_weights[k] = row_weights[k + 1] + 2.0 * gap * (row_bisector[k] - 0.5 * (row_y[k] + row_y[k + 1]));
        }
        if (!stack.free_surface) {
            double mean = 0.0;
            for (const double w : row_weights) mean += w;
            mean /= static_cast<double>(row_weights.size());
            for (double& w : row_weights) w -= mean;
        }
    }

    // The sites, row by row; a hexagonal lattice staggers its rows by half a column (eq. (H9)).
    const double a = stack.spacing;
    for (std::size_t k = 0; k <= T; ++k) {
        HydrostaticLayer& layer = stack.layers[static_cast<std::size_t>(row_layer[k])];
        if (k == 0 || row_layer[k] != row_layer[k - 1]) layer.first = stack.positions.size();
        const double stagger = square ? 0.0 : (k % 2 == 0 ? -0.25 : 0.25) * a;
        for (int c = 0; c < stack.columns; ++c) {
            stack.positions.push_back({stack.box.min.x + (c + 0.5) * a + stagger, row_y[k]});
            stack.sags.push_back(row_sag[k]);
            stack.target_areas.push_back(a * layer.row_height);
            if (square) stack.weights.push_back(row_weights[k]);
        }
    }
    return stack;
}

std::vector<Vec2> hydrostatic_layout(const HydrostaticStack& stack, std::size_t fluid) {
    const HydrostaticLayer* layer = stack.layer_of(fluid);
    const auto begin = stack.positions.begin() + static_cast<std::ptrdiff_t>(layer->first);
    return {begin, begin + static_cast<std::ptrdiff_t>(layer->rows) * stack.columns};
}

std::vector<double> hydrostatic_weights(const HydrostaticStack& stack, std::size_t fluid) {
    if (stack.weights.size() != stack.positions.size()) return {};  // a settling whose first solve failed
    const HydrostaticLayer* layer = stack.layer_of(fluid);
    const auto begin = stack.weights.begin() + static_cast<std::ptrdiff_t>(layer->first);
    return {begin, begin + static_cast<std::ptrdiff_t>(layer->rows) * stack.columns};
}

namespace {

// The square lattice's derivation checked on the real diagram: every cell of area λ with its centroid its
// row's sag above its site.
void check_square_stack(const SceneDef& scene, const HydrostaticStack& stack) {
    DiagramDef def;
    def.box = stack.box;
    if (stack.free_surface) def.air_weight = 0.0;
    def.backend = scene.solver.backend;
    def.keep_boundaries = false;
    const PowerDiagram diagram = compute_power_diagram(stack.positions, stack.weights, def);
    const double h = stack.spacing;
    for (std::size_t i = 0; i < stack.positions.size(); ++i) {
        const Cell& cell = diagram.cells[i];
        const std::size_t row = i / static_cast<std::size_t>(stack.columns);
        const double lambda = stack.target_areas[i];
        const Vec2 offset = cell.centroid - stack.positions[i];
        if (std::abs(cell.area - lambda) > 1e-8 * lambda || norm(offset - Vec2{0.0, stack.sags[i]}) > 1e-8 * h)
            throw Error("scene " + scene.name + ": hydrostatic layout: cell " + std::to_string(i) + " (row " +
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
    // its cell's centroid. Accelerated by Anderson mixing; restarted from the best iterate when a step makes
    // things worse or its solve fails. Centroids are as accurate as the areas, hence the tight solves.
    StackSettling settling;
    // Newton whatever the run's method: L-BFGS stops near 1e-8 (docs/math.md (T4)), short of these solves.
    OtDef def = ot_def;
    def.keep_boundaries = false;
    def.solver.method = OtMethod::newton;
    def.solver.tolerance = std::min(def.solver.tolerance, 1e-11);
    OtSolver solver;
    constexpr int stall_iterations = 60;
    constexpr double target_residual = 1e-9;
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
                const Vec2 target = ot.diagram.cells[i].centroid - Vec2{0.0, sags[i]};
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

StackSettling settle_hydrostatic_stack(const SceneDef& scene, HydrostaticStack& stack) {
    if (stack.lattice == LatticeKind::square) {
        check_square_stack(scene, stack);
        return {};
    }
    OtDef def;
    def.box = stack.box;
    def.free_surface = stack.free_surface;
    def.solver = scene.solver;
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

std::size_t perturbed_interface(const SceneDef& scene, const HydrostaticStack& stack) {
    std::size_t best = 0;
    double jump = 0.0;
    for (std::size_t j = 1; j < stack.layers.size(); ++j) {
        const double d = scene.fluids[stack.layers[j].fluid].density - scene.fluids[stack.layers[j - 1].fluid].density;
        if (best == 0 || d > jump) {
            best = j;
            jump = d;
        }
    }
    return best;
}

void apply_interface_perturbation(const SceneDef& scene, const HydrostaticStack& stack, std::span<const int> fluid,
                                  std::span<Vec2> positions) {
    const std::size_t above = perturbed_interface(scene, stack);
    if (above == 0) return;
    // ξ = (−(a/κ) sin κx̃ F'(y), a cos κx̃ F(y)) = ∇⊥ of the stream function −(a/κ) sin κx̃ F(y): divergence
    // free, no flux through the walls, the floor and the top, F(y_I) = 1 (eq. (H8)).
    const double a = scene.initial.perturbation_amplitude;
    const double kappa = 2.0 * std::numbers::pi * scene.initial.perturbation_wavenumber / stack.box.width();
    const double floor = stack.layers.front().bottom;
    const double y_interface = stack.layers[above].bottom;
    const double top = stack.layers.back().top;
    const double below_depth = y_interface - floor;
    const double above_depth = top - y_interface;
    for (std::size_t i = 0; i < positions.size(); ++i) {
        if (stack.layer_of(static_cast<std::size_t>(fluid[i])) == nullptr) continue;
        Vec2& p = positions[i];
        const double x = p.x - stack.box.min.x;
        const double y = p.y - y_interface;
        double f = 0.0, df = 0.0;
        if (y >= 0.0) {
            const double d = std::clamp(above_depth - y, 0.0, above_depth);
            f = std::sinh(kappa * d) / std::sinh(kappa * above_depth);
            df = -kappa * std::cosh(kappa * d) / std::sinh(kappa * above_depth);
        } else {
            const double d = std::clamp(y + below_depth, 0.0, below_depth);
            f = std::sinh(kappa * d) / std::sinh(kappa * below_depth);
            df = kappa * std::cosh(kappa * d) / std::sinh(kappa * below_depth);
        }
        p += Vec2{-(a / kappa) * std::sin(kappa * x) * df, a * std::cos(kappa * x) * f};
    }
}

}  // namespace otfluid::detail
