// Initial states from plain inputs (shapes, counts, densities, g, ε, box, seed): where a simulation's
// particles start. The relaxed layout (random points spread by Lloyd iterations), lattices filling
// shapes, the hydrostatic stack of layers at their discrete rest (docs/math.md (H1)-(H9)), the settling
// of sites towards rest (H9), the pressurised start of a flow (I1)-(I6), and the perturbations. Errors are
// InitialStateError, which names the layer (an index into the caller's list) and the shape it is about, so
// that a scene reader can name its keys.
#pragma once

#include <array>
#include <cstddef>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "otfluid/error.hpp"
#include "otfluid/geometry.hpp"
#include "otfluid/names.hpp"
#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

// The lattice of the hydrostatic and lattice layouts (docs/scenes.md, "Layouts").
enum class LatticeKind {
    hexagonal,  // staggered rows, settled to the discrete equilibrium: a stable rest state
    square,     // the closed form of docs/math.md (H1)-(H7): exact, but a saddle (noise grows e-fold in ~7 steps)
};
inline constexpr std::array<EnumName<LatticeKind>, 2> lattice_kind_names{
    {{LatticeKind::hexagonal, "hexagonal"}, {LatticeKind::square, "square"}}};
constexpr std::span<const EnumName<LatticeKind>> names_of(LatticeKind) { return lattice_kind_names; }
constexpr std::string_view kind_of(LatticeKind) { return "lattice"; }

// What an InitialStateError is about: a layer's region (or one of its shapes), its particle count, its
// softness (ε, ρ and g together), the gravity, or the perturbation.
enum class LayoutInput { region, particles, softness, gravity, perturbation_amplitude, perturbation_wavenumber };

class InitialStateError : public Error {
public:
    static constexpr std::size_t no_shape = static_cast<std::size_t>(-1);
    InitialStateError(LayoutInput input, std::size_t layer, std::string reason, std::size_t shape = no_shape);

    LayoutInput input;
    std::size_t layer;    // index into the layers the caller gave
    std::size_t shape;    // index into that layer's shapes, or no_shape
    std::string reason;   // what what() says after "layer L (shape S): "
};

// ---- relaxed and lattice layouts ---------------------------------------------------------------------

// A uniform double in [0, 1) from the top 53 bits of one draw: the same on every platform, unlike
// std::uniform_real_distribution.
inline double uniform01(std::mt19937_64& random) { return static_cast<double>(random() >> 11) * 0x1.0p-53; }

// The particles per shape of a region: `particles` split by area, largest remainder first. The shapes'
// areas must be positive and finite.
std::vector<int> particles_per_shape(std::span<const Shape> region, long particles);

// Random points in each shape (particles_per_shape of them), each spread by `lloyd_iterations` Lloyd
// iterations clipped to its shape; draws from `random`, shape after shape.
std::vector<Vec2> relaxed_layout(std::span<const Shape> region, long particles, int lloyd_iterations,
                                 DiagramBackend backend, std::mt19937_64& random);

// The points of a square or hexagonal lattice filling each shape of a region (particles_per_shape of them;
// docs/scenes.md, "Lattice"). check_lattice throws InitialStateError (particles, at `layer` and the shape)
// when some shape's count makes no lattice filling it, with counts that would; lattice_layout checks too.
void check_lattice(std::span<const Shape> region, long particles, LatticeKind kind, std::size_t layer = 0);
std::vector<Vec2> lattice_layout(std::span<const Shape> region, long particles, LatticeKind kind,
                                 std::size_t layer = 0);

// ---- the hydrostatic stack ---------------------------------------------------------------------------

// One layer of a hydrostatic stack: a rectangle of fluid of this density and particle count.
struct HydrostaticLayerDef {
    Box rectangle;
    double density = 1.0;
    long particles = 0;
    std::string name;   // how messages about another layer name this one ("fluid.0"); "" for "layer j"
};
// Layers stacked on the floor of `box` under gravity g (straight down), at spring length ε. The layers
// may be given in any order (they are sorted by height); errors name them by their index here.
struct HydrostaticDef {
    Box box;
    Vec2 gravity{0.0, -9.81};
    double epsilon = 0.01;
    LatticeKind lattice = LatticeKind::hexagonal;
    std::vector<HydrostaticLayerDef> layers;
};

// The top row of a hydrostatic layer, relative to its site (docs/math.md, "Hydrostatic layout" (H1)-(H4)): the
// cell is [−h/2, h/2] × [bottom, ∞) ∩ disk(0, radius), of area h² and centroid (0, s).
struct TopRowCell {
    double bottom = 0.0;
    double radius = 0.0;
};
// Nested bisection on (bottom, radius) for spacing h and sag s > 0; throws otfluid::Error if it fails.
TopRowCell solve_top_row(double spacing, double sag);

