// Internal to the OT solvers: the linear systems J x = b of Newton's method, J the pinned area Jacobian of
// (N1)-(N4), symmetric positive definite. One object per OtSolver workspace, so that an implementation can
// keep what it learnt (the analysis of the sparsity pattern, a preconditioner's set-up) from one system to
// the next. docs/design.md, "Newton linear solver"; measurements in docs/benchmarks.md.
#pragma once

#include <Eigen/SparseCore>
#include <memory>
#include <span>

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
    // solve: at N = 10⁶ the factor is a third of the memory, and the diagrams of the line search follow.
    virtual void release() {}
};

std::unique_ptr<LinearSolver> make_linear_solver(NewtonLinearSolver kind);

}  // namespace otfluid::detail
