// Cell outlines for polygon outputs (cell_outline.hpp).
#include "otfluid/cell_outline.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "otfluid/csv.hpp"
#include "otfluid/error.hpp"
#include "otfluid/format.hpp"

namespace otfluid {

double arc_sweep(Vec2 centre, Vec2 from, Vec2 to) {
    const double a = std::atan2(from.y - centre.y, from.x - centre.x);
    double sweep = std::atan2(to.y - centre.y, to.x - centre.x) - a;
    constexpr double turn = 2.0 * std::numbers::pi;
    while (sweep <= 0.0) sweep += turn;
    while (sweep > turn) sweep -= turn;
    return sweep;
}

std::vector<Vec2> cell_outline(const Cell& cell, Vec2 site) {
    std::vector<Vec2> points;
    if (cell.empty()) return points;
    const std::size_t n = cell.boundary.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 from = cell.boundary[k].start;
        points.push_back(from);
        if (cell.boundary[k].neighbour != arc_edge) continue;
        const Vec2 to = cell.boundary[(k + 1) % n].start;
        const double span = arc_sweep(site, from, to);
        const int pieces = static_cast<int>(std::ceil(span / outline_max_arc_angle));
        const double radius = norm(from - site);
        const double start = std::atan2(from.y - site.y, from.x - site.x);
        for (int p = 1; p < pieces; ++p) {
            const double angle = start + span * p / pieces;
            points.push_back(site + radius * Vec2{std::cos(angle), std::sin(angle)});
        }
    }
    return points;
}

namespace {

// The part of convex `polygon` where side(p) = cross(b − a, p − a) has the sign `keep_left` asks for
// (Sutherland–Hodgman against the line a→b).
std::vector<Vec2> clip(const std::vector<Vec2>& polygon, Vec2 a, Vec2 b, bool keep_left) {
    std::vector<Vec2> out;
    const std::size_t n = polygon.size();
    const auto side = [&](Vec2 p) {
        const double s = cross(b - a, p - a);
        return keep_left ? s : -s;
    };
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 p = polygon[k];
        const Vec2 q = polygon[(k + 1) % n];
        const double sp = side(p);
        const double sq = side(q);
        if (sp >= 0.0) out.push_back(p);
        if ((sp > 0.0 && sq < 0.0) || (sp < 0.0 && sq > 0.0)) out.push_back(p + (sp / (sp - sq)) * (q - p));
    }
    return out;
}

std::vector<Vec2> obstacle_polygon(const Obstacle& obstacle) {
    if (obstacle.kind == Obstacle::Kind::polygon) return obstacle.vertices;
    const int sides = static_cast<int>(std::ceil(2.0 * std::numbers::pi / outline_max_arc_angle));
    std::vector<Vec2> polygon;
    for (int k = 0; k < sides; ++k) {
        const double angle = 2.0 * std::numbers::pi * k / sides;
        polygon.push_back(obstacle.centre + obstacle.radius * Vec2{std::cos(angle), std::sin(angle)});
    }
    return polygon;
}

bool bounds_meet(const std::vector<Vec2>& polygon, const Box& box) {
    const Box own = bounds_of(polygon);
    return own.min.x < box.max.x && box.min.x < own.max.x && own.min.y < box.max.y && box.min.y < own.max.y;
}

}  // namespace

std::vector<std::vector<Vec2>> outline_outside_obstacles(std::vector<Vec2> outline, std::span<const Obstacle> obstacles) {
    std::vector<std::vector<Vec2>> pieces;
    if (outline.size() < 3) return pieces;
    const double floor = 1e-12 * std::abs(polygon_area(outline));
    pieces.push_back(std::move(outline));
    for (const Obstacle& obstacle : obstacles) {
        const std::vector<Vec2> sides = obstacle_polygon(obstacle);
        std::vector<std::vector<Vec2>> next;
        for (std::vector<Vec2>& piece : pieces) {
            if (!bounds_meet(piece, obstacle.bounds())) {
                next.push_back(std::move(piece));
                continue;
            }
            // Inside the first k − 1 sides' half-planes and outside the k-th: these tile piece \ obstacle.
            std::vector<Vec2> inside = std::move(piece);
            for (std::size_t k = 0; k < sides.size() && inside.size() >= 3; ++k) {
                const Vec2 a = sides[k];
                const Vec2 b = sides[(k + 1) % sides.size()];
                std::vector<Vec2> outside = clip(inside, a, b, false);
                if (outside.size() >= 3 && polygon_area(outside) > floor) next.push_back(std::move(outside));
                inside = clip(inside, a, b, true);
            }
        }
        pieces = std::move(next);
    }
    return pieces;
}

std::string cell_polygons_csv(const PowerDiagram& diagram, std::span<const Vec2> sites,
                              std::span<const Obstacle> obstacles) {
    if (sites.size() != diagram.cells.size())
        throw Error("cell polygons: " + count_text(static_cast<long>(sites.size()), "site") + " for " +
                    count_text(static_cast<long>(diagram.cells.size()), "cell"));
    CsvWriter csv;
    csv.cells({"particle", "piece", "x", "y"}).end_line();
    for (std::size_t i = 0; i < diagram.cells.size(); ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        if (cell.boundary.empty())
            throw Error("cell polygons: cell " + std::to_string(i) + " has no boundary (build the diagram with keep_boundaries)");
        const std::vector<std::vector<Vec2>> pieces = outline_outside_obstacles(cell_outline(cell, sites[i]), obstacles);
        for (std::size_t k = 0; k < pieces.size(); ++k)
            for (const Vec2 p : pieces[k])
                csv.cell(static_cast<long>(i)).cell(static_cast<long>(k)).cell(p.x).cell(p.y).end_line();
    }
    return csv.take();
}

}  // namespace otfluid
