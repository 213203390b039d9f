// The rasteriser and the PNG writer. Every cell is convex (a power cell clipped by the box and possibly by
// its own disk), so a cell is filled row by row: on each pixel row its straight edges and its disk bound an
// interval of x, computed in closed form. That costs O(rows × edges) per cell instead of a point test per
// pixel, and visits only the cell's bounding box. Fills come first, then edges, then the box outline, so
// neither an edge nor the outline is painted over by a later cell.
#include "otfluid/render.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>

#include "otfluid/cell_outline.hpp"
#include "otfluid/files.hpp"
#include "otfluid/error.hpp"

namespace otfluid {

namespace {

using Rgb = std::array<std::uint8_t, 3>;

// Tableau-10 hues: told apart at a glance, and dark enough at every shade to stand out against white air.
constexpr std::array<Rgb, Palette::fluid_colours> fluid_base_colours{{
    {31, 119, 180},   // blue
    {255, 127, 14},   // orange
    {44, 160, 44},    // green
    {214, 39, 40},    // red
    {148, 103, 189},  // purple
    {23, 190, 207},   // teal
}};

constexpr int mid_shade = Palette::shades / 2;

// Shade s runs from 30 % of the base colour (s = 0) up to the base colour (s = shades/2) and on towards
// white, stopping at 60 % white so the fastest fluid never looks like air.
Rgb shaded(Rgb base, int shade) {
    Rgb out{};
    for (int k = 0; k < 3; ++k) {
        const double c = base[k];
        const double value =
            shade <= mid_shade
                ? c * (0.3 + 0.7 * shade / mid_shade)
                : c + (255.0 - c) * 0.6 * (shade - mid_shade) / (Palette::shades - 1 - mid_shade);
        out[k] = static_cast<std::uint8_t>(std::lround(value));
    }
    return out;
}

// Maps the box to pixels: column u = (x − min.x) / sx and row v = (max.y − y) / sy, continuous, so pixel
// (px, py) covers [px, px + 1) × [py, py + 1) and its centre is at (px + ½, py + ½).
struct Raster {
    Box box;
    int width = 0;
    int height = 0;
    double sx = 1.0;
    double sy = 1.0;
    double tolerance = 0.0;   // in box units: points this close outside an edge still count as inside

    double u(double x) const { return (x - box.min.x) / sx; }
    double v(double y) const { return (box.max.y - y) / sy; }
    double centre_y(int row) const { return box.max.y - (row + 0.5) * sy; }

    // Pixel indices whose centres lie in [lo, hi] along one axis of `count` pixels; empty when first > last.
    static std::pair<int, int> centres_within(double lo_pixels, double hi_pixels, int count) {
        // Clamped as doubles first: a bound far outside the image must not overflow the cast.
        const double first = std::clamp(std::ceil(lo_pixels - 0.5), 0.0, static_cast<double>(count));
        const double last = std::clamp(std::floor(hi_pixels - 0.5), -1.0, count - 1.0);
        return {static_cast<int>(first), static_cast<int>(last)};
    }
};

// The half-plane to the left of the directed line a → a + d (the interior of a counter-clockwise cell).
struct HalfPlane {
    Vec2 a;
    Vec2 d;
};

struct Disk {
    Vec2 centre;
    double radius = 0.0;
};

struct Bounds {
    double min_x = std::numeric_limits<double>::infinity();
    double min_y = std::numeric_limits<double>::infinity();
    double max_x = -std::numeric_limits<double>::infinity();
    double max_y = -std::numeric_limits<double>::infinity();

