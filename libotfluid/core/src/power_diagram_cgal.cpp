// Backend 1, the default: CGAL's Regular_triangulation_2 with exact predicates. The only translation
// unit that includes CGAL (and where its GPL licence enters otfluid).
//
// The sites are sorted spatially once (CGAL's spatial_sort, the order its own range insertion uses) and
// inserted in that order with hints into a fresh triangulation. The triangulation is kept: the next diagram
// of the same sites (the next Newton iterate, a line-search trial) only changes the weights, which move the
// lifted points vertically, and is made by flips from the last one (update_weights below, docs/design.md
// "Power diagrams"); at moved sites (the next time step) the vertices follow them, the few whose move would
// fold the triangulation taken out and put back (follow_moved_sites); whenever that cannot be trusted, a
// fresh insertion again. Both give the one regular triangulation of the symbolically perturbed points that
// CGAL's insertion defines, and the cells below depend on the triangulation alone, not on its memory
// order: an updated diagram is bitwise a rebuilt one. One pass over its edges, in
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
#include <bit>
#include <chrono>
#include <cstdint>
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

// Above this many sites no triangulation is kept between diagrams (DiagramDef::update_in_place is then off):
// a kept triangulation costs about 300 bytes a site while the solve factorises, and a second one as much
// again; at 10⁶ uniform sites they lifted a cold solve's peak from 1.489·10⁹ to 1.943·10⁹ bytes, past the
// 1.5·10⁹ of issue 18 (docs/benchmarks.md). The limit of the kept CHOLMOD copy, for the same reason.
constexpr std::size_t max_update_sites = 400'000;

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

// A regular triangulation kept for the next diagram, its vertices by rank, the weights (by rank) it is
// regular for, and whether update_weights may start from it: of dimension 2 with every site a vertex (no
// hidden site, no dropped duplicate). Hidden sites are excluded because CGAL keeps them in lists per face
// that flips would leave stale.
struct KeptTriangulation {
    RegularTriangulation triangulation;
    std::vector<VertexHandle> vertex_of_rank;
    std::vector<double> weight_of_rank;
    bool reusable = false;
    bool moved = false;   // its sites moved since (reset): the vertices are still at their old points
};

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
    // Up to two triangulations of `points`: `base` (-1: none) is the one the next diagram is updated from,
    // `shown` the one the last diagram's cells came from. The second is only built when an update is given
    // up (a line-search trial that hides a site): that diagram is inserted afresh into it while the base,
    // its flips undone, stays for the next trial.
    KeptTriangulation kept[2];
    int base = -1;
    int shown = 0;
    std::vector<std::pair<VertexHandle, VertexHandle>> unchecked;  // update_weights' stack of edges
    std::vector<std::pair<VertexHandle, VertexHandle>> flipped;    // its flips, as the edges they made
    std::vector<VertexHandle> moved_vertices;                       // reset's, by site
    std::vector<int> removed;                                       // follow_moved_sites' ranks taken out
    DiagramBuildCounts counts;

    void reset(std::span<const Vec2> s, const DiagramDef& d);
    void build(std::span<const double> weights, PowerDiagram& out);
    void rebuild(KeptTriangulation& kept);
    bool update_weights(KeptTriangulation& kept);
    bool follow_moved_sites(KeptTriangulation& kept);
    void undo_flips(KeptTriangulation& kept);
    bool same_sites(std::span<const Vec2> s) const;
    void list_links(const RegularTriangulation& triangulation);
    Vec2 circumcentre(int a, int b, int c) const;
    bool dual_polygon(int r, LabelledPolygon& polygon) const;
    void cell_of(int r, Cell& cell, Vec2* obstacle_terms, LabelledPolygon& polygon, LabelledPolygon& scratch);
};

// Whether `s` holds, bit for bit, the sites of the last reset (then the spatial order and the
// triangulation stay; -0.0 and 0.0 differ here, as they may in the circumcentres' last bits).
bool CgalDiagramBuilder::Impl::same_sites(std::span<const Vec2> s) const {
    if (s.size() != ranked_site.size() || s.empty()) return false;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const Vec2 old = ranked_site[static_cast<std::size_t>(rank[i])];
        if (std::bit_cast<std::uint64_t>(old.x) != std::bit_cast<std::uint64_t>(s[i].x) ||
            std::bit_cast<std::uint64_t>(old.y) != std::bit_cast<std::uint64_t>(s[i].y))
            return false;
    }
    return true;
}

