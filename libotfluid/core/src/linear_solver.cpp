// The Newton linear solvers (linear_solver.hpp): Eigen's SimplicialLDLT, Eigen's conjugate gradient with an
// incomplete Cholesky preconditioner, CHOLMOD's supernodal Cholesky and Hypre's BoomerAMG as the
// preconditioner of conjugate gradients. docs/design.md, "Newton linear solver".
#include "linear_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <HYPRE_utilities.h>
#include <cholmod.h>
#include <mpi.h>

#include <algorithm>
#include <cstring>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <numeric>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "nested_dissection.hpp"
#include "ot_problem.hpp"

// OpenBLAS, behind CHOLMOD's supernodal kernels (cmake/FindCHOLMOD.cmake links it).
extern "C" void openblas_set_num_threads(int count);

namespace otfluid::detail {

namespace {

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
        return cholesky_.info() == Eigen::Success;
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

// Hands the heap's free memory back to the system (glibc). A diagram's triangulation at N = 10⁶ is ~250 MB
// of mid-sized blocks that glibc keeps after they are freed; a factor allocated on top of them set the peak
// memory of a solve (10 % more at N = 3·10⁵). Called before each factorisation and after each release.
void return_free_memory() {
#ifdef __GLIBC__
    malloc_trim(0);
#endif
}

// CHOLMOD's own parallel loops (Debian's build has `omp parallel for num_threads(4)` in its supernodal
// code) would oversubscribe two cores: they run on one thread, as CHOLMOD's results are the same either way.
class SerialOpenMpRegions {
public:
    SerialOpenMpRegions() {
#ifdef _OPENMP
        saved_ = omp_get_max_active_levels();
        omp_set_max_active_levels(0);
#endif
    }
    ~SerialOpenMpRegions() {
#ifdef _OPENMP
        omp_set_max_active_levels(saved_);
#endif
    }
    SerialOpenMpRegions(const SerialOpenMpRegions&) = delete;
    SerialOpenMpRegions& operator=(const SerialOpenMpRegions&) = delete;

private:
    int saved_ = 0;
};

// CHOLMOD's supernodal (or, for small fill, simplicial) Cholesky, through its C API with a view of Eigen's
// arrays (stype −1: CHOLMOD reads the lower triangle). Ordered by geometric nested dissection from the sites
// (nested_dissection.hpp), or by AMD when it has no geometry. The symbolic analysis (ordering, elimination
// tree, supernodes) is kept while the pattern stays the same, and for the geometric ordering the sites too:
// in a solve's last steps (between the steps of a simulation the sites move). A different pattern is
// analysed afresh: an AMD ordering kept from an earlier pattern made L
// 15 times denser at N = 10⁵ by the fifth step of a cold solve (docs/benchmarks.md). OpenBLAS runs on one
// thread: with two its results differ in the last bits, and CHOLMOD's with them (a test checks).
class CholmodSolver final : public LinearSolver {
public:
    CholmodSolver() {
        openblas_set_num_threads(1);
        cholmod_start(&common_);
        common_.print = 0;
        common_.error_handler = nullptr;
        common_.supernodal = CHOLMOD_AUTO;
        common_.nmethods = 1;
        common_.method[0].ordering = CHOLMOD_AMD;
        common_.postorder = 1;
    }
    ~CholmodSolver() override {
        if (factor_) cholmod_free_factor(&factor_, &common_);
        cholmod_finish(&common_);
    }
    CholmodSolver(const CholmodSolver&) = delete;
    CholmodSolver& operator=(const CholmodSolver&) = delete;