    void add(Vec2 p) {
        min_x = std::min(min_x, p.x);
        min_y = std::min(min_y, p.y);
        max_x = std::max(max_x, p.x);
        max_y = std::max(max_y, p.y);
    }
};

// A cell as the intersection of half-planes and at most one disk. That is exact for a convex region:
// every supporting line of a straight piece is kept, and the arcs all lie on the cell's one circle.
struct CellShape {
    std::vector<HalfPlane> half_planes;
    bool has_disk = false;
    Disk disk;
    Bounds bounds;
};

// Whether an arc piece is real: two vertices that differ only by rounding would otherwise read as a full
// turn. A lone vertex is the whole-disk case.
bool arc_is_degenerate(const std::vector<CellVertex>& boundary, Vec2 from, Vec2 to, double tolerance) {
    return boundary.size() > 1 && norm(to - from) <= tolerance;
}

CellShape shape_of(const std::vector<CellVertex>& boundary, std::span<const Vec2> sites, std::size_t cell,
                   double tolerance) {
    CellShape shape;
    const std::size_t n = boundary.size();
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 from = boundary[k].start;
        const Vec2 to = boundary[(k + 1) % n].start;
        if (!std::isfinite(from.x) || !std::isfinite(from.y))
            throw Error("render_diagram: cell " + std::to_string(cell) + " has a non-finite boundary vertex");
        shape.bounds.add(from);
        if (boundary[k].neighbour != arc_edge) {
            if (norm(to - from) > tolerance) shape.half_planes.push_back({from, to - from});
            continue;
        }
        if (sites.empty())
            throw Error("render_diagram: cell " + std::to_string(cell) +
                        " has a free-surface arc but no sites were given");
        const Vec2 centre = sites[cell];
        if (!std::isfinite(centre.x) || !std::isfinite(centre.y))
            throw Error("render_diagram: site " + std::to_string(cell) + " is not finite");
        const double radius = std::max(norm(from - centre), norm(to - centre));
        shape.has_disk = true;
        shape.disk.centre = centre;
        shape.disk.radius = std::max(shape.disk.radius, radius);
        if (arc_is_degenerate(boundary, from, to, tolerance)) continue;
        // The arc bulges past its end points where it crosses an axis direction.
        const double start_angle = std::atan2(from.y - centre.y, from.x - centre.x);
        const double sweep = arc_sweep(centre, from, to);
        for (int quarter = 0; quarter < 4; ++quarter) {
            const double angle = quarter * 0.5 * std::numbers::pi;
            double offset = angle - start_angle;
            while (offset < 0.0) offset += 2.0 * std::numbers::pi;
            while (offset >= 2.0 * std::numbers::pi) offset -= 2.0 * std::numbers::pi;
            if (offset <= sweep) shape.bounds.add(centre + radius * Vec2{std::cos(angle), std::sin(angle)});
        }
    }
    return shape;
}

// An obstacle as the same convex shape: its edges' half-planes, or its disk.
CellShape shape_of(const Obstacle& obstacle) {
    CellShape shape;
    if (obstacle.kind == Obstacle::Kind::disk) {
        shape.has_disk = true;
        shape.disk = {obstacle.centre, obstacle.radius};
    } else {
        const std::size_t n = obstacle.vertices.size();
        for (std::size_t k = 0; k < n; ++k)
            shape.half_planes.push_back({obstacle.vertices[k], obstacle.vertices[(k + 1) % n] - obstacle.vertices[k]});
    }
    const Box bounds = obstacle.bounds();
    shape.bounds.add(bounds.min);
    shape.bounds.add(bounds.max);
    return shape;
}

void fill_cell(const CellShape& shape, const Raster& raster, std::uint8_t colour, std::vector<std::uint8_t>& pixels) {
    const double tol = raster.tolerance;
    const auto [first_row, last_row] =
        Raster::centres_within(raster.v(shape.bounds.max_y + tol), raster.v(shape.bounds.min_y - tol), raster.height);
    for (int row = first_row; row <= last_row; ++row) {
        const double y = raster.centre_y(row);
        double lo = shape.bounds.min_x - tol;
        double hi = shape.bounds.max_x + tol;
        // Left of a → a + d means d.x (y − a.y) − d.y (x − a.x) ≥ −tol |d|: an upper bound on x when the edge
        // goes up, a lower bound when it goes down, a test of y alone when it is horizontal.
        for (const HalfPlane& h : shape.half_planes) {
            const double rhs = h.d.x * (y - h.a.y) + tol * norm(h.d);
            if (h.d.y > 0.0) hi = std::min(hi, h.a.x + rhs / h.d.y);
            else if (h.d.y < 0.0) lo = std::max(lo, h.a.x + rhs / h.d.y);
            else if (rhs < 0.0) lo = hi + 1.0;
            if (lo > hi) break;
        }
        if (shape.has_disk && lo <= hi) {
            const double dy = y - shape.disk.centre.y;
            const double r = shape.disk.radius + tol;
            const double h2 = r * r - dy * dy;
            if (h2 < 0.0) continue;
            const double half = std::sqrt(h2);
            lo = std::max(lo, shape.disk.centre.x - half);
            hi = std::min(hi, shape.disk.centre.x + half);
        }
        if (lo > hi) continue;
        const auto [first_column, last_column] = Raster::centres_within(raster.u(lo), raster.u(hi), raster.width);
        if (first_column > last_column) continue;
        auto* line = pixels.data() + static_cast<std::size_t>(row) * raster.width;
        std::fill(line + first_column, line + last_column + 1, colour);
    }
}

// A 1-pixel line in continuous pixel coordinates: exactly one pixel per column (or per row, whichever axis
// the line runs along more), taken where the line crosses that column's centre. Stepping by a parameter
// instead would skip a pixel now and then to rounding.
void draw_line(double u0, double v0, double u1, double v1, const Raster& raster, std::uint8_t colour,
               std::vector<std::uint8_t>& pixels) {
    if (!(std::isfinite(u0) && std::isfinite(v0) && std::isfinite(u1) && std::isfinite(v1))) return;
    const bool along_columns = std::abs(u1 - u0) >= std::abs(v1 - v0);
    if (!along_columns) {
        std::swap(u0, v0);
        std::swap(u1, v1);
    }
    if (u0 > u1) {
        std::swap(u0, u1);
        std::swap(v0, v1);
    }
    const int major_count = along_columns ? raster.width : raster.height;
    const int minor_count = along_columns ? raster.height : raster.width;
    const int first = static_cast<int>(std::clamp(std::floor(u0), 0.0, static_cast<double>(major_count)));
    const int last = static_cast<int>(std::clamp(std::floor(u1), -1.0, major_count - 1.0));
    for (int major = first; major <= last; ++major) {
        const double u = std::clamp(major + 0.5, u0, u1);
        const double v = u1 > u0 ? v0 + (u - u0) / (u1 - u0) * (v1 - v0) : v0;
        const int minor = std::clamp(static_cast<int>(std::floor(std::clamp(v, -1.0, minor_count + 1.0))), 0,
                                     minor_count - 1);
        const int column = along_columns ? major : minor;
        const int row = along_columns ? minor : major;
        pixels[static_cast<std::size_t>(row) * raster.width + column] = colour;
    }
}

void draw_segment(Vec2 from, Vec2 to, const Raster& raster, std::uint8_t colour, std::vector<std::uint8_t>& pixels) {
    draw_line(raster.u(from.x), raster.v(from.y), raster.u(to.x), raster.v(to.y), raster, colour, pixels);
}

// The arc as a polyline with chords of about two pixels, which stays within a fraction of a pixel of the
// circle at any radius the image can show.
void draw_arc(Vec2 centre, Vec2 from, Vec2 to, double sweep, const Raster& raster, std::uint8_t colour,
              std::vector<std::uint8_t>& pixels) {
    const double radius = norm(from - centre);
    const double radius_pixels = radius / std::min(raster.sx, raster.sy);
    const int segments = std::clamp(static_cast<int>(std::ceil(sweep * radius_pixels / 2.0)), 1, 100000);
    const double start_angle = std::atan2(from.y - centre.y, from.x - centre.x);
    Vec2 previous = from;
    for (int k = 1; k <= segments; ++k) {
        const double angle = start_angle + sweep * k / segments;
        const Vec2 next = k == segments ? to : centre + radius * Vec2{std::cos(angle), std::sin(angle)};
        draw_segment(previous, next, raster, colour, pixels);
        previous = next;
    }
}

// Edges take a dark shade of their cell's fluid colour (the lower index's, for a shared edge): they part
// the cells without turning the fluid into a grey mesh. With `union_only` (style surface) only the boundary
// of the union of the cells: the arcs, and the straight pieces towards a cell that draws nothing.
void draw_edges(const PowerDiagram& diagram, std::span<const Vec2> sites, std::span<const int> fluid,
                const Raster& raster, std::vector<std::uint8_t>& pixels, bool union_only) {
    const auto drawn = [&](int index) {
        return index >= 0 && static_cast<std::size_t>(index) < diagram.cells.size() &&
               !diagram.cells[index].empty() && !diagram.cells[index].boundary.empty();
    };
    for (std::size_t i = 0; i < diagram.cells.size(); ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        const std::uint8_t colour = Palette::fluid(fluid.empty() ? 0 : fluid[i], Palette::edge_shade);
        const std::size_t n = cell.boundary.size();
        for (std::size_t k = 0; k < n; ++k) {
            const Vec2 from = cell.boundary[k].start;
            const Vec2 to = cell.boundary[(k + 1) % n].start;
            const int neighbour = cell.boundary[k].neighbour;
            if (neighbour == box_edge) continue;   // the box outline covers it
            if (neighbour == arc_edge) {
                if (arc_is_degenerate(cell.boundary, from, to, raster.tolerance)) continue;
                draw_arc(sites[i], from, to, arc_sweep(sites[i], from, to), raster, colour, pixels);
                continue;
            }
            // A shared edge is drawn once, by the lower index, unless the other side draws nothing.
            if ((!union_only && static_cast<std::size_t>(neighbour) > i) || !drawn(neighbour))
                draw_segment(from, to, raster, colour, pixels);
        }
    }
}

void draw_outline(const Raster& raster, std::vector<std::uint8_t>& pixels) {
    const auto set = [&](int column, int row) {
        pixels[static_cast<std::size_t>(row) * raster.width + column] = Palette::box_outline;
    };
    for (int column = 0; column < raster.width; ++column) {
        set(column, 0);
        set(column, raster.height - 1);
    }
    for (int row = 0; row < raster.height; ++row) {
        set(0, row);
        set(raster.width - 1, row);
    }
}

// A 5 × 7 pixel font for labels: each row a 5-bit mask, the leftmost pixel the highest bit. Characters
// outside the table are drawn as blanks.
struct Glyph {
    char character;
    std::array<std::uint8_t, 7> rows;
};
constexpr Glyph label_font[] = {
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}},
    {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}},
    {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}},
    {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}},
    {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}},
    {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}},
    {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00}},
    {'=', {0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00}},
    {':', {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00}},
    {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}},
    {'a', {0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f}},
    {'b', {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e}},
    {'c', {0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e}},
    {'d', {0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f}},
    {'e', {0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e}},
    {'f', {0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08}},
    {'g', {0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x0e}},
    {'h', {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11}},
    {'i', {0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e}},
    {'j', {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0c}},
    {'k', {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}},
    {'l', {0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'m', {0x00, 0x00, 0x1a, 0x15, 0x15, 0x11, 0x11}},
    {'n', {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11}},
    {'o', {0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e}},
    {'p', {0x00, 0x00, 0x1e, 0x11, 0x1e, 0x10, 0x10}},
    {'q', {0x00, 0x00, 0x0d, 0x13, 0x0f, 0x01, 0x01}},
    {'r', {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10}},
    {'s', {0x00, 0x00, 0x0f, 0x10, 0x0e, 0x01, 0x1e}},
    {'t', {0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06}},
    {'u', {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d}},
    {'v', {0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04}},
    {'w', {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a}},
    {'x', {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11}},
    {'y', {0x00, 0x00, 0x11, 0x11, 0x0f, 0x01, 0x0e}},
    {'z', {0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f}},
};

