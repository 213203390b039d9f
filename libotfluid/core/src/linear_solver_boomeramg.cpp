// Newton's linear solver `boomeramg` (linear_solver.hpp): Hypre's conjugate gradients preconditioned by
// BoomerAMG. Compiled only with OTFLUID_WITH_HYPRE (libhypre-dev, which brings OpenMPI). docs/design.md,
// "Newton linear solver" and "Optional solvers".
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <HYPRE_utilities.h>
#include <mpi.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "linear_solver.hpp"
#include "ot_problem.hpp"

namespace otfluid::detail {

namespace {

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

std::unique_ptr<LinearSolver> make_boomeramg_solver() { return std::make_unique<BoomerAmgSolver>(); }

}  // namespace otfluid::detail
