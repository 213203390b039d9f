// Pictures: the rasteriser on hand-built diagrams (image size, orientation, areas by pixel count, arcs,
// shading), the palette, and the PNG and GIF files decoded again with libpng and giflib.
#include <png.h>
#include <sys/resource.h>
#include <gif_lib.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/power_diagram.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "support.hpp"

using otfluid::test::read_text;
using otfluid::test::write_text;

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinRel;
using otfluid::arc_edge;
using otfluid::box_edge;
using otfluid::Palette;
using otfluid::Vec2;

namespace {

fs::path scratch_folder(const std::string& name) { return otfluid::test::scratch_folder("render", name); }

// The edge colour of fluid f's cells.
std::uint8_t edge_of(int fluid) { return Palette::fluid(fluid, Palette::edge_shade); }

// A cell from its counter-clockwise boundary; area from the vertex polygon (exact for straight cells).
otfluid::Cell cell_of(std::vector<otfluid::CellVertex> boundary, double area) {
    otfluid::Cell cell;
    cell.area = area;
    cell.boundary = std::move(boundary);
    return cell;
}

// Box [0, 2] x [0, 1] split at x = 1: cell 0 on the left, cell 1 on the right.
otfluid::PowerDiagram two_halves() {
    otfluid::PowerDiagram diagram;
    diagram.cells.push_back(cell_of({{{0, 0}, box_edge}, {{1, 0}, 1}, {{1, 1}, box_edge}, {{0, 1}, box_edge}}, 1.0));
    diagram.cells.push_back(cell_of({{{1, 0}, box_edge}, {{2, 0}, box_edge}, {{2, 1}, box_edge}, {{1, 1}, 0}}, 1.0));
    diagram.edges.push_back({0, 1, 1.0});
    diagram.box_area = 2.0;
    return diagram;
}

const otfluid::Box wide_box{{0.0, 0.0}, {2.0, 1.0}};
const std::vector<Vec2> two_sites{{0.5, 0.5}, {1.5, 0.5}};

long count(const otfluid::Image& image, std::uint8_t colour) {
    return std::count(image.pixels.begin(), image.pixels.end(), colour);
}

std::uint8_t at(const otfluid::Image& image, int column, int row) {
    return image.pixels[static_cast<std::size_t>(row) * image.width + column];
}

otfluid::RenderDef def_of(int image_size, bool edges = true) {
    otfluid::RenderDef def;
    def.image_size = image_size;
    def.cell_edges = edges;
    return def;
}

struct CloseDecoder {
    void operator()(GifFileType* gif) const {
        int ignored = 0;
        DGifCloseFile(gif, &ignored);
    }
};

}  // namespace

TEST_CASE("palette: fixed entries, fluids cycle, shades clamp and lighten", "[render]") {
    const auto colours = Palette::colours();
    CHECK(colours[Palette::air] == std::array<std::uint8_t, 3>{255, 255, 255});
    CHECK(colours[Palette::box_outline] == std::array<std::uint8_t, 3>{0, 0, 0});
    CHECK(colours[Palette::text][0] < 128);
    // Edges are a darker shade of their fluid, not a grey that turns a fine diagram into a mesh.
    for (int f = 0; f < Palette::fluid_colours; ++f) {
        const auto edge = colours[Palette::fluid(f, Palette::edge_shade)];
        const auto fill = colours[Palette::fluid(f, Palette::shades / 2)];
        CHECK(edge[0] + edge[1] + edge[2] < fill[0] + fill[1] + fill[2]);
    }
    CHECK(colours[255] == std::array<std::uint8_t, 3>{0, 0, 0});
    CHECK(Palette::fluid(0, 0) == Palette::first_fluid);
    CHECK(Palette::fluid(6, 3) == Palette::fluid(0, 3));
    CHECK(Palette::fluid(-1, 3) == Palette::fluid(5, 3));
    CHECK(Palette::fluid(2, 99) == Palette::fluid(2, Palette::shades - 1));
    CHECK(Palette::fluid(2, -4) == Palette::fluid(2, 0));
    CHECK(Palette::fluid(5, 15) == Palette::first_fluid + Palette::fluid_colours * Palette::shades - 1);
    for (int f = 0; f < Palette::fluid_colours; ++f) {
        int previous = -1;
        for (int s = 0; s < Palette::shades; ++s) {
            const auto rgb = colours[Palette::fluid(f, s)];
            const int brightness = rgb[0] + rgb[1] + rgb[2];
            CHECK(brightness > previous);
            CHECK(rgb != colours[Palette::air]);
            previous = brightness;
        }
    }
}