// `text` in the top-left corner, scaled by 1 pixel per 256 of the image's longer side, on a white ground
// so it reads over fluid and air alike.
void draw_label(std::string_view text, const Raster& raster, std::vector<std::uint8_t>& pixels) {
    if (text.empty()) return;
    const int scale = std::max(1, std::max(raster.width, raster.height) / 256);
    const int advance = 6 * scale;
    const int margin = 2 * scale;
    const int width = std::min(raster.width - 1, margin * 2 + advance * static_cast<int>(text.size()) - scale);
    const int height = std::min(raster.height - 1, margin * 2 + 7 * scale);
    for (int row = 1; row < height; ++row)
        std::fill(pixels.begin() + static_cast<std::ptrdiff_t>(row) * raster.width + 1,
                  pixels.begin() + static_cast<std::ptrdiff_t>(row) * raster.width + width, Palette::air);
    for (std::size_t k = 0; k < text.size(); ++k) {
        const Glyph* glyph = nullptr;
        for (const Glyph& g : label_font)
            if (g.character == text[k]) glyph = &g;
        if (glyph == nullptr) continue;
        for (int gy = 0; gy < 7; ++gy)
            for (int gx = 0; gx < 5; ++gx) {
                if (!(glyph->rows[static_cast<std::size_t>(gy)] & (0x10 >> gx))) continue;
                for (int sy = 0; sy < scale; ++sy)
                    for (int sx = 0; sx < scale; ++sx) {
                        const int column = margin + static_cast<int>(k) * advance + gx * scale + sx;
                        const int row = margin + gy * scale + sy;
                        if (column < raster.width - 1 && row < raster.height - 1)
                            pixels[static_cast<std::size_t>(row) * raster.width + column] = Palette::text;
                    }
            }
    }
}

