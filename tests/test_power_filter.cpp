// The CGAL backend's filtered power test (libotfluid/core/src/cgal_power_traits.hpp) against CGAL's own
// exact one: a sign it certifies is never wrong, it certifies nearly every generic case, it defers on the
// degenerate ones, and a regular triangulation built with it is the one Epick builds, face for face.
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <array>
#include <catch2/catch.hpp>
#include <set>
#include <vector>

#include "cgal_power_traits.hpp"
#include "support.hpp"

namespace {

using otfluid::detail::certified_power_side;
using otfluid::detail::PowerFilteredKernel;
using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using WeightedPoint = Epick::Weighted_point_2;

int exact_side(const std::array<WeightedPoint, 4>& p) {
    return static_cast<int>(Epick().power_side_of_oriented_power_circle_2_object()(p[0], p[1], p[2], p[3]));
}

int certified(const std::array<WeightedPoint, 4>& p) {
    return certified_power_side(p[0].x(), p[0].y(), p[0].weight(), p[1].x(), p[1].y(), p[1].weight(), p[2].x(), p[2].y(),
                                p[2].weight(), p[3].x(), p[3].y(), p[3].weight());
}

// The faces of a regular triangulation as sorted triples of vertex infos (site indices).
template <class Kernel>
std::set<std::array<int, 3>> regular_faces(const std::vector<WeightedPoint>& points) {
    using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel, CGAL::Regular_triangulation_vertex_base_2<Kernel>>;
    using Fb = CGAL::Regular_triangulation_face_base_2<Kernel>;
    using Triangulation = CGAL::Regular_triangulation_2<Kernel, CGAL::Triangulation_data_structure_2<Vb, Fb>>;
    Triangulation triangulation;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const auto v = triangulation.insert(points[i]);
        if (v != typename Triangulation::Vertex_handle()) v->info() = static_cast<int>(i);
    }
    std::set<std::array<int, 3>> faces;
    for (auto f = triangulation.finite_faces_begin(); f != triangulation.finite_faces_end(); ++f) {
        std::array<int, 3> v{f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
        std::sort(v.begin(), v.end());
        faces.insert(v);
    }
    return faces;
}

}  // namespace

TEST_CASE("power filter: a certified sign is the exact one, and generic cases are certified", "[power_filter]") {
    otfluid::test::Random random(7);
    int certified_count = 0;
    const int trials = 20000;
    for (int t = 0; t < trials; ++t) {
        // Scales from 1e-6 to 1e6, weights of the squared scale, both signs.
        const double scale = std::pow(10.0, random.uniform(-6.0, 6.0));
        std::array<WeightedPoint, 4> p;
        for (auto& q : p)
            q = WeightedPoint(Epick::Point_2(scale * random.uniform(-1, 1), scale * random.uniform(-1, 1)),
                              scale * scale * random.uniform(-0.5, 0.5));
        const int sign = certified(p);
        if (sign != 0) {
            ++certified_count;
            REQUIRE(sign == exact_side(p));
        }
    }
    // The filter is only worth having if it decides almost everything that is not degenerate.
    CHECK(certified_count > trials * 99 / 100);
}

TEST_CASE("power filter: degenerate and nearly degenerate quadruples defer or agree", "[power_filter]") {
    otfluid::test::Random random(11);
    int deferred = 0;
    for (int t = 0; t < 5000; ++t) {
        // Four points of a unit-spacing lattice cell with equal weights: cocircular, power test exactly 0;
        // then one coordinate or weight moved by a few ulps, where the sign is decided by the last bits.
        const double x0 = std::floor(random.uniform(-1000, 1000)), y0 = std::floor(random.uniform(-1000, 1000));
        const double w = random.uniform(-1, 1);
        std::array<WeightedPoint, 4> p{WeightedPoint(Epick::Point_2(x0, y0), w), WeightedPoint(Epick::Point_2(x0 + 1, y0), w),
                                       WeightedPoint(Epick::Point_2(x0 + 1, y0 + 1), w),
                                       WeightedPoint(Epick::Point_2(x0, y0 + 1), w)};
        const int ulps = static_cast<int>(random.uniform(0, 4));
        double x = p[3].x(), weight = p[3].weight();
        for (int k = 0; k < ulps; ++k) {
            if (t % 2 == 0) x = std::nextafter(x, 1e9);
            else weight = std::nextafter(weight, 1e9);
        }
        p[3] = WeightedPoint(Epick::Point_2(x, p[3].y()), weight);
        const int sign = certified(p);
        if (sign == 0) ++deferred;
        else REQUIRE(sign == exact_side(p));
        // The kernel's functor always gives the exact answer, deferred or not.
        REQUIRE(static_cast<int>(PowerFilteredKernel().power_side_of_oriented_power_circle_2_object()(p[0], p[1], p[2], p[3])) ==
                exact_side(p));
    }
    CHECK(deferred > 0);  // the exactly cocircular ones at least cannot be certified
    // Not finite, or so small that products underflow: deferred.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK(certified_power_side(nan, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0) == 0);
    CHECK(certified_power_side(0, 0, 0, 1e-90, 0, 0, 0, 1e-90, 0, 1e-91, 1e-91, 0) == 0);
}

TEST_CASE("power filter: regular triangulations are Epick's, face for face", "[power_filter]") {
    otfluid::test::Random random(3);
    for (const bool lattice : {false, true}) {
        std::vector<WeightedPoint> points;
        for (int k = 0; k < 2000; ++k) {
            // On a lattice with a few distinct weights most quadruples are cocircular: the exact path decides.
            const double x = lattice ? static_cast<double>(k % 40) : random.uniform(0, 1);
            const double y = lattice ? static_cast<double>(k / 40) : random.uniform(0, 1);
            const double w = lattice ? 0.1 * static_cast<double>(k % 3 == 0) : 1e-4 * random.uniform(-1, 1);
            points.emplace_back(Epick::Point_2(x, y), w);
        }
        const auto expected = regular_faces<Epick>(points);
        CHECK(expected.size() > 1000);
        CHECK(regular_faces<PowerFilteredKernel>(points) == expected);
    }
}
