// Internal to the CGAL backend: the geometric traits its Regular_triangulation_2 runs on. They are CGAL's
// Exact_predicates_inexact_constructions_kernel with one predicate sped up: the power test of four weighted
// points, which decides every edge of the regular triangulation while it is built (docs/math.md, (P6)).
//
// Why: CGAL 5.5's Epick has static filters for the orientation test but not for the power test, which it
// evaluates in interval arithmetic first (switching the FPU's rounding mode twice per call) and exactly
// when that is not sure. In a profile of one diagram of 10⁵ uniform sites that interval evaluation was 22 %
// of the time, the largest single cost. Here the determinant is evaluated once in plain double precision
// with an a-priori error bound, a semi-static filter in the manner of CGAL's own static filters and
// Shewchuk's predicates; only when the bound cannot certify its sign is CGAL's predicate called. The sign
// returned is therefore always the exact one: the triangulations, and every diagram, are bitwise those of
// Epick (a test builds both and compares them vertex for vertex).
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

namespace otfluid::detail {

// The sign of the power test (CGAL's power_side_of_oriented_power_circleC2: the 3×3 determinant of the
// points p, q, r translated so that t is the origin, lifted by |x|² − w) when double precision can certify
// it, else 0 (the caller asks the exact predicate).
//
// The bound (u = 2⁻⁵³): each translated coordinate carries a relative error ≤ u, each lifted height an
// absolute one ≤ 7u·(dx² + dy² + |w| + |w_t|), and evaluating the determinant from the perturbed entries
// adds ≤ 5u of its permanent P (the sum of the six products' magnitudes, heights replaced by the bounds
// above); so |computed − exact| ≤ 14u·P + O(u²)·P. The filter asks for |det| > 1e-14·P (90u·P, with room for
// the rounding of P itself), and refuses anything not finite or so small that products could lose bits to
// underflow.
inline int certified_power_side(double px, double py, double pw, double qx, double qy, double qw, double rx, double ry,
                                double rw, double tx, double ty, double tw) {
    const double ax = px - tx, ay = py - ty;
    const double bx = qx - tx, by = qy - ty;
    const double cx = rx - tx, cy = ry - ty;
    const double as = ax * ax + ay * ay, bs = bx * bx + by * by, cs = cx * cx + cy * cy;
    const double az = as - pw + tw, bz = bs - qw + tw, cz = cs - rw + tw;
    const double wt = std::abs(tw);
    const double am = as + std::abs(pw) + wt, bm = bs + std::abs(qw) + wt, cm = cs + std::abs(rw) + wt;
    // Expanded along the third column, as the 2×2 minors of the first two.
    const double mab = ax * by - ay * bx, mac = ax * cy - ay * cx, mbc = bx * cy - by * cx;
    const double det = az * mbc - bz * mac + cz * mab;
    const double pab = std::abs(ax * by) + std::abs(ay * bx);
    const double pac = std::abs(ax * cy) + std::abs(ay * cx);
    const double pbc = std::abs(bx * cy) + std::abs(by * cx);
    const double permanent = am * pbc + bm * pac + cm * pab;
    if (!(permanent > 1e-200 && permanent < 1e200)) return 0;  // also NaN
    const double bound = 1e-14 * permanent;
    if (det > bound) return 1;
    if (det < -bound) return -1;
    return 0;
}

// Epick, with the four-point power test filtered as above. Every other predicate and construction, and the
// power test's degenerate two- and three-point forms, are Epick's.
struct PowerFilteredKernel : CGAL::Exact_predicates_inexact_constructions_kernel {
    using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;

    struct Power_side_of_oriented_power_circle_2 {
        using result_type = CGAL::Oriented_side;
        Epick::Power_side_of_oriented_power_circle_2 exact;

        CGAL::Oriented_side operator()(const Epick::Weighted_point_2& p, const Epick::Weighted_point_2& q,
                                       const Epick::Weighted_point_2& r, const Epick::Weighted_point_2& t) const {
            const int sign = certified_power_side(p.x(), p.y(), p.weight(), q.x(), q.y(), q.weight(), r.x(), r.y(),
                                                  r.weight(), t.x(), t.y(), t.weight());
            if (sign > 0) return CGAL::ON_POSITIVE_SIDE;
            if (sign < 0) return CGAL::ON_NEGATIVE_SIDE;
            return exact(p, q, r, t);
        }
        CGAL::Oriented_side operator()(const Epick::Weighted_point_2& p, const Epick::Weighted_point_2& q,
                                       const Epick::Weighted_point_2& t) const {
            return exact(p, q, t);
        }
        CGAL::Oriented_side operator()(const Epick::Weighted_point_2& p, const Epick::Weighted_point_2& t) const {
            return exact(p, t);
        }
    };

    Power_side_of_oriented_power_circle_2 power_side_of_oriented_power_circle_2_object() const { return {}; }
};

}  // namespace otfluid::detail