Raster raster_for(const Box& box, int image_size) {
    if (!(std::isfinite(box.min.x) && std::isfinite(box.min.y) && std::isfinite(box.max.x) &&
          std::isfinite(box.max.y) && box.width() > 0.0 && box.height() > 0.0))
        throw Error("render_diagram: the box is empty, inverted or not finite");
    if (image_size < 1 || image_size > 65535)
        throw Error("render_diagram: image_size " + std::to_string(image_size) + " is outside [1, 65535]");
    Raster raster;
    raster.box = box;
    const bool wide = box.width() >= box.height();
    const double ratio = wide ? box.height() / box.width() : box.width() / box.height();
    const int shorter = std::max(1, static_cast<int>(std::lround(image_size * ratio)));
    raster.width = wide ? image_size : shorter;
    raster.height = wide ? shorter : image_size;
    raster.sx = box.width() / raster.width;
    raster.sy = box.height() / raster.height;
    // Far below a pixel, far above rounding: keeps neighbouring cells from leaving slivers between them.
    raster.tolerance = 1e-9 * std::max(box.width(), box.height());
    return raster;
}

template <typename T>
void check_per_cell(std::span<const T> values, std::size_t cells, std::string_view what) {
    if (!values.empty() && values.size() != cells)
        throw Error("render_diagram: " + std::string(what) + " has " + std::to_string(values.size()) +
                    " entries for " + std::to_string(cells) + " cells");
}

}  // namespace