TEST_CASE("render: image size follows the box, longer side = image_size", "[render]") {
    const auto diagram = two_halves();
    const auto image = otfluid::render_diagram(diagram, wide_box, two_sites, {}, {}, def_of(100));
    CHECK(image.width == 100);
    CHECK(image.height == 50);
    CHECK(image.pixels.size() == 5000);

    const otfluid::Box tall{{0.0, 0.0}, {1.0, 3.0}};
    const auto tall_image = otfluid::render_diagram({}, tall, {}, {}, {}, def_of(90));
    CHECK(tall_image.width == 30);
    CHECK(tall_image.height == 90);

    const otfluid::Box sliver{{0.0, 0.0}, {1000.0, 1.0}};
    const auto sliver_image = otfluid::render_diagram({}, sliver, {}, {}, {}, def_of(64));
    CHECK(sliver_image.width == 64);
    CHECK(sliver_image.height == 1);

    CHECK_THROWS_AS(otfluid::render_diagram({}, wide_box, {}, {}, {}, def_of(0)), otfluid::Error);
    CHECK_THROWS_AS(otfluid::render_diagram({}, otfluid::Box{{1, 1}, {0, 2}}, {}, {}, {}, def_of(10)), otfluid::Error);
}

TEST_CASE("render: each fluid covers its area, edges and outline are drawn", "[render]") {
    const auto diagram = two_halves();
    const std::vector<int> fluid{0, 1};
    const auto image = otfluid::render_diagram(diagram, wide_box, two_sites, fluid, {}, def_of(200));
    REQUIRE(image.width == 200);
    REQUIRE(image.height == 100);
    const std::uint8_t left = Palette::fluid(0, Palette::shades / 2);
    const std::uint8_t right = Palette::fluid(1, Palette::shades / 2);
    const double half = 0.5 * 198 * 98;   // inside the outline
    CHECK_THAT(static_cast<double>(count(image, left)), WithinRel(half, 0.02));
    CHECK_THAT(static_cast<double>(count(image, right)), WithinRel(half, 0.02));
    CHECK(count(image, Palette::air) == 0);
    // The shared edge x = 1 is column 100, the outline is the border, and nothing else is either.
    CHECK(count(image, edge_of(0)) == 98);
    CHECK(count(image, Palette::box_outline) == 2 * 200 + 2 * 98);
    CHECK(at(image, 100, 50) == edge_of(0));
    CHECK(at(image, 0, 50) == Palette::box_outline);
    CHECK(at(image, 199, 99) == Palette::box_outline);
    CHECK(at(image, 50, 50) == left);
    CHECK(at(image, 150, 50) == right);

    const auto no_edges = otfluid::render_diagram(diagram, wide_box, two_sites, fluid, {}, def_of(200, false));
    CHECK(count(no_edges, edge_of(0)) == 0);
    CHECK(count(no_edges, left) + count(no_edges, right) == 198 * 98);
}

TEST_CASE("render: obstacles are drawn over the cells, each covering its own area", "[render]") {
    const auto diagram = two_halves();
    const std::vector<int> fluid{0, 1};
    otfluid::RenderDef def = def_of(200, false);
    // A block on the left half's floor and a disk in the right half (wide_box is [0, 2] × [0, 1], 100 px per unit).
    def.obstacles = {otfluid::Obstacle::rectangle(otfluid::Box{{0.2, 0.0}, {0.6, 0.3}}),
                     otfluid::Obstacle::disk({1.5, 0.5}, 0.2)};
    const auto image = otfluid::render_diagram(diagram, wide_box, two_sites, fluid, {}, def);
    const std::uint8_t left = Palette::fluid(0, Palette::shades / 2);
    const std::uint8_t right = Palette::fluid(1, Palette::shades / 2);
    // The block is 40 × 30 px less its bottom row under the outline; the disk π 20² px.
    const double block = 40.0 * 29.0;
    const double disk = std::numbers::pi * 20.0 * 20.0;
    CHECK_THAT(static_cast<double>(count(image, Palette::text)), WithinRel(block + disk, 0.03));
    CHECK_THAT(static_cast<double>(count(image, left)), WithinRel(0.5 * 198 * 98 - block, 0.02));
    CHECK_THAT(static_cast<double>(count(image, right)), WithinRel(0.5 * 198 * 98 - disk, 0.02));
    CHECK(at(image, 40, 90) == Palette::text);    // inside the block: x = 0.4, y = 0.095
    CHECK(at(image, 150, 50) == Palette::text);   // the disk's centre
    CHECK(at(image, 40, 50) == left);             // above the block
    // Without obstacles nothing is drawn in that colour.
    CHECK(count(otfluid::render_diagram(diagram, wide_box, two_sites, fluid, {}, def_of(200, false)), Palette::text) == 0);
}

