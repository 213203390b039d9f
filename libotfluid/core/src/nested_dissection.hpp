// Internal to the Newton linear solvers: a fill-reducing elimination order for a sparse symmetric matrix
// whose unknowns are points in the plane and whose pattern links near neighbours (the power diagram's),
// by geometric nested dissection. docs/design.md, "Newton linear solver".
#pragma once

#include <span>
#include <vector>

#include "otfluid/geometry.hpp"

namespace otfluid::detail {

// The order in which to eliminate the unknowns (order[k] = the k-th), given the pattern of the matrix in
// compressed columns (column c's rows: rows[columns[c] .. columns[c+1])) and each unknown's point. The
// points are split at the median of the longer side of their bounding box; the points of the first half
// with a neighbour in the second form the separator, eliminated after both halves, which are ordered the
// same way until a part is small. O((N + nnz) log N); deterministic.
std::vector<int> nested_dissection_order(std::span<const Vec2> points, std::span<const int> columns,
                                         std::span<const int> rows);

}  // namespace otfluid::detail
