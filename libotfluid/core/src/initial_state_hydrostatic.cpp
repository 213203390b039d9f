// The hydrostatic stack: layers of a square or hexagonal lattice stacked on the floor, each at its own
// discrete hydrostatic equilibrium with the pressure continuous across the interfaces (docs/math.md,
// "Hydrostatic layout" (H1)-(H4) for one layer, "Stratified layers" (H5)-(H8) for several). Planned in
// steps (the layers by height, their columns and rows, their softness, the top row), each step a function
// whose refusals name the layer; then the sites and the closed-form weights.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/format.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/initial_state.hpp"
#include "initial_state_internal.hpp"

namespace otfluid {

namespace {

std::string number(double v) { return detail::layout_number(v); }

std::string name_of(const HydrostaticDef& def, std::size_t layer) {
    return def.layers[layer].name.empty() ? "layer " + std::to_string(layer) : def.layers[layer].name;
}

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

// How a plan reports a refusal: at once, or (when the nearest accepted count of one layer is searched)
// only the refusals of that layer, the others skipped.
class Refusals {
public:
    explicit Refusals(std::optional<std::size_t> only_layer = {}) : only_(only_layer) {}
    void refuse(LayoutInput input, std::size_t layer, const std::string& reason, std::size_t shape = 0) const {
        if (!only_ || *only_ == layer) throw InitialStateError(input, layer, reason, shape);
    }

private:
    std::optional<std::size_t> only_;
};

constexpr double hexagon_height = 0.86602540378443864676;  // √3/2: a hexagonal lattice's rows per column width

// The layers by height, checked to rest on the floor and on one another across one column range.
HydrostaticStack stacked_layers(const HydrostaticDef& def, const Refusals& refusals) {
    const Box& box = def.box;
    const double t = 1e-12 * std::max(box.width(), box.height());
    const Vec2 g = def.gravity;
    HydrostaticStack stack;
    stack.lattice = def.lattice;
    if (def.layers.empty()) throw Error("hydrostatic layout: no layers");
    if (!(box.width() > 0.0) || !(box.height() > 0.0) || !std::isfinite(box.area()) || !(def.epsilon > 0.0) ||
        !std::isfinite(def.epsilon) || !std::isfinite(norm(g)))
        throw Error("hydrostatic layout: the box must have a positive finite area, ε and g must be finite, ε positive");
    for (std::size_t j = 0; j < def.layers.size(); ++j) {
        const Box& r = def.layers[j].rectangle;
        if (!(r.width() > 0.0) || !(r.height() > 0.0) || !std::isfinite(r.area()))
            throw InitialStateError(LayoutInput::region, j, "an empty, inverted or infinite rectangle", 0);
        if (!(def.layers[j].density > 0.0) || !std::isfinite(def.layers[j].density))
            throw InitialStateError(LayoutInput::softness, j, "the density must be positive and finite");
        if (def.layers[j].particles < 1)
            throw InitialStateError(LayoutInput::particles, j, "a layer needs at least one particle");
    }
    for (std::size_t j = 0; j < def.layers.size(); ++j) {
        if (g.x != 0.0 || !(g.y < 0.0))
            refusals.refuse(LayoutInput::gravity, j, "a hydrostatic layer needs gravity pointing straight down");
        const HydrostaticLayerDef& layer_def = def.layers[j];
        HydrostaticLayer layer;
        layer.layer = j;
        layer.density = layer_def.density;
        layer.bottom = layer_def.rectangle.min.y;
        layer.top = layer_def.rectangle.max.y;
        layer.sag = def.epsilon * def.epsilon * layer_def.density * norm(g);
        stack.layers.push_back(layer);
    }
    std::stable_sort(stack.layers.begin(), stack.layers.end(),
                     [](const HydrostaticLayer& a, const HydrostaticLayer& b) { return a.bottom < b.bottom; });
    const Box& base = def.layers[stack.layers[0].layer].rectangle;
    stack.box = Box{{base.min.x, box.min.y}, {base.max.x, box.max.y}};
    for (std::size_t j = 0; j < stack.layers.size(); ++j) {
        const HydrostaticLayer& layer = stack.layers[j];
        const Box& rectangle = def.layers[layer.layer].rectangle;
        if (j == 0 && std::abs(layer.bottom - box.min.y) > t)
            refusals.refuse(LayoutInput::region, layer.layer,
                            "a hydrostatic layer rests on its floor or on another hydrostatic layer: the lowest one "
                            "has min.y = " + number(layer.bottom) + ", not the box's floor " + number(box.min.y));
        if (j > 0 && std::abs(layer.bottom - stack.layers[j - 1].top) > t)
            refusals.refuse(LayoutInput::region, layer.layer,
                            "a hydrostatic layer rests on its floor or on another hydrostatic layer: min.y = " +
                                number(layer.bottom) + " is not the top " + number(stack.layers[j - 1].top) +
                                " of " + name_of(def, stack.layers[j - 1].layer));
        if (std::abs(rectangle.min.x - base.min.x) > t || std::abs(rectangle.max.x - base.max.x) > t)
            refusals.refuse(LayoutInput::region, layer.layer,
                            "hydrostatic layers share their columns: x from " + number(base.min.x) + " to " +
                                number(base.max.x) + " as " + name_of(def, stack.layers[0].layer) +
                                ", not " + number(rectangle.min.x) + " to " + number(rectangle.max.x));
    }
    stack.free_surface = stack.layers.back().top < box.max.y - t;
    return stack;
}

// Columns from the lowest layer; every layer then needs whole rows of that many cells, square ones on a
// square lattice, of a height near √3/2 of their width on a hexagonal one (eq. (H9)). The refusal says
// why a count does not fill its layer; the suggestion is made by the caller (nearest_hydrostatic_count).
void fill_rows(const HydrostaticDef& def, HydrostaticStack& stack, const Refusals& refusals) {
    const bool square = stack.lattice == LatticeKind::square;
    const double width = stack.box.width();
    const double aspect = square ? 1.0 : hexagon_height;
    for (std::size_t j = 0; j < stack.layers.size(); ++j) {
        HydrostaticLayer& layer = stack.layers[j];
        const long n = def.layers[layer.layer].particles;
        const double height = layer.top - layer.bottom;
        if (j == 0) {
            stack.columns =
                std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n) * aspect * width / height))));
            stack.spacing = width / static_cast<double>(stack.columns);
        }
        const double h = stack.spacing;
        const bool whole_rows = n % stack.columns == 0;
        layer.rows = static_cast<int>(n / stack.columns);
        layer.row_height = height / std::max(layer.rows, 1);
        const bool fills = whole_rows && layer.rows > 0 &&
                           (square ? std::abs(layer.rows * h - height) <= 1e-9 * height
                                   : layer.row_height >= 0.7 * h && layer.row_height <= 1.05 * h);
        if (fills) continue;
        const std::string columns_text =
            j == 0 ? std::to_string(stack.columns) + " columns (round(sqrt(n W / H" + (square ? "" : " · √3/2") + ")))"
                   : "the " + std::to_string(stack.columns) + " columns hydrostatic layers share (those of " +
                         name_of(def, stack.layers[0].layer) + ")";
        const std::string why =
            !whole_rows || layer.rows == 0 ? std::to_string(n) + " particles are not whole rows of " + columns_text
            : square ? std::to_string(layer.rows) + " rows of " + std::to_string(stack.columns) +
                           " square cells of side " + number(h) + " are " + number(layer.rows * h) +
                           " high, not the layer's " + number(height)
                     : std::to_string(layer.rows) + " rows of " + std::to_string(stack.columns) +
                           " hexagonal cells are " + number(layer.row_height / h) +
                           " of a cell's width high, not between 0.7 and 1.05";
        refusals.refuse(LayoutInput::particles, layer.layer,
                        why + " for a " + number(width) + " × " + number(height) + " layer");
    }
}

