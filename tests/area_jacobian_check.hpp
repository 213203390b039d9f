// The area derivatives against central differences of the cell areas, in the weights (area_jacobian) and
// in the sites (area_change_of_moves): the checks that the plain and the obstacle tests (test_ot_solver.cpp,
// test_obstacles.cpp) both make, so that both hold them to the same rule.
#pragma once

#include <cmath>
#include <cstddef>
#include <map>
#include <span>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/ot_solver.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid::test {

// area_jacobian(diagram) entry by entry against (|C_i(w + h e_j)| − |C_i(w − h e_j)|) / 2h for the columns
// j = 0, stride, 2 stride, …, within 1e-5 (1 + |entry|); h = 1e-7 / n. `d` is how `diagram` was built.
inline void check_area_jacobian_by_differences(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                               std::span<const double> weights, bool air, const DiagramDef& d,
                                               std::size_t stride = 1) {
    const std::size_t n = sites.size();
    std::map<std::pair<int, int>, double> jacobian;
    for (const JacobianEntry& e : area_jacobian(diagram, sites, weights, air)) jacobian[{e.row, e.col}] += e.value;
    const double h = 1e-7 / static_cast<double>(n);
    for (std::size_t j = 0; j < n; j += stride) {
        std::vector<double> up(weights.begin(), weights.end());
        std::vector<double> down = up;
        up[j] += h;
        down[j] -= h;
        const PowerDiagram du = compute_power_diagram(sites, up, d);
        const PowerDiagram dd = compute_power_diagram(sites, down, d);
        for (std::size_t i = 0; i < n; ++i) {
            const double fd = (du.cells[i].area - dd.cells[i].area) / (2.0 * h);
            const auto it = jacobian.find({static_cast<int>(i), static_cast<int>(j)});
            const double analytic = it == jacobian.end() ? 0.0 : it->second;
            INFO("row " << i << ", column " << j);
            CHECK_THAT(fd, Catch::Matchers::WithinAbs(analytic, 1e-5 * (1.0 + std::abs(analytic))));
        }
    }
}

// area_change_of_moves(diagram, sites, moves) cell by cell against (|C_i(y + h m)| − |C_i(y − h m)|) / 2h,
// within 1e-6 (1 + |change|); h = 1e-7. Returns the analytic changes (for checks on their sum).
inline std::vector<double> check_area_change_by_differences(const PowerDiagram& diagram, std::span<const Vec2> sites,
                                                            std::span<const double> weights, const DiagramDef& d,
                                                            std::span<const Vec2> moves) {
    const std::size_t n = sites.size();
    const std::vector<double> analytic = area_change_of_moves(diagram, sites, moves);
    const double h = 1e-7;
    std::vector<Vec2> up(sites.begin(), sites.end());
    std::vector<Vec2> down = up;
    for (std::size_t i = 0; i < n; ++i) {
        up[i] += h * moves[i];
        down[i] -= h * moves[i];
    }
    const PowerDiagram du = compute_power_diagram(up, weights, d);
    const PowerDiagram dd = compute_power_diagram(down, weights, d);
    for (std::size_t i = 0; i < n; ++i) {
        INFO("cell " << i);
        CHECK_THAT((du.cells[i].area - dd.cells[i].area) / (2.0 * h),
                   Catch::Matchers::WithinAbs(analytic[i], 1e-6 * (1.0 + std::abs(analytic[i]))));
    }
    return analytic;
}

}  // namespace otfluid::test
