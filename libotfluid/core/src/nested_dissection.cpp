// Geometric nested dissection (nested_dissection.hpp).
#include "nested_dissection.hpp"

#include <algorithm>
#include <cstdint>
#include <utility>
#include <limits>
#include <numeric>

namespace otfluid::detail {

namespace {

// Parts this small are eliminated as they come: their fill is small next to the separators'.
constexpr std::size_t leaf_size = 8;

class Dissection {
public:
    Dissection(std::span<const Vec2> points, std::span<const int> columns, std::span<const int> rows)
        : points_(points), columns_(columns), rows_(rows), side_(points.size(), 0), match_(points.size(), -1),
          seen_(points.size(), 0), order_(points.size(), 0), back_(points.size()) {}

    std::vector<int> order() {
        std::vector<int> all(points_.size());
        std::iota(all.begin(), all.end(), 0);
        dissect(all);
        return std::move(order_);
    }

private:
    // Orders `part` (reordered in place) into order_[back_ − |part| .. back_): separator last.
    void dissect(std::span<int> part) {
        if (part.size() <= leaf_size) {
            place(part);
            return;
        }
        Vec2 low{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
        Vec2 high = -low;
        for (const int v : part) {
            const Vec2 p = point(v);
            low = {std::min(low.x, p.x), std::min(low.y, p.y)};
            high = {std::max(high.x, p.x), std::max(high.y, p.y)};
        }
        const bool along_x = high.x - low.x >= high.y - low.y;
        const auto middle = part.begin() + static_cast<std::ptrdiff_t>(part.size() / 2);
        // Ties broken by index: the order does not depend on how nth_element permutes equal points.
        std::nth_element(part.begin(), middle, part.end(), [&](int a, int b) {
            const double pa = along_x ? point(a).x : point(a).y;
            const double pb = along_x ? point(b).x : point(b).y;
            return pa < pb || (pa == pb && a < b);
        });
        const int first = ++parts_;
        const int second = ++parts_;
        for (auto it = part.begin(); it != middle; ++it) side_[static_cast<std::size_t>(*it)] = first;
        for (auto it = middle; it != part.end(); ++it) side_[static_cast<std::size_t>(*it)] = second;
        // The separator: a smallest set of unknowns covering every link between the halves, by König's
        // theorem the ones a maximum matching of the links leaves (first half: not reachable from an
        // unmatched first-half unknown by alternating paths; second half: reachable).
        boundary_.clear();
        for (auto it = part.begin(); it != middle; ++it)
            if (links_to(*it, second)) boundary_.push_back(*it);
        for (const int v : boundary_)
            if (match_[static_cast<std::size_t>(v)] < 0) augment_from(v, second);
        const int reached = ++parts_;
        for (const int v : boundary_)
            if (match_[static_cast<std::size_t>(v)] < 0) mark_alternating(v, second, reached);
        const int separator_id = ++parts_;
        for (const int v : boundary_) {
            if (seen_[static_cast<std::size_t>(v)] != reached) side_[static_cast<std::size_t>(v)] = separator_id;
            for (int k = begin(v); k < end(v); ++k) {
                const int u = row(k);
                if (side_[static_cast<std::size_t>(u)] == second && seen_[static_cast<std::size_t>(u)] == reached)
                    side_[static_cast<std::size_t>(u)] = separator_id;
            }
        }
        for (const int v : part) match_[static_cast<std::size_t>(v)] = -1;
        // Separator last, then the second half, then the first (filling from the back).
        const auto in_separator = [&](int v) { return side_[static_cast<std::size_t>(v)] == separator_id; };
        const auto first_end = std::stable_partition(part.begin(), middle, [&](int v) { return !in_separator(v); });
        const auto second_end = std::stable_partition(middle, part.end(), [&](int v) { return !in_separator(v); });
        separator_.assign(first_end, middle);
        separator_.insert(separator_.end(), second_end, part.end());
        place(separator_);
        // The second half's remainder moved next to the first's, then each ordered the same way.
        const std::size_t second_size = static_cast<std::size_t>(second_end - middle);
        std::rotate(first_end, middle, second_end);
        dissect(std::span<int>(first_end, second_size));
        dissect(std::span<int>(part.begin(), first_end));
    }

    void place(std::span<const int> unknowns) {
        back_ -= unknowns.size();
        std::copy(unknowns.begin(), unknowns.end(), order_.begin() + static_cast<std::ptrdiff_t>(back_));
    }
    bool links_to(int v, int half) const {
        for (int k = begin(v); k < end(v); ++k)
            if (side_[static_cast<std::size_t>(row(k))] == half) return true;
        return false;
    }
    // Kuhn's augmenting path from first-half unknown v to the second half (iterative depth-first search).
    void augment_from(int v, int second) {
        const int stamp = ++parts_;
        stack_.clear();
        stack_.push_back({v, begin(v)});
        seen_[static_cast<std::size_t>(v)] = stamp;
        while (!stack_.empty()) {
            Frame& top = stack_.back();
            if (top.next == end(top.v)) {
                stack_.pop_back();
                continue;
            }
            const int u = row(top.next++);
            if (side_[static_cast<std::size_t>(u)] != second || seen_[static_cast<std::size_t>(u)] == stamp) continue;
            seen_[static_cast<std::size_t>(u)] = stamp;
            const int partner = match_[static_cast<std::size_t>(u)];
            if (partner < 0) {
                // Flip the path: each first-half unknown on the stack takes the second-half one it tried.
                int taken = u;
                for (auto frame = stack_.rbegin(); frame != stack_.rend(); ++frame) {
                    const int previous = match_[static_cast<std::size_t>(frame->v)];
                    match_[static_cast<std::size_t>(frame->v)] = taken;
                    match_[static_cast<std::size_t>(taken)] = frame->v;
                    taken = previous;
                    if (taken < 0) break;
                }
                return;
            }
            if (seen_[static_cast<std::size_t>(partner)] != stamp) {
                seen_[static_cast<std::size_t>(partner)] = stamp;
                stack_.push_back({partner, begin(partner)});
            }
        }
    }
    // Marks with `stamp` every unknown reachable from v by alternating paths (links first half → second
    // half, matches back).
    void mark_alternating(int v, int second, int stamp) {
        todo_.clear();
        todo_.push_back(v);
        seen_[static_cast<std::size_t>(v)] = stamp;
        while (!todo_.empty()) {
            const int a = todo_.back();
            todo_.pop_back();
            for (int k = begin(a); k < end(a); ++k) {
                const int u = row(k);
                if (side_[static_cast<std::size_t>(u)] != second || seen_[static_cast<std::size_t>(u)] == stamp) continue;
                seen_[static_cast<std::size_t>(u)] = stamp;
                const int partner = match_[static_cast<std::size_t>(u)];
                if (partner >= 0 && seen_[static_cast<std::size_t>(partner)] != stamp) {
                    seen_[static_cast<std::size_t>(partner)] = stamp;
                    todo_.push_back(partner);
                }
            }
        }
    }

    Vec2 point(int v) const { return points_[static_cast<std::size_t>(v)]; }
    int begin(int v) const { return columns_[static_cast<std::size_t>(v)]; }
    int end(int v) const { return columns_[static_cast<std::size_t>(v) + 1]; }
    int row(int k) const { return rows_[static_cast<std::size_t>(k)]; }

    struct Frame {
        int v;
        int next;
    };
    std::span<const Vec2> points_;
    std::span<const int> columns_;
    std::span<const int> rows_;
    std::vector<int> side_;   // per unknown: the id of the half (or separator) it was last put in
    std::vector<int> match_;  // the matching of the current split's links
    std::vector<int> seen_;   // per unknown: the stamp of the last search that reached it
    std::vector<int> order_;  // filled from the back
    std::size_t back_;
    int parts_ = 0;
    std::vector<int> boundary_, separator_, todo_;
    std::vector<Frame> stack_;
};

}  // namespace

std::vector<int> nested_dissection_order(std::span<const Vec2> points, std::span<const int> columns,
                                         std::span<const int> rows) {
    // The dissection itself works on the unknowns renumbered along a Z-order curve: the parts it splits
    // are then near each other in memory (in the input's order it waited on cache misses, 2 s at 10⁶).
    const std::size_t n = points.size();
    Vec2 low{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    Vec2 high = -low;
    for (const Vec2 p : points) {
        low = {std::min(low.x, p.x), std::min(low.y, p.y)};
        high = {std::max(high.x, p.x), std::max(high.y, p.y)};
    }
    const auto cell = [](double t) {  // [0, 1] → 16 bits, spread to the even bits of 32
        std::uint32_t c = static_cast<std::uint32_t>(std::clamp(t, 0.0, 1.0) * 65535.0);
        c = (c | (c << 8)) & 0x00FF00FFu;
        c = (c | (c << 4)) & 0x0F0F0F0Fu;
        c = (c | (c << 2)) & 0x33333333u;
        c = (c | (c << 1)) & 0x55555555u;
        return c;
    };
    const double sx = high.x > low.x ? 1.0 / (high.x - low.x) : 0.0;
    const double sy = high.y > low.y ? 1.0 / (high.y - low.y) : 0.0;
    std::vector<std::pair<std::uint32_t, int>> keys(n);
    for (std::size_t i = 0; i < n; ++i)
        keys[i] = {cell((points[i].x - low.x) * sx) | (cell((points[i].y - low.y) * sy) << 1), static_cast<int>(i)};
    std::sort(keys.begin(), keys.end());
    std::vector<int> renumbered(n);
    std::vector<Vec2> sorted_points(n);
    for (std::size_t k = 0; k < n; ++k) {
        renumbered[static_cast<std::size_t>(keys[k].second)] = static_cast<int>(k);
        sorted_points[k] = points[static_cast<std::size_t>(keys[k].second)];
    }
    std::vector<int> sorted_columns(n + 1, 0);
    std::vector<int> sorted_rows(rows.size());
    for (std::size_t k = 0; k < n; ++k) {
        const int old = keys[k].second;
        const int count = columns[static_cast<std::size_t>(old) + 1] - columns[static_cast<std::size_t>(old)];
        sorted_columns[k + 1] = sorted_columns[k] + count;
        for (int m = 0; m < count; ++m)
            sorted_rows[static_cast<std::size_t>(sorted_columns[k] + m)] =
                renumbered[static_cast<std::size_t>(rows[static_cast<std::size_t>(columns[static_cast<std::size_t>(old)] + m)])];
    }
    std::vector<int> order = Dissection(sorted_points, sorted_columns, sorted_rows).order();
    for (int& v : order) v = keys[static_cast<std::size_t>(v)].second;
    return order;
}

}  // namespace otfluid::detail