std::array<std::array<std::uint8_t, 3>, Palette::size> Palette::colours() {
    std::array<Rgb, size> table{};   // padding stays black
    table[air] = {255, 255, 255};
    table[text] = {48, 48, 48};
    table[box_outline] = {0, 0, 0};
    for (int f = 0; f < fluid_colours; ++f)
        for (int s = 0; s < shades; ++s) table[first_fluid + f * shades + s] = shaded(fluid_base_colours[f], s);
    return table;
}

std::uint8_t Palette::fluid(int fluid_index, int shade) {
    const int f = ((fluid_index % fluid_colours) + fluid_colours) % fluid_colours;
    const int s = std::clamp(shade, 0, shades - 1);
    return static_cast<std::uint8_t>(first_fluid + f * shades + s);
}

ImageSize image_size_of(const Box& box, int image_size) {
    const Raster raster = raster_for(box, image_size);
    return {raster.width, raster.height};
}

Image render_diagram(const PowerDiagram& diagram, const Box& box, std::span<const Vec2> sites,
                     std::span<const int> fluid, std::span<const double> speed, const RenderDef& def) {
    const Raster raster = raster_for(box, def.image_size);
    const std::size_t n = diagram.cells.size();
    check_per_cell(sites, n, "sites");
    check_per_cell(fluid, n, "fluid");
    check_per_cell(speed, n, "speed");
    const bool shade = def.shade_by_speed && !speed.empty();
    if (shade && !(std::isfinite(def.max_speed) && def.max_speed > 0.0))
        throw Error("render_diagram: max_speed must be positive and finite");

    Image image;
    image.width = raster.width;
    image.height = raster.height;
    image.pixels.assign(static_cast<std::size_t>(raster.width) * raster.height, Palette::air);

    // A diagram built without boundaries would come out blank: refused, rather than drawn as air.
    for (std::size_t i = 0; i < n; ++i)
        if (!diagram.cells[i].empty() && diagram.cells[i].boundary.empty())
            throw Error("render_diagram: cell " + std::to_string(i) +
                        " has an area but no boundary (build the diagram with keep_boundaries)");

    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        int level = mid_shade;
        if (shade) {
            // NaN and negative speeds fall to the darkest shade rather than poisoning the cast.
            const double t = std::isfinite(speed[i]) ? std::clamp(speed[i] / def.max_speed, 0.0, 1.0) : 0.0;
            level = static_cast<int>(std::lround(t * (Palette::shades - 1)));
        }
        const std::uint8_t colour = Palette::fluid(fluid.empty() ? 0 : fluid[i], level);
        fill_cell(shape_of(cell.boundary, sites, i, raster.tolerance), raster, colour, image.pixels);
    }
    const bool surface = def.style == RenderStyle::surface;
    if (surface || def.cell_edges) draw_edges(diagram, sites, fluid, raster, image.pixels, surface);
    for (const Obstacle& obstacle : def.obstacles) fill_cell(shape_of(obstacle), raster, Palette::text, image.pixels);
    draw_label(def.label, raster, image.pixels);
    draw_outline(raster, image.pixels);
    return image;
}

