// Newton's linear solver `cholmod` (linear_solver.hpp): CHOLMOD's supernodal Cholesky with OpenBLAS behind
// it, ordered by geometric nested dissection (nested_dissection.hpp). Compiled only with
// OTFLUID_WITH_CHOLMOD (libsuitesparse-dev, libopenblas-dev). docs/design.md, "Newton linear solver".
#include <cholmod.h>

#include <algorithm>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "linear_solver.hpp"
#include "nested_dissection.hpp"
#include "ot_problem.hpp"

// OpenBLAS, behind CHOLMOD's supernodal kernels (cmake/FindCHOLMOD.cmake links it).
extern "C" void openblas_set_num_threads(int count);

namespace otfluid::detail {

namespace {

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

}  // namespace

std::unique_ptr<LinearSolver> make_cholmod_solver() { return std::make_unique<CholmodSolver>(); }

}  // namespace otfluid::detail