// The stack (docs/math.md, "Hydrostatic layout" (H1)-(H4) and "Stratified layers" (H5)-(H8)): its layers
// sharing `columns` columns of width `spacing` across the bottom layer's x-range, stacked from the floor.
// `box` is where the stack rests: those columns from the floor to the lid, its sides walls or gates
// (removed at t = 0). Layer j has `rows` rows of height `row_height`; on a square lattice (row_height =
// spacing) the positions and weights are the closed form of (H2)-(H7); on a hexagonal one the rows are
// staggered by half a column and settle_hydrostatic_stack moves the sites to the discrete equilibrium (H9).
// With a free surface (air above the top layer) the air weight is 0; without one the weights have mean 0.
struct HydrostaticLayer {
    std::size_t layer = 0;                 // index into HydrostaticDef::layers
    double density = 1.0;
    int rows = 0;
    double row_height = 0.0;
    double sag = 0.0;                      // s = ε² ρ |g|
    double bottom = 0.0;
    double top = 0.0;
    std::size_t first = 0;                 // its first particle in `positions`
};
struct HydrostaticStack {
    Box box;
    LatticeKind lattice = LatticeKind::hexagonal;
    int columns = 1;
    double spacing = 0.0;
    bool free_surface = false;
    TopRowCell top;                        // square lattice: the top row's cell, with a free surface
    std::vector<HydrostaticLayer> layers;  // bottom first
    std::vector<Vec2> positions;           // layer by layer from the bottom, row by row, columns left to right
    std::vector<double> weights;           // empty until known (hexagonal: after settling)
    std::vector<double> sags;              // per particle
    std::vector<double> target_areas;      // per particle

    const HydrostaticLayer* layer_of(std::size_t layer) const;
    // The positions and weights of one layer (no weights when they are not known).
    std::vector<Vec2> layer_positions(std::size_t layer) const;
    std::vector<double> layer_weights(std::size_t layer) const;
};

// The stack's layers, columns and rows, without its sites: what the counts decide. Throws
// InitialStateError when the layers cannot rest as such a stack: regions that do not stack (region), a
// gravity that is not straight down (gravity), counts that are no lattice (particles: the message suggests
// nearest_hydrostatic_count, which this same check accepts), too soft or too stiff a layer (softness: it
// gives the ε that works).
HydrostaticStack check_hydrostatic_counts(const HydrostaticDef& def);
// The same and, on a square lattice under a free surface, its top row (eq. (H4)), refused when its disks
// reach the lid (region) or its sites sink below the floor (softness): what checking a scene needs.
HydrostaticStack plan_hydrostatic_stack(const HydrostaticDef& def);
// The planned stack with its sites, sags, target areas and (square lattice) its closed-form weights.
HydrostaticStack hydrostatic_stack(const HydrostaticDef& def);

// The particle count nearest to `requested` (ties: the smaller) whose rows and softness layer `layer` of
// the stack accepts (check_hydrostatic_counts), the other layers' counts as given, or 0 when none within
// [1, 2·requested + 10⁴] does. The count errors' suggestions and particles_rounding = "nearest" use it.
long nearest_hydrostatic_count(const HydrostaticDef& def, std::size_t layer, long requested);

// ---- settling to rest --------------------------------------------------------------------------------

struct StackSettling {
    int iterations = 0;
    double residual = 0.0;                 // max |c_i − x_i − s_i ŷ| / h at the end
    std::string warning;
};
// The iteration (H9) for any particles in the OT problem `def` (its box the walls and gates they rest
// between): x ← c(x) − s ŷ, Anderson-accelerated, at most max_iterations, from `positions` and the warm
// start `weights`, both replaced by the iterate nearest to rest. The warning is set only when the very
// first solve failed.
StackSettling settle_to_rest(std::vector<Vec2>& positions, std::vector<double>& weights,
                             std::span<const double> target_areas, std::span<const double> sags, const OtDef& def,
                             int max_iterations);
// Square lattice: the derivation checked on the real diagram of the stack alone in its box (every cell of
// area λ with its centroid its row's sag above its site; throws otfluid::Error when not); hexagonal: the
// sites moved to that equilibrium by settle_to_rest, to 1e-9 of a cell or until it stalls (cells cut by a
// free surface, an unstable interface), with a warning when it stopped more than 1e-3 of a cell from rest.
StackSettling settle_hydrostatic_stack(HydrostaticStack& stack, const SolverDef& solver);

// ---- the pressurised start ---------------------------------------------------------------------------

