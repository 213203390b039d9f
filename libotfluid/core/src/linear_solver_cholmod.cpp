// Newton's linear solver `cholmod` (linear_solver.hpp): CHOLMOD's supernodal Cholesky with OpenBLAS behind
// it, ordered by geometric nested dissection (nested_dissection.hpp). Compiled only with
// OTFLUID_WITH_CHOLMOD (libsuitesparse-dev, libopenblas-dev). docs/design.md, "Newton linear solver".
#include <cholmod.h>

#include <algorithm>
#include <utility>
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
// thread: with two its results differ in the last bits, and CHOLMOD's with them (a test checks). The numeric
// factor stays until the next factorise() (or release()), for solve_near's preconditioned CG.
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
            order_.clear();
            slot_.clear();
            if (geometric && static_cast<std::size_t>(jacobian.rows()) > max_unknowns_to_spend_memory) {
                // No copy: CHOLMOD permutes J itself (the same bits, more time, less memory).
                cholmod_sparse a = view(jacobian);
                const std::vector<int> order = geometric_order(jacobian);
                common_.method[0].ordering = CHOLMOD_GIVEN;
                factor_ = cholmod_analyze_p(&a, const_cast<int*>(order.data()), nullptr, 0, &common_);
            } else if (geometric) {
                order_ = geometric_order(jacobian);
                plan_permuted_lower(jacobian);
                fill_permuted_lower(jacobian);
                cholmod_sparse b = permuted_view();
                common_.method[0].ordering = CHOLMOD_NATURAL;
                factor_ = cholmod_analyze(&b, &common_);
            } else {
                cholmod_sparse a = view(jacobian);
                common_.method[0].ordering = CHOLMOD_AMD;
                factor_ = cholmod_analyze(&a, &common_);
            }
            pattern_.remember(jacobian);
        } else if (!order_.empty()) {
            fill_permuted_lower(jacobian);
        }
        cholmod_sparse a = order_.empty() ? view(jacobian) : permuted_view();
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
        const bool solved = apply_factor(rhs, x);
        // What the factorisation freed goes back before the line search's diagrams (release() does the
        // same where Newton frees the factor itself).
        return_free_memory();
        profile.linear_solve_ms += watch.milliseconds();
        return solved;
    }
    bool solve_near(const SparseMatrix& jacobian, const Vector& rhs, double forcing, int max_iterations, Vector& x,
                    OtProfile& profile) override {
        if (!factor_ || factor_->xtype == CHOLMOD_PATTERN || factor_->n != static_cast<std::size_t>(jacobian.rows()))
            return false;
        const Stopwatch watch;
        const bool solved = preconditioned_cg(jacobian, rhs, forcing, max_iterations,
                                              [&](const Vector& r, Vector& z) { return apply_factor(r, z); }, x);
        profile.linear_solve_ms += watch.milliseconds();
        return solved;
    }