// Bounds on the softness S = s / h, as bounds on ε (eq. (H3), (H4), (H6)): every site lies inside its cell
// only if s < h/2 (the lowest row's sites above the floor), and under a free surface the top row's disks of
// a square lattice cover the bottom corners of their cells (so the row below stays square) only if s ≥ h/12.
void check_softness(const HydrostaticDef& def, const HydrostaticStack& stack, const Refusals& refusals) {
    const bool square = stack.lattice == LatticeKind::square;
    int total_rows = 0;
    for (const HydrostaticLayer& layer : stack.layers) total_rows += layer.rows;
    for (const HydrostaticLayer& layer : stack.layers) {
        const double h = layer.row_height;
        const double rho_g = layer.density * norm(def.gravity);
        const double s = layer.sag;
        const std::string softness_text = "the sag s = ε²ρ|g| = " + number(s) + " is " + number(s / h) +
                                          " cells (h = " + number(h) + ")";
        if (!(s < 0.5 * h))
            refusals.refuse(LayoutInput::softness, layer.layer,
                            "too soft for a resting lattice: " + softness_text +
                                "; it must stay below h/2: make ε smaller than " + number(std::sqrt(0.5 * h / rho_g)));
        const bool top = &layer == &stack.layers.back();
        if (square && top && stack.free_surface && total_rows > 1 && s < h / 12.0)
            refusals.refuse(LayoutInput::softness, layer.layer,
                            "too stiff for a square lattice under a free surface: " + softness_text +
                                "; below h/12 the top row's disks would cut the row below: make ε at least " +
                                number(std::sqrt(h / 12.0 / rho_g)) + " or use a single row");
    }
}