TEST_CASE("render: an empty cell leaves air", "[render]") {
    auto diagram = two_halves();
    diagram.cells[1] = otfluid::Cell{};
    const auto image = otfluid::render_diagram(diagram, wide_box, two_sites, {}, {}, def_of(200));
    const double half = 0.5 * 198 * 98;   // inside the outline
    CHECK_THAT(static_cast<double>(count(image, Palette::air)), WithinRel(half, 0.02));
    CHECK_THAT(static_cast<double>(count(image, Palette::fluid(0, Palette::shades / 2))), WithinRel(half, 0.02));
    CHECK(at(image, 150, 50) == Palette::air);
    // The edge towards the missing cell still shows where the fluid ends.
    CHECK(at(image, 100, 50) == edge_of(0));
}

TEST_CASE("render: y points up", "[render]") {
    // Unit box split at y = 0.25: cell 0 below, cell 1 above.
    otfluid::PowerDiagram diagram;
    diagram.cells.push_back(
        cell_of({{{0, 0}, box_edge}, {{1, 0}, box_edge}, {{1, 0.25}, 1}, {{0, 0.25}, box_edge}}, 0.25));
    diagram.cells.push_back(
        cell_of({{{0, 0.25}, 0}, {{1, 0.25}, box_edge}, {{1, 1}, box_edge}, {{0, 1}, box_edge}}, 0.75));
    const std::vector<int> fluid{0, 1};
    const auto image = otfluid::render_diagram(diagram, otfluid::Box{}, {}, fluid, {}, def_of(100, false));
    CHECK(at(image, 50, 1) == Palette::fluid(1, Palette::shades / 2));
    CHECK(at(image, 50, 98) == Palette::fluid(0, Palette::shades / 2));
    CHECK(count(image, Palette::fluid(0, Palette::shades / 2)) == 98 * 24);
}

TEST_CASE("render: shades follow speed", "[render]") {
    const auto diagram = two_halves();
    const std::vector<double> speed{0.0, 2.0};
    auto def = def_of(100, false);
    def.shade_by_speed = true;
    def.max_speed = 1.0;
    const auto image = otfluid::render_diagram(diagram, wide_box, two_sites, {}, speed, def);
    CHECK(at(image, 25, 25) == Palette::fluid(0, 0));
    CHECK(at(image, 75, 25) == Palette::fluid(0, Palette::shades - 1));

    const std::vector<double> half_speed{0.5, 0.5};
    const auto mid = otfluid::render_diagram(diagram, wide_box, two_sites, {}, half_speed, def);
    CHECK(at(mid, 25, 25) == Palette::fluid(0, 8));   // round(0.5 · 15)

    def.shade_by_speed = false;
    const auto flat = otfluid::render_diagram(diagram, wide_box, two_sites, {}, speed, def);
    CHECK(at(flat, 75, 25) == Palette::fluid(0, Palette::shades / 2));
}