void CgalDiagramBuilder::Impl::reset(std::span<const Vec2> s, const DiagramDef& d) {
    def = d;
    def.update_in_place = d.update_in_place && s.size() <= max_update_sites;
    if (!def.update_in_place && base >= 0) {
        // From updating to not (a larger N): the triangulations kept for updates go now, not at the next build.
        for (KeptTriangulation& k : kept) k = KeptTriangulation{};
        base = -1;
    }
    const bool unmoved = def.update_in_place && same_sites(s);
    sites = s;
    const Vec2 grow{def.box.width(), def.box.height()};
    near_box = Box{def.box.min - grow, def.box.max + grow};
    // The order and the points depend on the sites alone, the triangulation on them and the weights.
    if (unmoved) return;
    const std::size_t n = sites.size();
    // Moved sites, as many as before (the next time step): the base triangulation stays, each vertex
    // following its site into the new order, for update_weights to move them and check that nothing folded.
    const bool follow = def.update_in_place && base >= 0 && n == order.size();
    if (follow) {
        moved_vertices.resize(n);
        for (std::size_t i = 0; i < n; ++i) moved_vertices[i] = kept[base].vertex_of_rank[static_cast<std::size_t>(rank[i])];
    } else {
        base = -1;
    }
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
    if (follow) {
        KeptTriangulation& kept_base = kept[base];
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t r = static_cast<std::size_t>(rank[i]);
            kept_base.vertex_of_rank[r] = moved_vertices[i];
            kept_base.vertex_of_rank[r]->info() = rank[i];
        }
        kept_base.moved = true;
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

// The regular triangulation at ranked_weight from scratch: as Regular_triangulation_2::insert_with_info
// does it, in the order sorted once.
void CgalDiagramBuilder::Impl::rebuild(KeptTriangulation& kept) {
    ++counts.rebuilds;
    RegularTriangulation& triangulation = kept.triangulation;
    triangulation.clear();
    kept.vertex_of_rank.assign(order.size(), VertexHandle());
    FaceHandle hint;
    for (std::size_t r = 0; r < order.size(); ++r) {
        const VertexHandle v = triangulation.insert(WeightedPoint(points[r], ranked_weight[r]), hint);
        if (v != VertexHandle()) {
            v->info() = static_cast<int>(r);
            hint = v->face();
        }
    }
    for (auto v = triangulation.finite_vertices_begin(); v != triangulation.finite_vertices_end(); ++v)
        kept.vertex_of_rank[static_cast<std::size_t>(v->info())] = v;
    kept.weight_of_rank = ranked_weight;
    kept.moved = false;
    kept.reusable = triangulation.dimension() == 2 && triangulation.number_of_hidden_vertices() == 0 &&
                    triangulation.number_of_vertices() == order.size();
}

// A kept triangulation brought to ranked_weight by flips (Lawson's algorithm on the lifted points): the
// vertices take their new weights, every finite edge whose quadrilateral's fourth point is in conflict
// with the face on its other side (CGAL's power test, symbolically perturbed as its insertion does it) is
// flipped, and the four outer edges of each flip are tested again. A triangulation where no edge is in
// conflict is locally, hence globally, the lower hull of the lifted points: the regular triangulation,
// unique under the perturbation, so the one a fresh insertion gives. The hull does not move (the points
// do not). False, with the flips undone, when an edge in conflict cannot be flipped (its quadrilateral is
// not strictly convex: a site would have to become hidden, or the flips would pass through one) or after
// more flips than a fresh insertion would be worth.
bool CgalDiagramBuilder::Impl::update_weights(KeptTriangulation& kept) {
    RegularTriangulation& triangulation = kept.triangulation;
    removed.clear();
    if (kept.moved) {
        // On failure the caller inserts afresh: nothing to undo, the old points are gone.
        kept.reusable = follow_moved_sites(kept);
        if (!kept.reusable) return false;
    }
    for (std::size_t r = 0; r < kept.vertex_of_rank.size(); ++r)
        if (kept.vertex_of_rank[r] != VertexHandle())
            kept.vertex_of_rank[r]->set_point(WeightedPoint(points[r], ranked_weight[r]));
    const auto in_conflict = [&](FaceHandle f, int i) {
        const VertexHandle opposite = f->neighbor(i)->vertex(triangulation.mirror_index(f, i));
        return triangulation.power_test(f, opposite->point(), true) == CGAL::ON_POSITIVE_SIDE;
    };
    // Every edge between two finite faces once, from the face on the left of its lower-ranked end to its
    // higher-ranked one.
    unchecked.clear();
    flipped.clear();
    for (auto f = triangulation.finite_faces_begin(); f != triangulation.finite_faces_end(); ++f) {
        for (int i = 0; i < 3; ++i) {
            const VertexHandle from = f->vertex(RegularTriangulation::ccw(i));
            const VertexHandle to = f->vertex(RegularTriangulation::cw(i));
            if (from->info() > to->info() || triangulation.is_infinite(f->neighbor(i))) continue;
            if (in_conflict(f, i)) unchecked.emplace_back(from, to);
        }
    }
    // Flipping a few per cent of the edges costs less than inserting every point; beyond that, insert.
    const std::size_t most_flips = order.size() / 2;
    while (!unchecked.empty()) {
        const auto [u, v] = unchecked.back();
        unchecked.pop_back();
        FaceHandle f;
        int i = 0;
        if (!triangulation.is_edge(u, v, f, i)) continue;  // flipped away since it was queued
        if (triangulation.is_infinite(f)) {
            const FaceHandle other = f->neighbor(i);
            i = triangulation.mirror_index(f, i);
            f = other;
        }
        if (triangulation.is_infinite(f->neighbor(i)) || !in_conflict(f, i)) continue;  // a hull edge stays
        // f = (a, b, c) counter-clockwise, the edge b c, d across it: the flip makes (a, b, d) and (a, d, c).
        const VertexHandle a = f->vertex(i);
        const VertexHandle b = f->vertex(RegularTriangulation::ccw(i));
        const VertexHandle c = f->vertex(RegularTriangulation::cw(i));
        const VertexHandle d = f->neighbor(i)->vertex(triangulation.mirror_index(f, i));
        if (triangulation.orientation(a->point(), b->point(), d->point()) != CGAL::LEFT_TURN ||
            triangulation.orientation(a->point(), d->point(), c->point()) != CGAL::LEFT_TURN ||
            flipped.size() == most_flips) {
            if (kept.moved) kept.reusable = false;
            else undo_flips(kept);
            return false;
        }
        triangulation.tds().flip(f, i);
        flipped.emplace_back(a, d);
        unchecked.emplace_back(a, b);
        unchecked.emplace_back(b, d);
        unchecked.emplace_back(d, c);
        unchecked.emplace_back(c, a);
    }
    counts.flips += static_cast<long>(flipped.size());
    // The sites follow_moved_sites took out, inserted into the regular triangulation of the others: CGAL's
    // insertion keeps it regular, so the result is the regular triangulation of all.
    for (const int r : removed) {
        const std::size_t place = static_cast<std::size_t>(r);
        const VertexHandle v = triangulation.insert(WeightedPoint(points[place], ranked_weight[place]));
        if (v != VertexHandle()) v->info() = r;
        kept.vertex_of_rank[place] = v;
    }
    counts.reinserted += static_cast<long>(removed.size());
    kept.weight_of_rank = ranked_weight;
    kept.moved = false;
    kept.reusable = triangulation.number_of_hidden_vertices() == 0 && triangulation.number_of_vertices() == order.size();
    return true;
}

// Makes a triangulation whose sites have moved (its vertices still at the old points, their infos already
// the new ranks) one of the new points, but for a few vertices taken out: every face that the move would
// turn over or flatten (by CGAL's exact orientation test at the new points) loses its three vertices, and
// every hull vertex that would no longer be a strict corner of the hull loses itself, by CGAL's removal at
// the old points, until no face or corner is left to fix; then the hull must go once around (a polygon
// turning one way whose vertices go up and down in (x, y) order only once is convex). The faces then
// cover the new hull once, and the vertices can take the new points. The ranks taken out go to `removed`,
// for update_weights to insert again once the rest is regular. False (give up) after 4 rounds or when
// more than an eighth of the sites would go.
bool CgalDiagramBuilder::Impl::follow_moved_sites(KeptTriangulation& kept) {
    RegularTriangulation& triangulation = kept.triangulation;
    const auto at = [&](VertexHandle v) -> const Kernel::Point_2& { return points[static_cast<std::size_t>(v->info())]; };
    removed.clear();
    thread_local std::vector<VertexHandle> hull, unfit;
    for (int round = 0;; ++round) {
        unfit.clear();
        for (auto f = triangulation.finite_faces_begin(); f != triangulation.finite_faces_end(); ++f)
            if (CGAL::orientation(at(f->vertex(0)), at(f->vertex(1)), at(f->vertex(2))) != CGAL::LEFT_TURN)
                for (int k = 0; k < 3; ++k) unfit.push_back(f->vertex(k));
        // The hull vertices, counter-clockwise around the infinite vertex: clockwise around the hull.
        hull.clear();
        auto around = triangulation.incident_vertices(triangulation.infinite_vertex());
        const auto first = around;
        do hull.push_back(around); while (++around != first);
        const std::size_t m = hull.size();
        int extremes = 0;
        for (std::size_t k = 0; k < m; ++k) {
            const Kernel::Point_2& p = at(hull[k]);
            const Kernel::Point_2& q = at(hull[(k + 1) % m]);
            const Kernel::Point_2& r = at(hull[(k + 2) % m]);
            if (CGAL::orientation(p, q, r) != CGAL::RIGHT_TURN) unfit.push_back(hull[(k + 1) % m]);
            if (CGAL::compare_xy(p, q) != CGAL::compare_xy(q, r)) ++extremes;
        }
        if (unfit.empty()) return extremes == 2;
        std::sort(unfit.begin(), unfit.end(), [](VertexHandle a, VertexHandle b) { return a->info() < b->info(); });
        unfit.erase(std::unique(unfit.begin(), unfit.end()), unfit.end());
        if (round == 4 || removed.size() + unfit.size() > order.size() / 8 || m < 4) return false;
        for (const VertexHandle v : unfit) {
            removed.push_back(v->info());
            kept.vertex_of_rank[static_cast<std::size_t>(v->info())] = VertexHandle();
            triangulation.remove(v);
        }
        if (triangulation.dimension() != 2 || triangulation.number_of_hidden_vertices() != 0) return false;
    }
}

// Back to the triangulation and the weights update_weights started from: its flips flipped back, last
// first (each undone flip's quadrilateral is the convex one it was made in).
void CgalDiagramBuilder::Impl::undo_flips(KeptTriangulation& kept) {
    RegularTriangulation& triangulation = kept.triangulation;
    for (auto edge = flipped.rbegin(); edge != flipped.rend(); ++edge) {
        FaceHandle f;
        int i = 0;
        [[maybe_unused]] const bool found = triangulation.is_edge(edge->first, edge->second, f, i);
        CGAL_assertion(found);
        triangulation.tds().flip(f, i);
    }
    for (std::size_t r = 0; r < kept.vertex_of_rank.size(); ++r)
        kept.vertex_of_rank[r]->set_point(WeightedPoint(points[r], kept.weight_of_rank[r]));
}

void CgalDiagramBuilder::Impl::build(std::span<const double> weights, PowerDiagram& out) {
    const int n = static_cast<int>(sites.size());
    ranked_weight.resize(sites.size());
    for (std::size_t r = 0; r < sites.size(); ++r) ranked_weight[r] = weights[order[r]];
    const auto start = std::chrono::steady_clock::now();
    if (!def.update_in_place || base < 0) {
        rebuild(kept[0]);
        shown = 0;
        base = def.update_in_place && kept[0].reusable ? 0 : -1;
    } else if (update_weights(kept[base])) {
        ++counts.updates;
        shown = base;
        if (!kept[base].reusable) base = -1;   // a site put back after a move came out hidden
    } else if (kept[base].moved) {
        // Moved and given up: nothing to keep.
        ++counts.fallbacks;
        shown = 0;
        rebuild(kept[0]);
        base = kept[0].reusable ? 0 : -1;
    } else {
        // The base stays, at its own weights, for the next diagram; this one is inserted into the other.
        ++counts.fallbacks;
        shown = 1 - base;
        rebuild(kept[shown]);
        if (kept[shown].reusable) base = shown;
    }
    counts.triangulation_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const RegularTriangulation& triangulation = kept[shown].triangulation;
    // Sites with no vertex (hidden, or an exact duplicate CGAL dropped) keep an empty cell.
    visible.assign(sites.size(), 0);
    for (auto v = triangulation.finite_vertices_begin(); v != triangulation.finite_vertices_end(); ++v)
        visible[static_cast<std::size_t>(v->info())] = 1;
    list_links(triangulation);
    // Not updating: nothing reads the triangulation again, and the solve's factorisation comes next.
    if (!def.update_in_place) kept[0] = KeptTriangulation{};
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
DiagramBuildCounts CgalDiagramBuilder::counts() const { return impl_->counts; }

PowerDiagram compute_power_diagram_cgal(std::span<const Vec2> sites, std::span<const double> weights,
                                        const DiagramDef& def) {
    CgalDiagramBuilder builder;
    builder.reset(sites, def);
    PowerDiagram diagram;
    builder.build(weights, diagram);
    return diagram;
}

}  // namespace otfluid::detail
