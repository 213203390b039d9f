// The Newton linear solvers (linear_solver.hpp) that need only Eigen: SimplicialLDLT and conjugate
// gradients with an incomplete Cholesky preconditioner; and the one registration of every solver,
// make_linear_solver. docs/design.md, "Newton linear solver" and "Optional solvers".
#include "linear_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "ot_problem.hpp"
#include "otfluid/error.hpp"

namespace otfluid {

std::string not_built_in_reason(NewtonLinearSolver kind) {
    if (built_in(kind)) return {};
    const bool cholmod = kind == NewtonLinearSolver::cholmod;
    return "this build of otfluid has no " + std::string(cholmod ? "CHOLMOD" : "Hypre (BoomerAMG)") +
           ": it was configured with " + (cholmod ? "OTFLUID_WITH_CHOLMOD" : "OTFLUID_WITH_HYPRE") +
           "=OFF, or without " + (cholmod ? "libsuitesparse-dev and libopenblas-dev" : "libhypre-dev") +
           " installed; \"auto\", \"cholesky\" and \"conjugate_gradient\" are always built in";
}

}  // namespace otfluid

namespace otfluid::detail {

bool preconditioned_cg(const SparseMatrix& jacobian, const Vector& rhs, double forcing, int max_iterations,
                       const std::function<bool(const Vector&, Vector&)>& apply, Vector& x) {
    const Eigen::Index n = rhs.size();
    if (jacobian.rows() != n || jacobian.cols() != n) return false;
    const double rhs_norm = rhs.norm();
    x.setZero(n);
    if (!(rhs_norm > 0.0)) return rhs_norm == 0.0;
    const double goal = forcing * rhs_norm;
    Vector residual = rhs;
    Vector z(n);
    if (!apply(residual, z)) return false;
    Vector direction = z;
    Vector product(n);
    double rz = residual.dot(z);
    for (int k = 1; k <= max_iterations; ++k) {
        product.noalias() = jacobian * direction;
        const double curvature = direction.dot(product);
        if (!(curvature > 0.0) || !std::isfinite(rz)) return false;
        const double step = rz / curvature;
        x += step * direction;
        residual -= step * product;
        const double norm = residual.norm();
        if (norm <= goal) return x.allFinite();
        // The rate so far, (‖r_k‖/‖b‖)^(1/k), extrapolated: give up as soon as it would need more than the
        // iterations allowed, so that a factor too far from J costs a few solves, not max_iterations.
        const double progress = std::log(norm / rhs_norm);
        if (k >= 2 && std::log(forcing) * k < max_iterations * progress) return false;
        if (!apply(residual, z)) return false;
        const double rz_next = residual.dot(z);
        direction = z + (rz_next / rz) * direction;
        rz = rz_next;
    }
    return false;
}

namespace {

// Sparse LDLᵀ with AMD ordering: exact up to rounding, no pivoting needed since J is SPD.
class CholeskySolver final : public LinearSolver {
public:
    bool factorise(const SparseMatrix& jacobian, OtProfile& profile) override {
        const Stopwatch watch;
        if (!pattern_.same_as(jacobian)) {
            cholesky_.analyzePattern(jacobian);
            pattern_.remember(jacobian);
        }
        cholesky_.factorize(jacobian);
        profile.factorisation_ms += watch.milliseconds();
        factorised_ = cholesky_.info() == Eigen::Success;
        return factorised_;
    }
    bool solve_near(const SparseMatrix& jacobian, const Vector& rhs, double forcing, int max_iterations, Vector& x,
                    OtProfile& profile) override {
        if (!factorised_ || cholesky_.rows() != jacobian.rows()) return false;
        const Stopwatch watch;
        const bool solved = preconditioned_cg(jacobian, rhs, forcing, max_iterations,
                                              [&](const Vector& r, Vector& z) {
                                                  z = cholesky_.solve(r);
                                                  return true;
                                              },
                                              x);
        profile.linear_solve_ms += watch.milliseconds();
        return solved;
    }
    bool solve(const Vector& rhs, double, Vector& x, OtProfile& profile) override {
        const Stopwatch watch;
        x = cholesky_.solve(rhs);
        profile.linear_solve_ms += watch.milliseconds();
        return cholesky_.info() == Eigen::Success && x.allFinite();
    }

private:
    Eigen::SimplicialLDLT<SparseMatrix> cholesky_;
    PatternMemory pattern_;
    bool factorised_ = false;
};

// An inexact Newton step. The forcing term must be tight: the Jacobian is an ill-conditioned graph
// Laplacian, and at a residual of 0.1 the step was 60% off the exact one (N = 10⁴), which the damping
// rejects; Newton asks for min(1e-4, error).
class ConjugateGradientSolver final : public LinearSolver {
public:
    bool factorise(const SparseMatrix& jacobian, OtProfile& profile) override {
        const Stopwatch watch;
        cg_.setMaxIterations(std::max<Eigen::Index>(1000, jacobian.rows()));
        cg_.compute(jacobian);
        profile.factorisation_ms += watch.milliseconds();
        return cg_.info() == Eigen::Success;
    }
    bool solve(const Vector& rhs, double forcing, Vector& x, OtProfile& profile) override {
        const Stopwatch watch;
        cg_.setTolerance(forcing);
        x = cg_.solve(rhs);
        profile.linear_solve_ms += watch.milliseconds();
        return (cg_.info() == Eigen::Success || cg_.error() <= forcing) && x.allFinite();
    }

private:
    Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::IncompleteCholesky<double>> cg_;
};

}  // namespace

std::unique_ptr<LinearSolver> make_linear_solver(NewtonLinearSolver kind) {
    switch (kind) {
        case NewtonLinearSolver::automatic:   // resolved by size before it gets here
        case NewtonLinearSolver::cholesky: return std::make_unique<CholeskySolver>();
        case NewtonLinearSolver::conjugate_gradient: return std::make_unique<ConjugateGradientSolver>();
        case NewtonLinearSolver::cholmod:
#if OTFLUID_WITH_CHOLMOD
            return make_cholmod_solver();
#else
            break;
#endif
        case NewtonLinearSolver::boomeramg:
#if OTFLUID_WITH_HYPRE
            return make_boomeramg_solver();
#else
            break;
#endif
    }
    throw Error("Newton linear solver \"" + std::string(to_string(kind)) + "\": " + not_built_in_reason(kind));
}

}  // namespace otfluid::detail