TEST_CASE("render: free-surface arcs are filled and outlined as circles", "[render]") {
    const Vec2 centre{0.5, 0.5};
    const double r = 0.25;
    const int size = 400;
    const double pixels_per_unit = size;

    SECTION("a whole disk: one vertex, one arc") {
        otfluid::PowerDiagram diagram;
        diagram.cells.push_back(cell_of({{{0.75, 0.5}, arc_edge}}, std::numbers::pi * r * r));
        const std::vector<Vec2> sites{centre};
        const auto image = otfluid::render_diagram(diagram, otfluid::Box{}, sites, {}, {}, def_of(size));
        const double disk = std::numbers::pi * r * r * pixels_per_unit * pixels_per_unit;
        const long inked = count(image, Palette::fluid(0, Palette::shades / 2)) + count(image, edge_of(0));
        CHECK_THAT(static_cast<double>(inked), WithinRel(disk, 0.01));
        // The circle's outline: about its circumference in pixels, give or take the diagonal steps.
        const double circumference = 2.0 * std::numbers::pi * r * pixels_per_unit;
        CHECK(count(image, edge_of(0)) > 0.8 * circumference);
        CHECK(count(image, edge_of(0)) < 1.2 * circumference);
        CHECK(at(image, 200, 200) == Palette::fluid(0, Palette::shades / 2));
        CHECK(at(image, 200, 60) == Palette::air);
    }

    SECTION("a lower half disk: an arc and a straight edge") {
        otfluid::PowerDiagram diagram;
        diagram.cells.push_back(cell_of({{{0.25, 0.5}, arc_edge}, {{0.75, 0.5}, 1}}, 0.5 * std::numbers::pi * r * r));
        diagram.cells.push_back(otfluid::Cell{});
        const std::vector<Vec2> sites{centre, {0.5, 0.9}};
        const auto image = otfluid::render_diagram(diagram, otfluid::Box{}, sites, {}, {}, def_of(size, false));
        const std::uint8_t fluid = Palette::fluid(0, Palette::shades / 2);
        const double half_disk = 0.5 * std::numbers::pi * r * r * pixels_per_unit * pixels_per_unit;
        CHECK_THAT(static_cast<double>(count(image, fluid)), WithinRel(half_disk, 0.01));
        // Nothing above the chord (y > 0.5 is row < 200), the bottom of the disk reached (y = 0.25: row 300).
        for (int row = 0; row < 200; ++row)
            for (int column = 0; column < size; ++column) REQUIRE(at(image, column, row) != fluid);
        CHECK(at(image, 200, 298) == fluid);
        CHECK(at(image, 200, 302) == Palette::air);
    }

    SECTION("an arc needs the sites") {
        otfluid::PowerDiagram diagram;
        diagram.cells.push_back(cell_of({{{0.75, 0.5}, arc_edge}}, 0.2));
        CHECK_THROWS_WITH(otfluid::render_diagram(diagram, otfluid::Box{}, {}, {}, {}, def_of(size)),
                          Contains("cell 0") && Contains("sites"));
    }
}

TEST_CASE("render: a grid of cells covers the box without gaps", "[render]") {
    // 32 x 32 square cells whose edges fall between pixel centres and on them.
    const int n = 32;
    otfluid::PowerDiagram diagram;
    std::vector<int> fluid;
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            const double x0 = static_cast<double>(i) / n, x1 = static_cast<double>(i + 1) / n;
            const double y0 = static_cast<double>(j) / n, y1 = static_cast<double>(j + 1) / n;
            diagram.cells.push_back(cell_of({{{x0, y0}, j > 0 ? (j - 1) * n + i : box_edge},
                                             {{x1, y0}, i < n - 1 ? j * n + i + 1 : box_edge},
                                             {{x1, y1}, j < n - 1 ? (j + 1) * n + i : box_edge},
                                             {{x0, y1}, i > 0 ? j * n + i - 1 : box_edge}},
                                            1.0 / (n * n)));
            fluid.push_back((i + j) % 2);
        }
    }
    for (const int size : {512, 509}) {
        const auto image = otfluid::render_diagram(diagram, otfluid::Box{}, {}, fluid, {}, def_of(size, false));
        CHECK(count(image, Palette::air) == 0);
        const auto with_edges = otfluid::render_diagram(diagram, otfluid::Box{}, {}, fluid, {}, def_of(size));
        CHECK(count(with_edges, Palette::air) == 0);
        CHECK(count(with_edges, edge_of(0)) > 0);
    }
}

TEST_CASE("render: per-cell inputs must match the cells", "[render]") {
    const auto diagram = two_halves();
    const std::vector<int> one_fluid{0};
    const std::vector<double> three_speeds{0, 0, 0};
    const std::vector<Vec2> one_site{{0, 0}};
    CHECK_THROWS_WITH(otfluid::render_diagram(diagram, wide_box, two_sites, one_fluid, {}, def_of(10)),
                      Contains("fluid"));
    CHECK_THROWS_WITH(otfluid::render_diagram(diagram, wide_box, two_sites, {}, three_speeds, def_of(10)),
                      Contains("speed"));
    CHECK_THROWS_WITH(otfluid::render_diagram(diagram, wide_box, one_site, {}, {}, def_of(10)), Contains("sites"));
}

