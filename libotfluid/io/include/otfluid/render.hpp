// Pictures of a diagram: a palette-indexed raster (cells filled per fluid, optionally shaded by speed,
// thin edges in a darker shade, air white, box outlined, an optional label such as the time), written as a
// colour-mapped PNG (libpng's simplified API) or as GIF frames. Each cell is rasterised over its own
// bounding box only.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "otfluid/names.hpp"
#include "otfluid/obstacles.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

// What a picture draws of the fluid (the scene key output.render).
enum class RenderStyle {
    cells,     // every cell as computed: filled, with its edges when RenderDef::cell_edges
    surface,   // the cells filled without their edges, and the fluid's free boundary (the outline of the
               // union of the cells: their free-surface arcs) drawn over them
};
inline constexpr std::array<EnumName<RenderStyle>, 2> render_style_names{
    {{RenderStyle::cells, "cells"}, {RenderStyle::surface, "surface"}}};
constexpr std::span<const EnumName<RenderStyle>> names_of(RenderStyle) { return render_style_names; }
constexpr std::string_view kind_of(RenderStyle) { return "render style"; }

struct RenderDef {
    int image_size = 512;         // longer side in pixels; the other follows the box
    RenderStyle style = RenderStyle::cells;
    bool cell_edges = true;       // 1-pixel edges in a dark shade of each cell's fluid colour (style cells)
    bool shade_by_speed = false;
    double max_speed = 1.0;       // speed drawn with the lightest shade
    std::string label;            // drawn in the top-left corner on a white ground (digits, letters, . = + -)
    std::vector<Obstacle> obstacles;  // drawn over the cells in the text colour: a cell an obstacle cuts keeps
                                      // its uncut boundary, and the obstacle covers the part that is not fluid
};

// One fixed palette for every frame of a run (the GIF uses it as its global colour table).
struct Palette {
    static constexpr int fluid_colours = 6;
    static constexpr int shades = 16;
    static constexpr std::uint8_t air = 0;
    static constexpr std::uint8_t text = 1;          // labels, dark grey
    static constexpr std::uint8_t box_outline = 2;
    static constexpr int edge_shade = 3;             // cell edges: fluid(f, edge_shade)
    static constexpr std::uint8_t first_fluid = 3;   // fluid f, shade s: first_fluid + f * shades + s
    static constexpr int size = 256;                 // padded to a power of two for GIF
    static std::array<std::array<std::uint8_t, 3>, size> colours();   // RGB per index; unused ones black
    // Fluids cycle through the colours (f mod fluid_colours); shade 0 is darkest, shades-1 lightest,
    // shades/2 the plain base colour. Out-of-range shades are clamped.
    static std::uint8_t fluid(int fluid_index, int shade);
};

struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> pixels;   // palette indices, row-major, top row first
};

// The width and height of render_diagram's images of `box` with longer side `image_size` (for a writer
// opened before the first frame). Throws otfluid::Error on a bad box or image size.
struct ImageSize {
    int width = 0;
    int height = 0;
};
ImageSize image_size_of(const Box& box, int image_size);

// `sites` (per cell: the centres of the free-surface arcs, which Cell does not store) may be empty only
// when no cell has an arc; `fluid` (per cell, may be empty for one fluid) and `speed` (per cell, may be
// empty) are optional. The image's longer side is def.image_size, y points up (top row = box.max.y), and
// pixel centres decide coverage. The diagram must have kept its cells' boundaries (DiagramDef::
// keep_boundaries, StepOptions::keep_boundaries): a cell with an area and no boundary cannot be drawn.
// Throws otfluid::Error on that, on mismatched sizes, or on a bad box / image size.
Image render_diagram(const PowerDiagram& diagram, const Box& box, std::span<const Vec2> sites,
                     std::span<const int> fluid, std::span<const double> speed, const RenderDef& def);

// A colour-mapped (palette) PNG of the image, written atomically. Throws otfluid::Error.
void write_png(const Image& image, const std::filesystem::path& file);

// Where a GifWriter goes on from: the first `frames` frames of a GIF that a GifWriter of the same size and
// delay wrote (a finished file, or the temporary file of a writer that was killed), copied byte for byte.
struct GifContinuation {
    std::filesystem::path source;
    int frames = 0;
};

// An animated GIF89a written frame by frame to a temporary file and renamed into place by finish()
// (also called by the destructor), so memory stays flat and a failed run still gets its animation. Each
// frame reaches the file (one write) before add_frame returns, so a writer that is killed leaves a
// temporary file whose complete frames a new writer can continue from; GIF frames are encoded each on its
// own, so a continued animation is byte for byte the one a single writer would have made.
class GifWriter {
public:
    GifWriter(const std::filesystem::path& file, int width, int height, int delay_centiseconds);
    // Starts with the first continuation.frames frames of continuation.source; throws otfluid::Error if
    // that file has fewer complete frames, or another size, palette or delay.
    GifWriter(const std::filesystem::path& file, int width, int height, int delay_centiseconds,
              const GifContinuation& continuation);
    GifWriter(const GifWriter&) = delete;
    GifWriter& operator=(const GifWriter&) = delete;
    ~GifWriter();

    void add_frame(const Image& image);   // same size as the writer; throws otfluid::Error
    // Writes the trailer and renames the file into place; idempotent. Throws otfluid::Error if that fails,
    // or if an earlier write failed (the temporary file is then gone and there is no animation).
    void finish();
    int frame_count() const { return frames_; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;          // giflib's handle lives in the .cpp
    int frames_ = 0;
};

// The number of complete frames of a GIF file (a finished one, or one cut off in the middle of a frame).
// Throws otfluid::Error if it cannot be read or does not start as a GIF.
int gif_complete_frames(const std::filesystem::path& file);

// Centiseconds between frames: round(100 · dt · frame_every), at least 2 (browsers slow smaller delays).
int gif_delay_centiseconds(double dt, int frame_every);

}  // namespace otfluid
