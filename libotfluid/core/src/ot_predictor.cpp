// The first-order weight predictor of the time step (docs/math.md, (S4)): how the cell areas change when
// the sites move at fixed weights, and the weight change that undoes it, J_w δw = λ − |C| − J_y δy.
#include <algorithm>
#include <numbers>
#include <string>

#include "ot_problem.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid {

std::vector<double> area_change_of_moves(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                         std::span<const Vec2> moves) {
    if (diagram.cells.size() != sites.size() || moves.size() != sites.size())
        throw Error("area change of moves: " + count_text(static_cast<long>(diagram.cells.size()), "cell") + ", " +
                    count_text(static_cast<long>(sites.size()), "site") + " and " +
                    count_text(static_cast<long>(moves.size()), "move"));
    if (diagram.edge_midpoints.size() != diagram.edges.size())
        throw Error("area change of moves: the diagram has no edge midpoints (build it with DiagramDef::edge_midpoints, "
                    "or solve with OtDef::edge_midpoints)");
    std::vector<double> change(sites.size(), 0.0);
    for (std::size_t k = 0; k < diagram.edges.size(); ++k) {
        const SharedEdge& e = diagram.edges[k];
        const Vec2 midpoint = diagram.edge_midpoints[k];
        const double distance = norm(sites[e.j] - sites[e.i]);
        if (!(e.length > 0.0) || !(distance > 0.0)) continue;
        // The bisector moves along y_j − y_i by ((m − y_i)·δy_i − (m − y_j)·δy_j) / |y_i − y_j| at the
        // edge's midpoint m (and linearly along the edge): area flows from j to i at that rate times ℓ_ij.
        const double flow = e.length / distance *
                            (dot(midpoint - sites[e.i], moves[e.i]) - dot(midpoint - sites[e.j], moves[e.j]));
        change[e.i] += flow;
        change[e.j] -= flow;
    }
    // A site's disk moves with it: its arcs sweep ∫ n·δy ds = arc_normal·δy (G8).
    for (std::size_t i = 0; i < sites.size(); ++i) change[i] += dot(diagram.cells[i].arc_normal, moves[i]);
    return change;
}

std::vector<Vec2> area_change_of_moves_transposed(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                                  std::span<const double> multipliers) {
    if (diagram.cells.size() != sites.size() || multipliers.size() != sites.size())
        throw Error("transposed area change of moves: " + count_text(static_cast<long>(diagram.cells.size()), "cell") +
                    ", " + count_text(static_cast<long>(sites.size()), "site") + " and " +
                    count_text(static_cast<long>(multipliers.size()), "multiplier"));
    if (diagram.edge_midpoints.size() != diagram.edges.size())
        throw Error("transposed area change of moves: the diagram has no edge midpoints (build it with "
                    "DiagramDef::edge_midpoints, or solve with OtDef::edge_midpoints)");
    // Each term of area_change_of_moves read the other way (C7): the flow of edge (i, j) enters μ·J_y δy as
    // (μ_i − μ_j) flow, the arcs as μ_i arc_normal·δy_i.
    std::vector<Vec2> out(sites.size());
    for (std::size_t k = 0; k < diagram.edges.size(); ++k) {
        const SharedEdge& e = diagram.edges[k];
        const Vec2 midpoint = diagram.edge_midpoints[k];
        const double distance = norm(sites[e.j] - sites[e.i]);
        if (!(e.length > 0.0) || !(distance > 0.0)) continue;
        const double scale = e.length / distance * (multipliers[e.i] - multipliers[e.j]);
        out[e.i] += scale * (midpoint - sites[e.i]);
        out[e.j] -= scale * (midpoint - sites[e.j]);
    }
    for (std::size_t i = 0; i < sites.size(); ++i) out[i] += multipliers[i] * diagram.cells[i].arc_normal;
    return out;
}

namespace detail {

WeightPrediction predict_weights(const OtProblem& problem, const OtResult& previous, std::span<const Vec2> moves,
                                 NewtonWorkspace& workspace) {
    const Stopwatch watch;
    WeightPrediction prediction;
    prediction.weights = previous.weights;
    const std::vector<double> shift = area_change_of_moves(previous.diagram, problem.sites, moves);
    std::vector<double> step;
    if (holds_jacobian_at(workspace, problem.sites, previous.weights)) {
        // Surface tension factorised J at this diagram already (C6): the same system, one factorisation.
        std::vector<double> rhs(problem.size());
        for (std::size_t i = 0; i < rhs.size(); ++i)
            rhs[i] = problem.targets[i] - previous.diagram.cells[i].area - shift[i];
        prediction.solved = solve_with_held_jacobian(problem, previous.diagram, previous.weights, rhs, workspace, step,
                                                     prediction.profile);
    } else {
        prediction.solved = solve_predictor_system(problem, previous.diagram, previous.weights, shift, workspace, step,
                                                   prediction.profile);
    }
    release_held_jacobian(workspace);
    if (prediction.solved)
        for (std::size_t i = 0; i < step.size(); ++i) {
            double& w = prediction.weights[i];
            w += step[i];
            // With air C_i lies in its disk, so |C_i| = λ_i needs π w_i ≥ λ_i: where the disk starts to cut
            // a cell the areas stop being linear in w, and the linear step can overshoot below that bound.
            if (problem.def->free_surface) w = std::max(w, problem.targets[i] / std::numbers::pi);
        }
    prediction.profile.total_ms = watch.milliseconds();
    return prediction;
}

}  // namespace detail
}  // namespace otfluid