TEST_CASE("write_png: RGB file that decodes to the palette colours", "[render]") {
    const fs::path folder = scratch_folder("png");
    const auto diagram = two_halves();
    const std::vector<int> fluid{2, 3};
    const auto image = otfluid::render_diagram(diagram, wide_box, two_sites, fluid, {}, def_of(64));
    const fs::path file = folder / "frame.png";
    otfluid::write_png(image, file);
    CHECK(!fs::exists(otfluid::temporary_path_for(file)));

    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_file(&png, file.c_str()) != 0);
    CHECK(png.width == 64);
    CHECK(png.height == 32);
    CHECK((png.format & PNG_FORMAT_FLAG_COLOR) != 0);
    CHECK((png.format & PNG_FORMAT_FLAG_ALPHA) == 0);
    png.format = PNG_FORMAT_RGB;
    std::vector<std::uint8_t> rgb(PNG_IMAGE_SIZE(png));
    REQUIRE(png_image_finish_read(&png, nullptr, rgb.data(), 0, nullptr) != 0);
    const auto colours = Palette::colours();
    long mismatches = 0;
    for (std::size_t k = 0; k < image.pixels.size(); ++k)
        if (std::memcmp(&rgb[3 * k], colours[image.pixels[k]].data(), 3) != 0) ++mismatches;
    CHECK(mismatches == 0);

    CHECK_THROWS_WITH(otfluid::write_png(image, folder / "missing" / "frame.png"), Contains("frame.png"));
    CHECK_THROWS_AS(otfluid::write_png(otfluid::Image{}, folder / "empty.png"), otfluid::Error);
}

TEST_CASE("gif delay: centiseconds per frame, at least 2", "[render]") {
    CHECK(otfluid::gif_delay_centiseconds(0.005, 4) == 2);
    CHECK(otfluid::gif_delay_centiseconds(0.002, 4) == 2);
    CHECK(otfluid::gif_delay_centiseconds(0.01, 4) == 4);
    CHECK(otfluid::gif_delay_centiseconds(0.05, 3) == 15);
    CHECK_THROWS_AS(otfluid::gif_delay_centiseconds(0.0, 4), otfluid::Error);
    CHECK_THROWS_AS(otfluid::gif_delay_centiseconds(0.01, 0), otfluid::Error);
}

TEST_CASE("GifWriter: looping GIF89a, one frame per add_frame, renamed into place by finish", "[render]") {
    const fs::path folder = scratch_folder("gif");
    const fs::path file = folder / "run.gif";
    const auto diagram = two_halves();
    const int delay = otfluid::gif_delay_centiseconds(0.005, 4);
    REQUIRE(delay == 2);

    std::vector<otfluid::Image> frames;
    for (int k = 0; k < 3; ++k) {
        const std::vector<int> fluid{k, k + 1};
        frames.push_back(otfluid::render_diagram(diagram, wide_box, two_sites, fluid, {}, def_of(80)));
    }
    {
        otfluid::GifWriter writer(file, 80, 40, delay);
        for (const auto& frame : frames) writer.add_frame(frame);
        CHECK(writer.frame_count() == 3);
        CHECK_THROWS_WITH(writer.add_frame(otfluid::Image{10, 10, std::vector<std::uint8_t>(100)}), Contains("run.gif"));
        CHECK(!fs::exists(file));
        CHECK(fs::exists(otfluid::temporary_path_for(file)));
        writer.finish();
        CHECK(fs::exists(file));
        CHECK(!fs::exists(otfluid::temporary_path_for(file)));
        writer.finish();
        CHECK_THROWS_AS(writer.add_frame(frames[0]), otfluid::Error);
    }

    char stamp[7] = {};
    std::ifstream(file, std::ios::binary).read(stamp, 6);
    CHECK(std::string(stamp) == "GIF89a");

    int error = 0;
    const std::unique_ptr<GifFileType, CloseDecoder> gif(DGifOpenFileName(file.c_str(), &error));
    REQUIRE(gif);
    REQUIRE(DGifSlurp(gif.get()) == GIF_OK);
    CHECK(gif->SWidth == 80);
    CHECK(gif->SHeight == 40);
    REQUIRE(gif->ImageCount == 3);
    REQUIRE(gif->SColorMap != nullptr);
    REQUIRE(gif->SColorMap->ColorCount == Palette::size);
    const auto colours = Palette::colours();
    for (int k = 0; k < Palette::size; ++k) {
        const GifColorType c = gif->SColorMap->Colors[k];
        CHECK(std::array<std::uint8_t, 3>{c.Red, c.Green, c.Blue} == colours[k]);
    }
    for (int k = 0; k < 3; ++k) {
        GraphicsControlBlock control{};
        REQUIRE(DGifSavedExtensionToGCB(gif.get(), k, &control) == GIF_OK);
        CHECK(control.DelayTime == 2);
        CHECK(control.TransparentColor == NO_TRANSPARENT_COLOR);
        const SavedImage& saved = gif->SavedImages[k];
        CHECK(saved.ImageDesc.Width == 80);
        CHECK(saved.ImageDesc.Height == 40);
        CHECK(std::equal(frames[k].pixels.begin(), frames[k].pixels.end(), saved.RasterBits));
    }

    // The NETSCAPE2.0 block (then its sub-block: id 1, loop count 0 = forever) comes before the first frame.
    const SavedImage& first = gif->SavedImages[0];
    bool loops = false;
    for (int b = 0; b + 1 < first.ExtensionBlockCount; ++b) {
        const ExtensionBlock& block = first.ExtensionBlocks[b];
        const ExtensionBlock& next = first.ExtensionBlocks[b + 1];
        if (block.Function == APPLICATION_EXT_FUNC_CODE && block.ByteCount == 11 &&
            std::memcmp(block.Bytes, "NETSCAPE2.0", 11) == 0 && next.Function == CONTINUE_EXT_FUNC_CODE &&
            next.ByteCount == 3)
            loops = next.Bytes[0] == 1 && next.Bytes[1] == 0 && next.Bytes[2] == 0;
    }
    CHECK(loops);
}

