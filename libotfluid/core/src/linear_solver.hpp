// Internal to the OT solvers: the linear systems J x = b of Newton's method, J the pinned area Jacobian of
// (N1)-(N4), symmetric positive definite. One object per OtSolver workspace, so that an implementation can
// keep what it learnt (the analysis of the sparsity pattern, a preconditioner's set-up) from one system to
// the next. docs/design.md, "Newton linear solver"; measurements in docs/benchmarks.md.
// Eigen's two (cholesky, conjugate_gradient) are in linear_solver.cpp, which also holds make_linear_solver,
// the one place that maps a NewtonLinearSolver to its implementation; each optional one is in its own file,
// compiled only when its CMake option is on: linear_solver_cholmod.cpp (OTFLUID_WITH_CHOLMOD) and
// linear_solver_boomeramg.cpp (OTFLUID_WITH_HYPRE).
#pragma once

#include <Eigen/SparseCore>
#include <algorithm>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "otfluid/ot_solver.hpp"

namespace otfluid::detail {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Vector = Eigen::VectorXd;

class LinearSolver {
public:
    virtual ~LinearSolver() = default;
    // Factorises J (or sets up its preconditioner); false when it cannot, e.g. J is not positive definite
    // or not finite. Its time goes to profile.factorisation_ms. J is stored with both triangles, columns
    // sorted; an implementation may keep what depends only on its sparsity pattern while that stays the
    // same, with results bitwise the same as from scratch.
    virtual bool factorise(const SparseMatrix& jacobian, OtProfile& profile) = 0;
    // Solves J x = b with the J of the last factorise(); an iterative method may stop at a relative
    // residual of `forcing`, a direct one ignores it. False when the solve failed or x is not finite. Its
    // time goes to profile.linear_solve_ms.
    virtual bool solve(const Vector& rhs, double forcing, Vector& x, OtProfile& profile) = 0;
    // Where the unknowns are (unknown i at site i), for a solver that orders them by geometry; kept by
    // reference until the next call. Without it (or with the wrong count) such a solver orders by the graph.
    virtual void set_geometry(std::span<const Vec2>) {}
    // Frees what only solves with the last factorisation need (the numeric factor), keeping what the next
    // factorise() can reuse; solve() is then invalid until the next factorise(). Newton calls it after its
    // solve above max_unknowns_to_spend_memory: at N = 10⁶ the factor is a third of the memory, and the
    // diagrams of the line search follow; below that it keeps the factor for solve_near.
    virtual void release() {}
    // Solves J x = b for a J near the last one factorised (Newton uses it for the later steps of one solve)
    // by conjugate gradients preconditioned with that factorisation, to a relative
    // residual of `forcing` in at most max_iterations: a few triangular solves where a factorisation would
    // cost ten or more. False (x unspecified) when no factorisation is kept or CG does not get there in
    // time; the caller then factorises J. Serial arithmetic in a fixed order: bitwise across thread counts.
    // Its time goes to profile.linear_solve_ms.
    virtual bool solve_near(const SparseMatrix&, const Vector&, double, int, Vector&, OtProfile&) { return false; }
};

// Conjugate gradients on J x = b (x from 0) with the preconditioner `apply` (z = M⁻¹ r; false: failed), to
// ‖b − J x‖ ≤ forcing ‖b‖ in at most max_iterations. It gives up early when the residual's rate so far
// would need more than max_iterations. True when it got there. Shared by the solvers' solve_near.
bool preconditioned_cg(const SparseMatrix& jacobian, const Vector& rhs, double forcing, int max_iterations,
                       const std::function<bool(const Vector&, Vector&)>& apply, Vector& x);

// Up to this many unknowns the solvers may spend memory to save time: Newton keeps the numeric factor between
// its steps for solve_near, CHOLMOD gets its matrix permuted by a copy. Above it the memory rules (at
// N = 10⁶ the factor is a third of the peak, and the peak is at its goal: docs/benchmarks.md).
constexpr std::size_t max_unknowns_to_spend_memory = 400000;

// The implementation of `kind` (automatic must have been resolved); throws otfluid::Error for a solver this
// build lacks (not_built_in_reason).
std::unique_ptr<LinearSolver> make_linear_solver(NewtonLinearSolver kind);

// The optional implementations, defined only in a build that has them (build_config.hpp).
std::unique_ptr<LinearSolver> make_cholmod_solver();
std::unique_ptr<LinearSolver> make_boomeramg_solver();

// The pattern of the last matrix analysed, to tell when a new one has the same.
class PatternMemory {
public:
    bool same_as(const SparseMatrix& a) const {
        return static_cast<Eigen::Index>(outer_.size()) == a.cols() + 1 &&
               static_cast<Eigen::Index>(inner_.size()) == a.nonZeros() &&
               std::equal(outer_.begin(), outer_.end(), a.outerIndexPtr()) &&
               std::equal(inner_.begin(), inner_.end(), a.innerIndexPtr());
    }
    void remember(const SparseMatrix& a) {
        outer_.assign(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1);
        inner_.assign(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros());
    }

private:
    std::vector<int> outer_;
    std::vector<int> inner_;
};

}  // namespace otfluid::detail
