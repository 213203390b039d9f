// Geometric nested dissection (nested_dissection.hpp).
#include "nested_dissection.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

namespace otfluid::detail {

namespace {

// Parts this small are eliminated as they come: their fill is small next to the separators'.
constexpr std::size_t leaf_size = 16;

struct Dissection {
    std::span<const Vec2> points;
    std::span<const int> columns;
    std::span<const int> rows;
    std::vector<int> side;   // per unknown: the id of the part it was last put in as a second half
    std::vector<int> order;  // filled from the back: separators last
    std::size_t back = 0;    // order[back - 1] is the next place to fill from the back
    int parts = 0;

    // Orders `part` (a range of unknowns, reordered in place) into order[back - |part| .. back).
    void dissect(std::span<int> part) {
        if (part.size() <= leaf_size) {
            back -= part.size();
            std::copy(part.begin(), part.end(), order.begin() + static_cast<std::ptrdiff_t>(back));
            return;
        }
        Vec2 low{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
        Vec2 high = -low;
        for (const int v : part) {
            const Vec2 p = points[static_cast<std::size_t>(v)];
            low = {std::min(low.x, p.x), std::min(low.y, p.y)};
            high = {std::max(high.x, p.x), std::max(high.y, p.y)};
        }
        const bool along_x = high.x - low.x >= high.y - low.y;
        const auto middle = part.begin() + static_cast<std::ptrdiff_t>(part.size() / 2);
        // Ties broken by index: the order does not depend on how nth_element permutes equal points.
        std::nth_element(part.begin(), middle, part.end(), [&](int a, int b) {
            const double pa = along_x ? points[static_cast<std::size_t>(a)].x : points[static_cast<std::size_t>(a)].y;
            const double pb = along_x ? points[static_cast<std::size_t>(b)].x : points[static_cast<std::size_t>(b)].y;
            return pa < pb || (pa == pb && a < b);
        });
        // The unknowns of one half linked to the other form a separator; of the two halves' such sets the
        // smaller, moved to the end of its half.
        const int first_id = ++parts;
        const int second_id = ++parts;
        for (auto it = part.begin(); it != middle; ++it) side[static_cast<std::size_t>(*it)] = first_id;
        for (auto it = middle; it != part.end(); ++it) side[static_cast<std::size_t>(*it)] = second_id;
        const auto touches = [&](int v, int other) {
            for (int k = columns[static_cast<std::size_t>(v)]; k < columns[static_cast<std::size_t>(v) + 1]; ++k)
                if (side[static_cast<std::size_t>(rows[static_cast<std::size_t>(k)])] == other) return true;
            return false;
        };
        const auto count_touching = [&](auto begin, auto end, int other) {
            return std::count_if(begin, end, [&](int v) { return touches(v, other); });
        };
        const bool cut_first = count_touching(part.begin(), middle, second_id) <= count_touching(middle, part.end(), first_id);
        const auto half_begin = cut_first ? part.begin() : middle;
        const auto half_end = cut_first ? middle : part.end();
        const int other = cut_first ? second_id : first_id;
        const auto separator = std::stable_partition(half_begin, half_end, [&](int v) { return !touches(v, other); });
        // Separator last, then the two halves without it (filling from the back).
        back -= static_cast<std::size_t>(half_end - separator);
        std::copy(separator, half_end, order.begin() + static_cast<std::ptrdiff_t>(back));
        if (cut_first) {
            dissect(std::span<int>(middle, part.end()));
            dissect(std::span<int>(part.begin(), separator));
        } else {
            dissect(std::span<int>(middle, separator));
            dissect(std::span<int>(part.begin(), middle));
        }
    }
};

}  // namespace

std::vector<int> nested_dissection_order(std::span<const Vec2> points, std::span<const int> columns,
                                         std::span<const int> rows) {
    const std::size_t n = points.size();
    Dissection d{points, columns, rows, std::vector<int>(n, 0), std::vector<int>(n, 0), n, 0};
    std::vector<int> all(n);
    std::iota(all.begin(), all.end(), 0);
    d.dissect(all);
    return std::move(d.order);
}

}  // namespace otfluid::detail