TEST_CASE("GifWriter: the destructor finishes the file", "[render]") {
    const fs::path folder = scratch_folder("gif_destructor");
    const fs::path file = folder / "partial.gif";
    const auto image = otfluid::render_diagram(two_halves(), wide_box, two_sites, {}, {}, def_of(40));
    {
        otfluid::GifWriter writer(file, image.width, image.height, 5);
        writer.add_frame(image);
    }
    CHECK(fs::exists(file));
    CHECK(!fs::exists(otfluid::temporary_path_for(file)));
    // The umask decides who may read it, as for the PNG frames (giflib alone would make it owner-only).
    otfluid::write_png(image, folder / "frame.png");
    CHECK(fs::status(file).permissions() == fs::status(folder / "frame.png").permissions());
    int error = 0;
    const std::unique_ptr<GifFileType, CloseDecoder> gif(DGifOpenFileName(file.c_str(), &error));
    REQUIRE(gif);
    REQUIRE(DGifSlurp(gif.get()) == GIF_OK);
    CHECK(gif->ImageCount == 1);

    CHECK_THROWS_WITH(otfluid::GifWriter(folder / "missing" / "x.gif", 10, 10, 2), Contains("x.gif"));
    CHECK_THROWS_AS(otfluid::GifWriter(folder / "bad.gif", 0, 10, 2), otfluid::Error);
}

namespace {

// Frames that differ from one to the next (the fluid index colours the cells), at 60 px.
std::vector<otfluid::Image> numbered_frames(int count) {
    std::vector<otfluid::Image> frames;
    for (int k = 0; k < count; ++k) {
        otfluid::RenderDef def = def_of(60);
        def.label = "step " + std::to_string(k);
        const std::vector<int> fluid{k % 5, (k + 2) % 5};
        frames.push_back(otfluid::render_diagram(two_halves(), wide_box, two_sites, fluid, {}, def));
    }
    return frames;
}

}  // namespace

TEST_CASE("GifWriter: each frame is on disk when add_frame returns", "[render]") {
    const fs::path folder = scratch_folder("gif_flushed");
    const fs::path file = folder / "live.gif";
    const std::vector<otfluid::Image> frames = numbered_frames(3);
    otfluid::GifWriter writer(file, frames[0].width, frames[0].height, 4);
    CHECK(otfluid::gif_complete_frames(otfluid::temporary_path_for(file)) == 0);
    for (int k = 0; k < 3; ++k) {
        writer.add_frame(frames[k]);
        // What a writer killed now would leave: every frame added so far, complete.
        CHECK(otfluid::gif_complete_frames(otfluid::temporary_path_for(file)) == k + 1);
    }
    writer.finish();
    CHECK(otfluid::gif_complete_frames(file) == 3);
}