    bool factorise(const SparseMatrix& jacobian, OtProfile& profile) override {
        const Stopwatch watch;
        const SerialOpenMpRegions serial;
        openblas_set_num_threads(1);
        return_free_memory();
        cholmod_sparse a = view(jacobian);
        // A geometric ordering is a function of the pattern and the sites: kept for the same pattern only at
        // the same sites (within a solve), so that a kept analysis is the one a fresh solve would make and a
        // run resumed from a dump factorises as the uninterrupted run did.
        const bool geometric =
            points_.size() == static_cast<std::size_t>(jacobian.rows());
        const bool same_sites = !geometric || std::equal(points_.begin(), points_.end(), analysed_points_.begin(),
                                                         analysed_points_.end());
        if (!factor_ || !pattern_.same_as(jacobian) || !same_sites) {
            if (factor_) cholmod_free_factor(&factor_, &common_);
            analysed_points_.assign(points_.begin(), points_.end());
            if (geometric) {
                std::vector<int> order = nested_dissection_order(
                    points_, std::span<const int>(jacobian.outerIndexPtr(), static_cast<std::size_t>(jacobian.cols()) + 1),
                    std::span<const int>(jacobian.innerIndexPtr(), static_cast<std::size_t>(jacobian.nonZeros())));
                common_.method[0].ordering = CHOLMOD_GIVEN;
                factor_ = cholmod_analyze_p(&a, order.data(), nullptr, 0, &common_);
            } else {
                common_.method[0].ordering = CHOLMOD_AMD;
                factor_ = cholmod_analyze(&a, &common_);
            }
            pattern_.remember(jacobian);
        }
        const bool ok = factor_ && cholmod_factorize(&a, factor_, &common_) && common_.status == CHOLMOD_OK &&
                        factor_->minor == factor_->n;
        profile.factorisation_ms += watch.milliseconds();
        return ok;
    }
    void set_geometry(std::span<const Vec2> points) override { points_ = points; }
    void release() override {
        // Back to the symbolic factor: its values are freed, its structure kept for an unchanged pattern.
        if (factor_ && factor_->xtype != CHOLMOD_PATTERN)
            cholmod_change_factor(CHOLMOD_PATTERN, factor_->is_ll, factor_->is_super, 1, 1, factor_, &common_);
        return_free_memory();
    }
    bool solve(const Vector& rhs, double, Vector& x, OtProfile& profile) override {
        const Stopwatch watch;
        const SerialOpenMpRegions serial;
        cholmod_dense b{};
        b.nrow = b.nzmax = b.d = static_cast<std::size_t>(rhs.size());
        b.ncol = 1;
        b.x = const_cast<double*>(rhs.data());
        b.xtype = CHOLMOD_REAL;
        b.dtype = CHOLMOD_DOUBLE;
        cholmod_dense* solution = cholmod_solve(CHOLMOD_A, factor_, &b, &common_);
        const bool solved = solution != nullptr;
        if (solved) {
            x = Eigen::Map<const Vector>(static_cast<const double*>(solution->x), rhs.size());
            cholmod_free_dense(&solution, &common_);
        }
        profile.linear_solve_ms += watch.milliseconds();
        return solved && x.allFinite();
    }

private:
    static cholmod_sparse view(const SparseMatrix& a) {
        cholmod_sparse s{};
        s.nrow = s.ncol = static_cast<std::size_t>(a.rows());
        s.nzmax = static_cast<std::size_t>(a.nonZeros());
        s.p = const_cast<int*>(a.outerIndexPtr());
        s.i = const_cast<int*>(a.innerIndexPtr());
        s.x = const_cast<double*>(a.valuePtr());
        s.stype = -1;
        s.itype = CHOLMOD_INT;
        s.xtype = CHOLMOD_REAL;
        s.dtype = CHOLMOD_DOUBLE;
        s.sorted = 1;
        s.packed = 1;
        return s;
    }

    cholmod_common common_{};
    cholmod_factor* factor_ = nullptr;
    PatternMemory pattern_;
    std::vector<Vec2> analysed_points_;   // the sites the kept analysis was ordered by
    std::span<const Vec2> points_;
};

// Hypre's conjugate gradients preconditioned by one BoomerAMG V-cycle (HMIS coarsening, extended+i
// interpolation, l1 symmetric Gauss–Seidel: the settings for 2D graph Laplacians of Hypre's manual), on a
// single MPI rank. Debian's Hypre is built with MPI, so MPI is initialised on first use (a plain process is
// a singleton rank) and never finalised: MPI allows one initialisation per process.
class BoomerAmgSolver final : public LinearSolver {
public:
    BoomerAmgSolver() {
        int initialised = 0;
        MPI_Initialized(&initialised);
        if (!initialised) {
            int provided = 0;
            MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
            HYPRE_Init();
        }
    }
    ~BoomerAmgSolver() override { release_hierarchy(); }
    void release() override { release_hierarchy(); }
    BoomerAmgSolver(const BoomerAmgSolver&) = delete;
    BoomerAmgSolver& operator=(const BoomerAmgSolver&) = delete;

