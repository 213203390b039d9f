// Backend 1, the default: CGAL's Regular_triangulation_2 with exact predicates. The only translation
// unit that includes CGAL (and where its GPL licence enters otfluid).
//
// The sites are sorted spatially once (CGAL's spatial_sort, the order its own range insertion uses) and
// inserted in that order with hints, each diagram into a fresh triangulation. One pass over its edges, in
// memory order, lists each vertex's neighbours; everything after that works on arrays in insertion order,
// where neighbouring cells are near each other in memory (walking the triangulation around each vertex
// instead made the cells cost more than the insertion, in cache misses). Each cell is then built from its
// neighbours (docs/design.md, "Power diagrams"):
//   - an interior vertex whose faces' weighted circumcentres all lie near the box: its cell is the polygon
//     of those circumcentres, counter-clockwise around it (each edge the dual of a triangulation edge,
//     labelled with that neighbour), clipped by the box only when it reaches out of it;
//   - otherwise (a vertex of the convex hull, whose cell is unbounded; a flat face whose circumcentre is far
//     away and imprecise; dimension < 2): the box clipped by the power bisector of each neighbour in
//     ascending order, exactly the clipping code of the baseline backend.
// Either way the cell then goes through the same finishing step (disk, moments) as the baseline's, so the
// two backends agree to rounding. A circumcentre is computed by each of its three cells from the same
// three sites in the same order, every cell from its own vertex alone and starting at a fixed edge: the
// diagram is bitwise the same whatever the thread count.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Spatial_sort_traits_adapter_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/constructions/kernel_ftC2.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <array>
#include <limits>
#include <numeric>
#include <utility>

#include "cell_clipping.hpp"
#include "cgal_power_traits.hpp"
#include "power_diagram_builder.hpp"

namespace otfluid::detail {
namespace {

using Kernel = PowerFilteredKernel;  // Epick, its power test filtered (cgal_power_traits.hpp)
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel, CGAL::Regular_triangulation_vertex_base_2<Kernel>>;
using FaceBase = CGAL::Regular_triangulation_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using RegularTriangulation = CGAL::Regular_triangulation_2<Kernel, Tds>;
using WeightedPoint = Kernel::Weighted_point_2;
using VertexHandle = RegularTriangulation::Vertex_handle;
using FaceHandle = RegularTriangulation::Face_handle;

// No shared edge with this neighbour (yet): the cell's boundary does not run along its bisector.
constexpr double no_shared_edge = -1.0;
// In place of a rank: the infinite vertex.
constexpr int infinite_vertex = -1;

// The triangulation edge from a site to neighbour `j` (its site index; `rank_j` its place in the insertion
// order) and the third vertex of the face on the edge's left: the next neighbour counter-clockwise.
struct Link {
    int j = 0;
    int rank_j = 0;
    int next_rank = infinite_vertex;
};

// Whether every point lies on one line, by CGAL's exact orientation test. Then the triangulation has
// dimension 1, where CGAL's point location ignores the hint and scans every edge (march_locate_1D) unless
// the new point lies beyond the ends: inserted in their order along the line, each site is found at an end
// at once, instead of one O(N) scan per site (64 000 collinear sites cost 11.3 s a diagram, issue 20). The
// regular triangulation of points on a line, hence every cell, does not depend on the insertion order.
bool all_collinear(const std::vector<std::pair<Kernel::Point_2, std::size_t>>& points) {
    const auto distinct = std::find_if(points.begin(), points.end(), [&](const auto& p) { return p.first != points.front().first; });
    if (distinct == points.end()) return true;
    const Kernel::Point_2& a = points.front().first;
    const Kernel::Point_2& b = distinct->first;
    return std::all_of(distinct + 1, points.end(), [&](const auto& p) { return CGAL::collinear(a, b, p.first); });
}

}  // namespace

struct CgalDiagramBuilder::Impl {
    std::span<const Vec2> sites;
    DiagramDef def;
    Box near_box;                        // the box grown by its own size on every side
    std::vector<Kernel::Point_2> points; // in insertion order
    std::vector<std::size_t> order;      // the site at each place of the spatial order of insertion
    std::vector<int> rank;               // the place of each site in `order`
    // Per place in `order`, for the current weights: site, weight, whether it has a vertex (not hidden and
    // not a dropped duplicate), and its links[row_start[r] .. row_start[r+1]), ascending in j.
    std::vector<Vec2> ranked_site;
    std::vector<double> ranked_weight;
    std::vector<char> visible;
    std::vector<int> row_start;
    std::vector<Link> links;
    std::vector<double> shared_length;   // aligned with links; no_shared_edge when not an edge
    std::vector<Vec2> shared_midpoint;   // aligned with links: the shared edge's midpoint (DiagramDef::edge_midpoints)
    std::vector<std::array<int, 3>> faces;  // vertex ranks counter-clockwise, infinite_vertex for the infinite one
    std::vector<int> fill;