TEST_CASE("GifWriter: an animation continued from an earlier file is byte for byte the uninterrupted one", "[render]") {
    const fs::path folder = scratch_folder("gif_continue");
    const std::vector<otfluid::Image> frames = numbered_frames(6);
    const int width = frames[0].width;
    const int height = frames[0].height;
    {
        otfluid::GifWriter whole(folder / "whole.gif", width, height, 3);
        for (const auto& frame : frames) whole.add_frame(frame);
    }
    const std::string expected = read_text(folder / "whole.gif");
    CHECK(otfluid::gif_complete_frames(folder / "whole.gif") == 6);

    // From a finished file with more frames than needed (a run that went further, or ended with an extra
    // frame of its final state), and from files cut off anywhere (a killed writer): the complete frames count.
    for (int keep = 0; keep <= 6; ++keep) {
        INFO("keep " << keep);
        const fs::path continued = folder / "continued.gif";
        {
            otfluid::GifWriter writer(continued, width, height, 3, {folder / "whole.gif", keep});
            CHECK(writer.frame_count() == keep);
            for (int k = keep; k < 6; ++k) writer.add_frame(frames[k]);
        }
        CHECK(read_text(continued) == expected);
    }
    for (const std::size_t cut : {expected.size() / 2, expected.size() - 1, std::size_t{900}}) {
        INFO("cut at " << cut);
        write_text(folder / "cut.gif", expected.substr(0, cut));
        const int complete = otfluid::gif_complete_frames(folder / "cut.gif");
        if (cut == expected.size() - 1) CHECK(complete == 6);   // only the trailer is missing
        else CHECK(complete < 6);
        {
            otfluid::GifWriter writer(folder / "continued.gif", width, height, 3, {folder / "cut.gif", complete});
            for (int k = complete; k < 6; ++k) writer.add_frame(frames[k]);
        }
        CHECK(read_text(folder / "continued.gif") == expected);
        CHECK_THROWS_WITH(otfluid::GifWriter(folder / "more.gif", width, height, 3, {folder / "cut.gif", complete + 1}),
                          Contains("cut.gif") && Contains("complete frames"));
        CHECK_FALSE(fs::exists(otfluid::temporary_path_for(folder / "more.gif")));
    }
    // Another frame delay or size is another header: refused, nothing left behind.
    CHECK_THROWS_WITH(otfluid::GifWriter(folder / "other.gif", width, height, 4, {folder / "whole.gif", 2}),
                      Contains("another image size, palette or frame delay"));
    CHECK_THROWS_WITH(otfluid::GifWriter(folder / "other.gif", width + 1, height, 3, {folder / "whole.gif", 2}),
                      Contains("another image size"));
    write_text(folder / "not.gif", "PNG\n");
    CHECK_THROWS_WITH(otfluid::GifWriter(folder / "other.gif", width, height, 3, {folder / "not.gif", 0}),
                      Contains("not a GIF"));
    CHECK_THROWS_WITH(otfluid::gif_complete_frames(folder / "missing.gif"), Contains("missing.gif"));
    CHECK_FALSE(fs::exists(folder / "other.gif"));
    CHECK_FALSE(fs::exists(otfluid::temporary_path_for(folder / "other.gif")));
}

TEST_CASE("GifWriter: after a failed write, finish reports it and leaves no file", "[render]") {
    const fs::path folder = scratch_folder("gif_failed");
    const fs::path file = folder / "lost.gif";
    const std::vector<otfluid::Image> frames = numbered_frames(2);
    otfluid::GifWriter writer(file, frames[0].width, frames[0].height, 4);
    writer.add_frame(frames[0]);
    // A full disk, as a file size limit just above what is written (SIGXFSZ ignored: the write fails).
    rlimit saved{};
    REQUIRE(::getrlimit(RLIMIT_FSIZE, &saved) == 0);
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = saved;
    small.rlim_cur = static_cast<rlim_t>(fs::file_size(otfluid::temporary_path_for(file)) + 64);
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &small) == 0);
    CHECK_THROWS_WITH(writer.add_frame(frames[1]), Contains("lost.gif") && Contains("failed"));
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &saved) == 0);
    std::signal(SIGXFSZ, previous);
    CHECK_THROWS_WITH(writer.finish(), Contains("lost.gif") && Contains("abandoned"));
    CHECK_FALSE(fs::exists(file));
    CHECK_FALSE(fs::exists(otfluid::temporary_path_for(file)));
}

TEST_CASE("render: a label is drawn in the top-left corner on a white ground", "[render]") {
    const auto diagram = two_halves();
    otfluid::RenderDef def = def_of(512, false);
    const auto plain = otfluid::render_diagram(diagram, wide_box, two_sites, {}, {}, def);
    CHECK(count(plain, Palette::text) == 0);
    def.label = "t = 0.25 s   step 100";
    const auto labelled = otfluid::render_diagram(diagram, wide_box, two_sites, {}, {}, def);
    const long ink = count(labelled, Palette::text);
    CHECK(ink > 100);
    // At 512 px the font is scaled ×2: 21 characters of 6 × 2 pixels each, 7 × 2 rows, 4 pixels of margin.
    for (int row = 0; row < labelled.height; ++row)
        for (int column = 0; column < labelled.width; ++column)
            if (at(labelled, column, row) == Palette::text) {
                CHECK(row < 4 + 14);
                CHECK(column < 4 + 21 * 12);
            }
    // The ground behind the text is air-white, and nothing outside the label's box changed.
    CHECK(at(labelled, 2, 2) == Palette::air);
    CHECK(at(labelled, 400, 100) == at(plain, 400, 100));
}