private:
    std::vector<int> geometric_order(const SparseMatrix& jacobian) const {
        return nested_dissection_order(
            points_, std::span<const int>(jacobian.outerIndexPtr(), static_cast<std::size_t>(jacobian.cols()) + 1),
            std::span<const int>(jacobian.innerIndexPtr(), static_cast<std::size_t>(jacobian.nonZeros())));
    }
    // x = J⁻¹ b with the kept numeric factor (of P J Pᵀ with the geometric order P).
    bool apply_factor(const Vector& rhs, Vector& x) {
        const SerialOpenMpRegions serial;
        const Eigen::Index n = rhs.size();
        const bool permuted = !order_.empty();
        if (permuted) {
            permuted_rhs_.resize(n);
            for (Eigen::Index k = 0; k < n; ++k) permuted_rhs_[k] = rhs[order_[static_cast<std::size_t>(k)]];
        }
        cholmod_dense b{};
        b.nrow = b.nzmax = b.d = static_cast<std::size_t>(rhs.size());
        b.ncol = 1;
        b.x = const_cast<double*>(permuted ? permuted_rhs_.data() : rhs.data());
        b.xtype = CHOLMOD_REAL;
        b.dtype = CHOLMOD_DOUBLE;
        cholmod_dense* solution = cholmod_solve(CHOLMOD_A, factor_, &b, &common_);
        const bool solved = solution != nullptr;
        if (solved) {
            const double* y = static_cast<const double*>(solution->x);
            x.resize(n);
            if (permuted)
                for (Eigen::Index k = 0; k < n; ++k) x[order_[static_cast<std::size_t>(k)]] = y[k];
            else
                x = Eigen::Map<const Vector>(y, n);
            cholmod_free_dense(&solution, &common_);
        }
        return solved && x.allFinite();
    }

    // Up to max_unknowns_to_spend_memory:
    // the lower triangle of P J Pᵀ, column k = J's column order_[k], handed to CHOLMOD in its natural order:
    // CHOLMOD would otherwise form it from J by two permuted transposes in each factorisation, and more in
    // each analysis, a tenth of a cold solve at N = 10⁵ (docs/benchmarks.md). Its etree, supernodes and
    // numeric factor are those of CHOLMOD's own permutation by order_, so the results are the same bits.
    // The plan, made once per analysed pattern: where each entry of J's lower part goes (slot_, −1 for
    // the upper part), rows ascending in every column.
    void plan_permuted_lower(const SparseMatrix& jacobian) {
        const std::size_t n = order_.size();
        position_.resize(n);
        for (std::size_t k = 0; k < n; ++k) position_[static_cast<std::size_t>(order_[k])] = static_cast<int>(k);
        const int* outer = jacobian.outerIndexPtr();
        const int* inner = jacobian.innerIndexPtr();
        slot_.assign(static_cast<std::size_t>(jacobian.nonZeros()), -1);
        permuted_outer_.assign(n + 1, 0);
        permuted_inner_.clear();
        std::vector<std::pair<int, int>> column;   // (new row, entry of J)
        for (std::size_t k = 0; k < n; ++k) {
            const int c = order_[k];
            column.clear();
            for (int p = outer[c]; p < outer[c + 1]; ++p) {
                const int row = position_[static_cast<std::size_t>(inner[p])];
                if (row >= static_cast<int>(k)) column.emplace_back(row, p);
            }
            std::sort(column.begin(), column.end());
            for (const auto& [row, p] : column) {
                slot_[static_cast<std::size_t>(p)] = static_cast<int>(permuted_inner_.size());
                permuted_inner_.push_back(row);
            }
            permuted_outer_[k + 1] = static_cast<int>(permuted_inner_.size());
        }
        permuted_values_.resize(permuted_inner_.size());
    }
    void fill_permuted_lower(const SparseMatrix& jacobian) {
        const double* value = jacobian.valuePtr();
        for (std::size_t p = 0; p < slot_.size(); ++p)
            if (slot_[p] >= 0) permuted_values_[static_cast<std::size_t>(slot_[p])] = value[p];
    }
    cholmod_sparse permuted_view() {
        return symmetric_view(order_.size(), permuted_inner_.size(), permuted_outer_.data(), permuted_inner_.data(),
                              permuted_values_.data());
    }
    static cholmod_sparse view(const SparseMatrix& a) {
        return symmetric_view(static_cast<std::size_t>(a.rows()), static_cast<std::size_t>(a.nonZeros()),
                              const_cast<int*>(a.outerIndexPtr()), const_cast<int*>(a.innerIndexPtr()),
                              const_cast<double*>(a.valuePtr()));
    }
    // CHOLMOD's view of compressed columns, sorted, of which it reads the lower triangle (stype −1).
    static cholmod_sparse symmetric_view(std::size_t n, std::size_t nonzeros, int* outer, int* inner, double* value) {
        cholmod_sparse s{};
        s.nrow = s.ncol = n;
        s.nzmax = nonzeros;
        s.p = outer;
        s.i = inner;
        s.x = value;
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
    std::vector<int> order_;        // the geometric elimination order (empty: CHOLMOD orders J by AMD)
    std::vector<int> position_;     // its inverse
    std::vector<int> slot_;         // per entry of J: its place in the permuted lower triangle, or −1
    std::vector<int> permuted_outer_, permuted_inner_;
    std::vector<double> permuted_values_;
    Vector permuted_rhs_;
};

}  // namespace

std::unique_ptr<LinearSolver> make_cholmod_solver() { return std::make_unique<CholmodSolver>(); }

}  // namespace otfluid::detail