    void reset(std::span<const Vec2> s, const DiagramDef& d);
    void build(std::span<const double> weights, PowerDiagram& out);
    void list_links(const RegularTriangulation& triangulation);
    Vec2 circumcentre(int a, int b, int c) const;
    bool dual_polygon(int r, LabelledPolygon& polygon) const;
    void cell_of(int r, Cell& cell, Vec2* obstacle_terms, LabelledPolygon& polygon, LabelledPolygon& scratch);
};

void CgalDiagramBuilder::Impl::reset(std::span<const Vec2> s, const DiagramDef& d) {
    sites = s;
    def = d;
    const Vec2 grow{def.box.width(), def.box.height()};
    near_box = Box{def.box.min - grow, def.box.max + grow};
    const std::size_t n = sites.size();
    // The order CGAL's range insertion with info uses (Regular_triangulation_2::insert_with_info sorts the
    // indices with the same comparisons): the triangulations are those of the one-shot range insertion,
    // vertex for vertex. Sorting the points with their indices avoids its indirection.
    std::vector<std::pair<Kernel::Point_2, std::size_t>> sorted(n);
    for (std::size_t i = 0; i < n; ++i) sorted[i] = {Kernel::Point_2(sites[i].x, sites[i].y), i};
    using PointOf = CGAL::First_of_pair_property_map<std::pair<Kernel::Point_2, std::size_t>>;
    if (all_collinear(sorted))
        std::sort(sorted.begin(), sorted.end());   // along the line (x, then y), ties by site index
    else
        CGAL::spatial_sort(sorted.begin(), sorted.end(), CGAL::Spatial_sort_traits_adapter_2<Kernel, PointOf>());
    points.resize(n);
    order.resize(n);
    rank.resize(n);
    ranked_site.resize(n);
    for (std::size_t r = 0; r < n; ++r) {
        points[r] = sorted[r].first;
        order[r] = sorted[r].second;
        rank[order[r]] = static_cast<int>(r);
        ranked_site[r] = sites[order[r]];
    }
}

// Every triangulation edge between two sites as a link of each, in rows by rank (vertex infos are ranks),
// from the faces in memory order: a face (a, b, c) counter-clockwise lies left of a → b, b → c and c → a,
// so it gives those three links their next neighbours c, a and b; the infinite faces give the hull edges
// theirs (infinite). In dimension 1 from the edges, with none.
void CgalDiagramBuilder::Impl::list_links(const RegularTriangulation& triangulation) {
    const std::size_t n = sites.size();
    const auto rank_of = [&](VertexHandle v) { return triangulation.is_infinite(v) ? infinite_vertex : v->info(); };
    const auto finite = [](int a, int b) { return a != infinite_vertex && b != infinite_vertex; };
    // The one walk through the triangulation: each face's three vertices, each link counted in its row.
    row_start.assign(n + 1, 0);
    faces.clear();
    if (triangulation.dimension() == 2) {
        for (auto f = triangulation.all_faces_begin(); f != triangulation.all_faces_end(); ++f) {
            const std::array<int, 3> v{rank_of(f->vertex(0)), rank_of(f->vertex(1)), rank_of(f->vertex(2))};
            for (int k = 0; k < 3; ++k)
                if (finite(v[k], v[(k + 1) % 3])) ++row_start[static_cast<std::size_t>(v[k]) + 1];
            faces.push_back(v);
        }
    } else if (triangulation.dimension() == 1) {
        // An edge as a face with an infinite third vertex: its two links have no next neighbour.
        for (auto e = triangulation.finite_edges_begin(); e != triangulation.finite_edges_end(); ++e) {
            const int a = e->first->vertex(RegularTriangulation::cw(e->second))->info();
            const int b = e->first->vertex(RegularTriangulation::ccw(e->second))->info();
            faces.push_back({a, b, infinite_vertex});
            faces.push_back({b, a, infinite_vertex});
            ++row_start[static_cast<std::size_t>(a) + 1];
            ++row_start[static_cast<std::size_t>(b) + 1];
        }
    }
    for (std::size_t r = 0; r < n; ++r) row_start[r + 1] += row_start[r];
    links.resize(static_cast<std::size_t>(row_start.back()));
    fill.assign(row_start.begin(), row_start.end() - 1);
    for (std::size_t k = 0; k < faces.size(); ++k) {
        const std::array<int, 3>& v = faces[k];
        for (int m = 0; m < 3; ++m) {
            const int a = v[m];
            const int b = v[(m + 1) % 3];
            if (!finite(a, b)) continue;
            links[static_cast<std::size_t>(fill[static_cast<std::size_t>(a)]++)] = {
                static_cast<int>(order[static_cast<std::size_t>(b)]), b, v[(m + 2) % 3]};
        }
    }
}

// The weighted circumcentre of the face with vertices (a, b, c) counter-clockwise (ranks), computed from
// its vertex of smallest rank: the same bits in each of the three cells around it.
Vec2 CgalDiagramBuilder::Impl::circumcentre(int a, int b, int c) const {
    std::array<int, 3> v{a, b, c};
    std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
    const Vec2 p = ranked_site[static_cast<std::size_t>(v[0])];
    const Vec2 q = ranked_site[static_cast<std::size_t>(v[1])];
    const Vec2 s = ranked_site[static_cast<std::size_t>(v[2])];
    Vec2 centre;
    CGAL::weighted_circumcenterC2(p.x, p.y, ranked_weight[static_cast<std::size_t>(v[0])], q.x, q.y,
                                  ranked_weight[static_cast<std::size_t>(v[1])], s.x, s.y,
                                  ranked_weight[static_cast<std::size_t>(v[2])], centre.x, centre.y);
    return centre;
}

// The cell of the site at rank r before the box, as the polygon of the circumcentres around it starting
// at the edge of its smallest neighbour; false when a face around it is infinite or its circumcentre is
// not near the box.
bool CgalDiagramBuilder::Impl::dual_polygon(int r, LabelledPolygon& polygon) const {
    polygon.clear();
    const int begin = row_start[static_cast<std::size_t>(r)];
    const int end = row_start[static_cast<std::size_t>(r) + 1];
    const int degree = end - begin;
    if (degree < 3) return false;
    // The neighbours counter-clockwise from the smallest, as rows: chain[m] = b_m.
    thread_local std::vector<int> chain;
    chain.clear();
    int k = begin;
    for (int m = 0; m < degree; ++m) {
        chain.push_back(k);
        const int next = links[static_cast<std::size_t>(k)].next_rank;
        if (next == infinite_vertex) return false;
        k = begin;
        while (k < end && links[static_cast<std::size_t>(k)].rank_j != next) ++k;
        if (k == end) return false;
    }
    if (k != begin) return false;
    // Vertex m is the circumcentre of the face (r, b_{m-1}, b_m); edge m runs along b_m's bisector.
    int previous = links[static_cast<std::size_t>(chain.back())].rank_j;
    for (const int row : chain) {
        const Link& link = links[static_cast<std::size_t>(row)];
        const Vec2 c = circumcentre(r, previous, link.rank_j);
        if (!near_box.contains(c)) return false;  // also false for NaN
        polygon.vertices.push_back(c);
        polygon.labels.push_back(link.j);
        previous = link.rank_j;
    }
    return true;
}

// The cell of the site at rank r into `cell`, its shared-edge lengths into row r of shared_length.
void CgalDiagramBuilder::Impl::cell_of(int r, Cell& cell, Vec2* obstacle_terms, LabelledPolygon& polygon,
                                       LabelledPolygon& scratch) {
    const std::size_t row = static_cast<std::size_t>(r);
    const Vec2 site = ranked_site[row];
    const double weight = ranked_weight[row];
    if (!visible[row]) {
        polygon.clear();
    } else if (dual_polygon(r, polygon)) {
        if (!std::all_of(polygon.vertices.begin(), polygon.vertices.end(), [&](Vec2 p) { return def.box.contains(p); }))
            clip_to_box(polygon, scratch, def.box);
    } else {
        // Ascending neighbour order: the same clipping sequence as the baseline backend.
        reset_to_box(polygon, def.box);
        for (int k = row_start[row]; k < row_start[row + 1] && !polygon.empty(); ++k) {
            const Link& link = links[static_cast<std::size_t>(k)];
            clip_by_bisector(polygon, scratch, site, weight, ranked_site[static_cast<std::size_t>(link.rank_j)],
                             ranked_weight[static_cast<std::size_t>(link.rank_j)], link.j);
        }
    }
    const auto shared = [&](int j, double length, Vec2 midpoint) {
        // j is a neighbour: the clipping and the dual only meet neighbours.
        int k = row_start[row];
        while (links[static_cast<std::size_t>(k)].j != j) ++k;
        double& slot = shared_length[static_cast<std::size_t>(k)];
        if (slot == no_shared_edge) {
            slot = length;
            if (def.edge_midpoints) shared_midpoint[static_cast<std::size_t>(k)] = midpoint;
        } else if (def.edge_midpoints) {
            merge_shared_piece(slot, shared_midpoint[static_cast<std::size_t>(k)], length, midpoint);
        } else {
            slot += length;
        }
    };
    finish_cell(polygon, site, weight, def.air_weight, def.keep_boundaries, cell, shared, def.obstacles, obstacle_terms);
}

void CgalDiagramBuilder::Impl::build(std::span<const double> weights, PowerDiagram& out) {
    const int n = static_cast<int>(sites.size());
    ranked_weight.resize(sites.size());
    for (std::size_t r = 0; r < sites.size(); ++r) ranked_weight[r] = weights[order[r]];
    RegularTriangulation triangulation;
    {
        // As Regular_triangulation_2::insert_with_info does it, in the order sorted once.
        FaceHandle hint;
        for (std::size_t r = 0; r < order.size(); ++r) {
            const VertexHandle v = triangulation.insert(WeightedPoint(points[r], ranked_weight[r]), hint);
            if (v != VertexHandle()) {
                v->info() = static_cast<int>(r);
                hint = v->face();
            }
        }
    }
    // Sites with no vertex (hidden, or an exact duplicate CGAL dropped) keep an empty cell.
    visible.assign(sites.size(), 0);
    for (auto v = triangulation.finite_vertices_begin(); v != triangulation.finite_vertices_end(); ++v)
        visible[static_cast<std::size_t>(v->info())] = 1;
    list_links(triangulation);
    shared_length.assign(links.size(), no_shared_edge);
    if (def.edge_midpoints) shared_midpoint.resize(links.size());
    else shared_midpoint = {};
    out.box_area = domain_area(def.box, def.obstacles);
    out.cells.resize(sites.size());
    const std::size_t obstacle_count = def.obstacles.size();
    out.obstacle_terms.resize(sites.size() * obstacle_count);

#pragma omp parallel if (n >= parallel_min_cells)
    {
        LabelledPolygon polygon, scratch;
#pragma omp for schedule(static)
        for (int r = 0; r < n; ++r) {
            const std::size_t row = static_cast<std::size_t>(r);
            std::sort(links.begin() + row_start[row], links.begin() + row_start[row + 1],
                      [](const Link& a, const Link& b) { return a.j < b.j; });
            const std::size_t i = order[row];
            // The cells are written in site order, far apart in memory: ask for them ahead.
            if (row + 8 < order.size()) {
                const char* ahead = reinterpret_cast<const char*>(&out.cells[order[row + 8]]);
                __builtin_prefetch(ahead, 1);
                __builtin_prefetch(ahead + sizeof(Cell) - 1, 1);
            }
            cell_of(r, out.cells[i], obstacle_count > 0 ? &out.obstacle_terms[i * obstacle_count] : nullptr, polygon, scratch);
        }
    }

    // Each pair once, from the cell of its smaller site: sorted by (i, j). Serial: a second parallel loop
    // and its barriers cost more than they saved when another process held the second core.
    out.edges.clear();
    out.edge_midpoints.clear();
    for (int i = 0; i < n; ++i) {
        const std::size_t row = static_cast<std::size_t>(rank[static_cast<std::size_t>(i)]);
        for (int k = row_start[row]; k < row_start[row + 1]; ++k) {
            const Link& link = links[static_cast<std::size_t>(k)];
            const double length = shared_length[static_cast<std::size_t>(k)];
            if (link.j > i && length != no_shared_edge) {
                out.edges.push_back({i, link.j, length});
                if (def.edge_midpoints) out.edge_midpoints.push_back(shared_midpoint[static_cast<std::size_t>(k)]);
            }
        }
    }
}

CgalDiagramBuilder::CgalDiagramBuilder() : impl_(std::make_unique<Impl>()) {}
CgalDiagramBuilder::~CgalDiagramBuilder() = default;
CgalDiagramBuilder::CgalDiagramBuilder(CgalDiagramBuilder&&) noexcept = default;
CgalDiagramBuilder& CgalDiagramBuilder::operator=(CgalDiagramBuilder&&) noexcept = default;
void CgalDiagramBuilder::reset(std::span<const Vec2> sites, const DiagramDef& def) { impl_->reset(sites, def); }
void CgalDiagramBuilder::build(std::span<const double> weights, PowerDiagram& out) { impl_->build(weights, out); }

PowerDiagram compute_power_diagram_cgal(std::span<const Vec2> sites, std::span<const double> weights,
                                        const DiagramDef& def) {
    CgalDiagramBuilder builder;
    builder.reset(sites, def);
    PowerDiagram diagram;
    builder.build(weights, diagram);
    return diagram;
}

}  // namespace otfluid::detail