// Rows from the bottom (eq. (H5)): row k's cell is [β_{k−1}, β_k], its site its sag below the cell's
// middle; under a free surface the top row of a square lattice is the cell of (H4).
struct Rows {
    std::vector<double> y, sag, bisector;
    std::vector<int> layer;  // index into stack.layers
};
Rows rows_of(const HydrostaticStack& stack) {
    Rows rows;
    for (std::size_t j = 0; j < stack.layers.size(); ++j) {
        const HydrostaticLayer& layer = stack.layers[j];
        for (int r = 0; r < layer.rows; ++r) {
            rows.y.push_back(layer.bottom + (r + 0.5) * layer.row_height - layer.sag);
            rows.bisector.push_back(layer.bottom + (r + 1) * layer.row_height);
            rows.sag.push_back(layer.sag);
            rows.layer.push_back(static_cast<int>(j));
        }
    }
    return rows;
}

// The square lattice's top row under a free surface (eq. (H4)): its cell, and where its sites then sit.
// Refused when its disks reach the lid or its sites sink below the floor.
double square_top_row(const HydrostaticDef& def, HydrostaticStack& stack, const Rows& rows, const Refusals& refusals) {
    const double h = stack.spacing;
    const Box& box = def.box;
    const double t = 1e-12 * std::max(box.width(), box.height());
    const HydrostaticLayer& top_layer = stack.layers.back();
    stack.top = solve_top_row(h, top_layer.sag);
    const double r = stack.top.radius;
    const std::size_t T = rows.y.size() - 1;
    const double top_base = T == 0 ? box.min.y : rows.bisector[T - 1];  // where the rows below end
    const double y = top_base - stack.top.bottom;
    if (y + r > box.max.y + t)
        refusals.refuse(LayoutInput::region, top_layer.layer,
                        "the layer's free surface (top-row disks up to y = " + number(y + r) +
                            ") reaches the box's lid: make the box taller");
    if (!(y > box.min.y))
        refusals.refuse(LayoutInput::softness, top_layer.layer,
                        "too soft for a one-row layer: the sag s = ε²ρ|g| = " + number(top_layer.sag) + " is " +
                            number(top_layer.sag / h) + " cells (h = " + number(h) + ")");
    return y;
}

// The layers, their rows and their softness: what the counts decide.
HydrostaticStack plan_counts(const HydrostaticDef& def, const Refusals& refusals) {
    HydrostaticStack stack = stacked_layers(def, refusals);
    fill_rows(def, stack, refusals);
    check_softness(def, stack, refusals);
    return stack;
}

bool accepts(const HydrostaticDef& def, std::size_t layer, long count) {
    HydrostaticDef trial = def;
    trial.layers[layer].particles = count;
    try {
        (void)plan_counts(trial, Refusals(layer));
    } catch (const InitialStateError&) {
        return false;
    }
    return true;
}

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

const HydrostaticLayer* HydrostaticStack::layer_of(std::size_t layer) const {
    for (const HydrostaticLayer& l : layers)
        if (l.layer == layer) return &l;
    return nullptr;
}

std::vector<Vec2> HydrostaticStack::layer_positions(std::size_t layer) const {
    const HydrostaticLayer* l = layer_of(layer);
    const auto begin = positions.begin() + static_cast<std::ptrdiff_t>(l->first);
    return {begin, begin + static_cast<std::ptrdiff_t>(l->rows) * columns};
}

std::vector<double> HydrostaticStack::layer_weights(std::size_t layer) const {
    if (weights.size() != positions.size()) return {};  // a settling whose first solve failed
    const HydrostaticLayer* l = layer_of(layer);
    const auto begin = weights.begin() + static_cast<std::ptrdiff_t>(l->first);
    return {begin, begin + static_cast<std::ptrdiff_t>(l->rows) * columns};
}