    bool factorise(const SparseMatrix& jacobian, OtProfile& profile) override {
        const Stopwatch watch;
        release_hierarchy();
        const int n = static_cast<int>(jacobian.rows());
        HYPRE_IJMatrixCreate(MPI_COMM_SELF, 0, n - 1, 0, n - 1, &matrix_);
        HYPRE_IJMatrixSetObjectType(matrix_, HYPRE_PARCSR);
        // Symmetric: column r of the compressed-column matrix is row r.
        std::vector<HYPRE_Int> sizes(static_cast<std::size_t>(n)), rows(static_cast<std::size_t>(n));
        for (int r = 0; r < n; ++r) {
            sizes[static_cast<std::size_t>(r)] = jacobian.outerIndexPtr()[r + 1] - jacobian.outerIndexPtr()[r];
            rows[static_cast<std::size_t>(r)] = r;
        }
        HYPRE_IJMatrixSetRowSizes(matrix_, sizes.data());
        HYPRE_IJMatrixInitialize(matrix_);
        HYPRE_IJMatrixSetValues(matrix_, n, sizes.data(), rows.data(), jacobian.innerIndexPtr(), jacobian.valuePtr());
        HYPRE_IJMatrixAssemble(matrix_);
        HYPRE_IJMatrixGetObject(matrix_, reinterpret_cast<void**>(&parcsr_));
        for (HYPRE_IJVector* v : {&rhs_, &x_}) {
            HYPRE_IJVectorCreate(MPI_COMM_SELF, 0, n - 1, v);
            HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
            HYPRE_IJVectorInitialize(*v);
            HYPRE_IJVectorAssemble(*v);
        }
        HYPRE_IJVectorGetObject(rhs_, reinterpret_cast<void**>(&par_rhs_));
        HYPRE_IJVectorGetObject(x_, reinterpret_cast<void**>(&par_x_));
        indices_.resize(static_cast<std::size_t>(n));
        std::iota(indices_.begin(), indices_.end(), 0);

        HYPRE_BoomerAMGCreate(&amg_);
        HYPRE_BoomerAMGSetCoarsenType(amg_, 10);      // HMIS
        HYPRE_BoomerAMGSetInterpType(amg_, 6);        // extended+i
        HYPRE_BoomerAMGSetPMaxElmts(amg_, 4);
        HYPRE_BoomerAMGSetStrongThreshold(amg_, 0.25);
        HYPRE_BoomerAMGSetRelaxType(amg_, 8);         // l1-scaled symmetric Gauss–Seidel
        HYPRE_BoomerAMGSetNumSweeps(amg_, 1);
        HYPRE_BoomerAMGSetMaxIter(amg_, 1);           // one V-cycle per application
        HYPRE_BoomerAMGSetTol(amg_, 0.0);
        HYPRE_BoomerAMGSetPrintLevel(amg_, 0);
        HYPRE_ParCSRPCGCreate(MPI_COMM_SELF, &pcg_);
        HYPRE_PCGSetTwoNorm(pcg_, 1);
        HYPRE_PCGSetMaxIter(pcg_, std::max(1000, n / 10));
        HYPRE_PCGSetPrecond(pcg_, reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSolve),
                            reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSetup), amg_);
        const bool ok = HYPRE_ParCSRPCGSetup(pcg_, parcsr_, par_rhs_, par_x_) == 0;
        HYPRE_ClearAllErrors();
        profile.factorisation_ms += watch.milliseconds();
        return ok;
    }
    bool solve(const Vector& rhs, double forcing, Vector& x, OtProfile& profile) override {
        const Stopwatch watch;
        const int n = static_cast<int>(rhs.size());
        const std::vector<double> zero(static_cast<std::size_t>(n), 0.0);
        HYPRE_IJVectorSetValues(rhs_, n, indices_.data(), rhs.data());
        HYPRE_IJVectorSetValues(x_, n, indices_.data(), zero.data());
        HYPRE_PCGSetTol(pcg_, forcing);
        HYPRE_ParCSRPCGSolve(pcg_, parcsr_, par_rhs_, par_x_);
        double residual = 0.0;
        HYPRE_PCGGetFinalRelativeResidualNorm(pcg_, &residual);
        HYPRE_ClearAllErrors();  // "did not converge" is read from the residual instead
        x.resize(n);
        HYPRE_IJVectorGetValues(x_, n, indices_.data(), x.data());
        profile.linear_solve_ms += watch.milliseconds();
        return residual <= forcing && x.allFinite();
    }

private:
    void release_hierarchy() {
        if (pcg_) HYPRE_ParCSRPCGDestroy(pcg_);
        if (amg_) HYPRE_BoomerAMGDestroy(amg_);
        if (matrix_) HYPRE_IJMatrixDestroy(matrix_);
        if (rhs_) HYPRE_IJVectorDestroy(rhs_);
        if (x_) HYPRE_IJVectorDestroy(x_);
        pcg_ = amg_ = nullptr;
        matrix_ = nullptr;
        rhs_ = x_ = nullptr;
    }

    HYPRE_IJMatrix matrix_ = nullptr;
    HYPRE_ParCSRMatrix parcsr_ = nullptr;
    HYPRE_IJVector rhs_ = nullptr, x_ = nullptr;
    HYPRE_ParVector par_rhs_ = nullptr, par_x_ = nullptr;
    HYPRE_Solver amg_ = nullptr, pcg_ = nullptr;
    std::vector<HYPRE_Int> indices_;
};

}  // namespace

std::unique_ptr<LinearSolver> make_linear_solver(NewtonLinearSolver kind) {
    switch (kind) {
        case NewtonLinearSolver::automatic:   // resolved by size before it gets here; CHOLMOD if not
        case NewtonLinearSolver::cholmod: return std::make_unique<CholmodSolver>();
        case NewtonLinearSolver::cholesky: return std::make_unique<CholeskySolver>();
        case NewtonLinearSolver::conjugate_gradient: return std::make_unique<ConjugateGradientSolver>();
        case NewtonLinearSolver::boomeramg: return std::make_unique<BoomerAmgSolver>();
    }
    return std::make_unique<CholmodSolver>();
}

}  // namespace otfluid::detail