void write_png(const Image& image, const std::filesystem::path& file) {
    if (image.width < 1 || image.height < 1 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
        throw Error("cannot write " + file.string() + ": the image is empty or its pixels do not match its size");
    // A colour-mapped PNG of the palette indices (a third of the bytes of RGB), libpng's fast zlib
    // settings and one encoding pass into a buffer of the documented worst-case size: a 512 px frame
    // went from 32 ms (RGB, encoded twice) to 4 ms.
    const auto table = Palette::colours();
    std::vector<std::uint8_t> colormap;
    colormap.reserve(3 * table.size());
    for (const auto& rgb : table) colormap.insert(colormap.end(), rgb.begin(), rgb.end());

    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    png.width = static_cast<png_uint_32>(image.width);
    png.height = static_cast<png_uint_32>(image.height);
    png.format = PNG_FORMAT_RGB_COLORMAP;
    png.colormap_entries = static_cast<png_uint_32>(table.size());
    png.flags = PNG_IMAGE_FLAG_FAST;  // fast zlib settings: frames are many, disk is cheap
    // Encode to memory, then hand the bytes to the atomic writer: libpng never sees the target path.
    png_alloc_size_t bytes = PNG_IMAGE_PNG_SIZE_MAX(png);
    std::string encoded(bytes, '\0');
    if (!png_image_write_to_memory(&png, encoded.data(), &bytes, 0, image.pixels.data(), 0, colormap.data())) {
        const std::string why = png.message;
        png_image_free(&png);
        throw Error("cannot write " + file.string() + ": " + why);
    }
    encoded.resize(bytes);
    write_file_atomically(file, encoded);
}

}  // namespace otfluid