TEST_CASE("render: style surface outlines the union of the cells, not the cells", "[render]") {
    // Two overlapping disks of radius 0.15 at x = 0.4 and 0.6: their shared chord x = 0.5 is inside the union.
    const std::vector<Vec2> sites{{0.4, 0.5}, {0.6, 0.5}};
    const double r = 0.15;
    const std::vector<double> weights(2, r * r);
    otfluid::DiagramDef def;
    def.air_weight = 0.0;
    const otfluid::PowerDiagram diagram = otfluid::compute_power_diagram(sites, weights, def);
    const int size = 400;
    otfluid::RenderDef cells = def_of(size);
    otfluid::RenderDef surface = cells;
    surface.style = otfluid::RenderStyle::surface;
    const auto drawn_cells = otfluid::render_diagram(diagram, otfluid::Box{}, sites, {}, {}, cells);
    const auto drawn_surface = otfluid::render_diagram(diagram, otfluid::Box{}, sites, {}, {}, surface);
    const std::uint8_t fluid = Palette::fluid(0, Palette::shades / 2);
    // The chord (column 200, rows 200 ± 0.11 · 400) is an edge in one and fluid in the other.
    for (int row = 170; row <= 230; ++row) {
        CHECK(at(drawn_cells, 200, row) == edge_of(0));
        CHECK(at(drawn_surface, 200, row) == fluid);
    }
    // The outline is the union's perimeter: each disk's circle but the arc inside the other disk.
    const double overlap = std::acos(0.1 / r);
    const double perimeter = 2.0 * r * (2.0 * std::numbers::pi - 2.0 * overlap) * size;
    CHECK(count(drawn_surface, edge_of(0)) > 0.8 * perimeter);
    CHECK(count(drawn_surface, edge_of(0)) < 1.2 * perimeter);
    CHECK(count(drawn_surface, edge_of(0)) < count(drawn_cells, edge_of(0)));
    // Both fill the same union.
    CHECK(count(drawn_surface, Palette::air) == count(drawn_cells, Palette::air));
    CHECK(at(drawn_surface, 200, 100) == Palette::air);
}

TEST_CASE("render: a diagram without its boundaries is refused, not drawn blank", "[render]") {
    const std::vector<Vec2> sites = otfluid::test::random_sites(30, 4);
    const std::vector<double> zero(sites.size(), 0.0);
    otfluid::DiagramDef def;
    def.keep_boundaries = false;
    const otfluid::PowerDiagram bare = otfluid::compute_power_diagram(sites, zero, def);
    CHECK_THROWS_WITH(otfluid::render_diagram(bare, otfluid::Box{}, sites, {}, {}, def_of(64)),
                      Contains("cell 0") && Contains("keep_boundaries"));
    def.keep_boundaries = true;
    const auto image = otfluid::render_diagram(otfluid::compute_power_diagram(sites, zero, def), otfluid::Box{}, sites, {}, {}, def_of(64));
    CHECK(count(image, Palette::air) == 0);
}

TEST_CASE("output.render: read, written and refused by name", "[render]") {
    const std::string drop = "[[fluid]]\nregion = [{ shape = \"disk\", centre = [0.5, 0.5], radius = 0.2 }]\n";
    const otfluid::SceneDef plain = otfluid::parse_scene(drop, "plain.toml");
    CHECK(plain.output.render == otfluid::RenderStyle::cells);
    const otfluid::SceneDef surface = otfluid::parse_scene("[output]\nrender = \"surface\"\n" + drop, "surface.toml");
    CHECK(surface.output.render == otfluid::RenderStyle::surface);
    CHECK_THAT(otfluid::to_toml(surface), Contains("render = \"surface\""));
    CHECK(otfluid::parse_scene(otfluid::to_toml(surface), "again.toml") == surface);
    CHECK_THROWS_WITH(otfluid::parse_scene("[output]\nrender = \"outline\"\n" + drop, "bad.toml"),
                      Contains("bad.toml") && Contains("output.render") && Contains("outline"));
}