// A flow's velocity gradient at a particle, ∂u_a/∂x_b: xy = ∂u_x/∂y, yx = ∂u_y/∂x.
struct VelocityGradient {
    double xx = 0.0, xy = 0.0, yx = 0.0, yy = 0.0;
    double divergence() const { return xx + yy; }
    double trace_of_square() const { return xx * xx + 2.0 * xy * yx + yy * yy; }   // tr((∇u)²), eq. (I1)
};

// The pressure a flow needs at t = 0 on a diagram, and the acceleration it gives (docs/math.md (I2)-(I5)):
// −∇·(∇p/ρ) = tr((∇u)²) − ∇·g by finite volumes on the cells, p = 0 on the free surface's arcs, no flux of
// the acceleration through the box's walls; a_i = g − ∇p/ρ averaged over cell i (Green–Gauss, (I5)).
struct FlowPressure {
    std::vector<double> pressure;      // p_i at the sites
    std::vector<Vec2> accelerations;   // a_i = Du/Dt at t = 0
};
// `diagram` is the OT diagram at `sites` with its boundaries (air weight 0 with a free surface), `weights`
// its weights; densities and gradients are per particle. Throws otfluid::Error when the diagram has no
// boundaries or obstacles, or the linear system cannot be solved.
FlowPressure flow_pressure(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const double> weights,
                           bool free_surface, std::span<const double> densities,
                           std::span<const VelocityGradient> gradients, Vec2 gravity);

// The sites moved so that the springs already hold that pressure (docs/math.md (I6)): the fixed point
// x = c(x) − ε² ρ (a − g) by settle_to_rest's iteration, a from flow_pressure on the diagram each of two
// passes starts from, held fixed within the pass. With u = 0 it is settle_to_rest's hydrostatic rest
// (d_i = s_i ŷ) up to the discretisation of a ≈ 0 (exact for a closed box). With surface tension the sites
// are those where the springs, the offsets and the surface-tension force balance (D3): the residual is then
// max |c − x − d + ε² f/λ| / h.
struct PressurisedStartDef {
    OtDef ot;                  // box, free surface, solver, obstacles (then the fluid must be at rest: (I7))
    double epsilon = 0.01;
    Vec2 gravity{0.0, -9.81};
    int max_iterations = 200;
    // σ_i per particle (N/m in 2D); empty or all 0: none. With σ > 0 the springs hold the pressure p_ε = p − μ
    // (the capillary part μ is the transport's, (C10)) and the sites are relaxed to the balance with the
    // surface-tension force (docs/math.md (D1)-(D5)), at most max_capillary_iterations steps.
    std::vector<double> tensions;
    int max_capillary_iterations = 2000;
};
struct PressurisedStart {
    StackSettling settling;            // iterations (both passes), residual max |c − x − d| / h, warning
    FlowPressure flow;                 // at the final sites (with obstacles: a = 0, the pressure not computed)
};
// From `positions` and the warm start `weights` (empty for none), both replaced by the final iterate;
// densities and gradients per particle (the gradients at the given positions).
PressurisedStart pressurised_start(std::vector<Vec2>& positions, std::vector<double>& weights,
                                   std::span<const double> target_areas, std::span<const double> densities,
                                   std::span<const VelocityGradient> gradients, const PressurisedStartDef& def);

// ---- perturbations -----------------------------------------------------------------------------------

// y += a cos(2π k (x − x0) / W) sin(π (y − y0) / H) over the box, then kept strictly inside it.
void apply_sine_perturbation(const Box& box, double amplitude, int wavenumber, std::span<Vec2> positions);

// The interface the "interface" perturbation displaces: the index in stack.layers of the layer above the
// largest density jump upwards (≥ 1), or 0 when the stack has a single layer.
std::size_t perturbed_interface(const HydrostaticStack& stack);
// Throws InitialStateError (perturbation_wavenumber at the layer above the interface) when the mode is
// finer than the lattice resolves (k > columns / 2) or the stack has a single layer, and
// (perturbation_amplitude) when the displacement could take a particle out of the stack's box.
void check_interface_perturbation(const HydrostaticStack& stack, double amplitude, int wavenumber);
// The solenoidal displacement of the linear Rayleigh–Taylor eigenmode (docs/math.md, (H8)) about that
// interface, amplitude a and wavenumber κ = 2π k / W, applied to the particles whose layer (an index into
// HydrostaticDef::layers, per particle; no_layer for particles outside the stack) is in the stack.
inline constexpr int no_layer = -1;
void apply_interface_perturbation(const HydrostaticStack& stack, double amplitude, int wavenumber,
                                  std::span<const int> layer_of_particle, std::span<Vec2> positions);

}  // namespace otfluid