long nearest_hydrostatic_count(const HydrostaticDef& def, std::size_t layer, long requested) {
    if (layer >= def.layers.size()) throw Error("nearest_hydrostatic_count: no layer " + std::to_string(layer));
    const long highest = 2 * std::max(requested, 0L) + 10000;
    // Only whole rows can fill a layer: multiples of the shared columns above the bottom layer; for the
    // bottom one, c r for the c columns that c r itself gives (fill_rows). These, nearest first, to the check.
    HydrostaticStack stack;
    HydrostaticDef trial = def;
    trial.layers[layer].particles = std::max(requested, 1L);
    try {
        stack = stacked_layers(trial, Refusals(layer));
    } catch (const InitialStateError&) {
        return 0;  // the layer's region does not stack: no count helps
    }
    std::vector<long> candidates;
    const bool square = stack.lattice == LatticeKind::square;
    const double width = stack.box.width();
    if (stack.layers[0].layer == layer) {
        const double height = stack.layers[0].top - stack.layers[0].bottom;
        const double k = (square ? 1.0 : hexagon_height) * width / height;  // columns = round(sqrt(n k))
        for (long c = 1; (static_cast<double>(c) - 0.5) * (static_cast<double>(c) - 0.5) / k <= static_cast<double>(highest); ++c) {
            const double lowest_rows = (static_cast<double>(c) - 0.5) * (static_cast<double>(c) - 0.5) / (k * static_cast<double>(c));
            const double highest_rows = (static_cast<double>(c) + 0.5) * (static_cast<double>(c) + 0.5) / (k * static_cast<double>(c));
            for (long r = std::max(1L, static_cast<long>(lowest_rows) - 1); r <= static_cast<long>(highest_rows) + 1; ++r) {
                const long n = c * r;
                const long columns =
                    std::max(1L, std::lround(std::sqrt(static_cast<double>(n) * (square ? 1.0 : hexagon_height) * width / height)));
                if (columns == c && n <= highest) candidates.push_back(n);
            }
        }
    } else {
        const long n0 = def.layers[stack.layers[0].layer].particles;
        const double height0 = stack.layers[0].top - stack.layers[0].bottom;
        const long columns = std::max(
            1L, std::lround(std::sqrt(static_cast<double>(n0) * (square ? 1.0 : hexagon_height) * width / height0)));
        for (long n = columns; n <= highest; n += columns) candidates.push_back(n);
    }
    std::sort(candidates.begin(), candidates.end(), [&](long a, long b) {
        const long da = std::abs(a - requested), db = std::abs(b - requested);
        return da != db ? da < db : a < b;
    });
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (const long n : candidates)
        if (accepts(def, layer, n)) return n;
    return 0;
}

HydrostaticStack check_hydrostatic_counts(const HydrostaticDef& def) {
    try {
        return plan_counts(def, Refusals());
    } catch (const InitialStateError& e) {
        if (e.input != LayoutInput::particles) throw;
        // Every count suggested is one the same check accepts (docs/scenes.md, "Hydrostatic layout").
        const long suggestion = nearest_hydrostatic_count(def, e.layer, def.layers[e.layer].particles);
        const bool square = def.lattice == LatticeKind::square;
        throw InitialStateError(
            e.input, e.layer,
            e.reason + ": " +
                (suggestion > 0 ? "try " + std::to_string(suggestion) +
                                      " particles (the nearest count whose lattice fills it" +
                                      (square ? " and rests at this ε)" : ")")
                                : std::string(square ? "no lattice of square cells at this ε fills it: change its "
                                                       "height, its particles or ε"
                                                     : "no hexagonal lattice fills it: change its height or ε")),
            e.shape);
    }
}

HydrostaticStack plan_hydrostatic_stack(const HydrostaticDef& def) {
    HydrostaticStack stack = check_hydrostatic_counts(def);
    if (stack.lattice == LatticeKind::square && stack.free_surface) (void)square_top_row(def, stack, rows_of(stack), Refusals());
    return stack;
}

HydrostaticStack hydrostatic_stack(const HydrostaticDef& def) {
    HydrostaticStack stack = plan_hydrostatic_stack(def);
    const bool square = stack.lattice == LatticeKind::square;
    Rows rows = rows_of(stack);
    const std::size_t T = rows.y.size() - 1;
    std::vector<double> row_weights(T + 1, 0.0);
    if (square) {
        if (stack.free_surface) {
            rows.y[T] = square_top_row(def, stack, rows, Refusals());
            row_weights[T] = stack.top.radius * stack.top.radius;
        }
        // Downwards from the top: the bisector of rows k and k + 1 at β_k needs
        // w_k − w_{k+1} = 2 (y_{k+1} − y_k) (β_k − (y_k + y_{k+1}) / 2) (eq. (H2), (H6)).
        for (std::size_t k = T; k-- > 0;) {
            const double gap = rows.y[k + 1] - rows.y[k];
            row_weights[k] = row_weights[k + 1] + 2.0 * gap * (rows.bisector[k] - 0.5 * (rows.y[k] + rows.y[k + 1]));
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
        HydrostaticLayer& layer = stack.layers[static_cast<std::size_t>(rows.layer[k])];
        if (k == 0 || rows.layer[k] != rows.layer[k - 1]) layer.first = stack.positions.size();
        const double stagger = square ? 0.0 : (k % 2 == 0 ? -0.25 : 0.25) * a;
        for (int c = 0; c < stack.columns; ++c) {
            stack.positions.push_back({stack.box.min.x + (c + 0.5) * a + stagger, rows.y[k]});
            stack.sags.push_back(rows.sag[k]);
            stack.target_areas.push_back(a * layer.row_height);
            if (square) stack.weights.push_back(row_weights[k]);
        }
    }
    return stack;
}

}  // namespace otfluid
