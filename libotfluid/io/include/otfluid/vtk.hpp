// ParaView (VTK) output: the cells of a diagram as VTK XML PolyData (.vtp), one polygon per non-empty cell (cut by obstacles: several)
// with its free-surface arcs sampled, and per-cell fields; the particles as a point cloud (.vtp of vertices
// with per-point fields); and the .pvd collection that makes a time series of them. Data in ASCII or, for
// smaller files that load without parsing, appended raw binary. Format: docs/output-formats.md,
// "VTK (ParaView)".
#pragma once

#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "otfluid/names.hpp"
#include "otfluid/power_diagram.hpp"

namespace otfluid {

// How the data arrays are written: ASCII (doubles in shortest round-trip form, inside the XML), or
// appended raw binary (little-endian, each array a UInt64 byte count and its bytes, after the XML; the
// same doubles bit for bit). No compression: zlib is no direct dependency of otfluid.
enum class VtkEncoding { ascii, binary };
inline constexpr std::array<EnumName<VtkEncoding>, 2> vtk_encoding_names{
    {{VtkEncoding::ascii, "ascii"}, {VtkEncoding::binary, "binary"}}};
constexpr std::span<const EnumName<VtkEncoding>> names_of(VtkEncoding) { return vtk_encoding_names; }
constexpr std::string_view kind_of(VtkEncoding) { return "VTK encoding"; }

// What each cell carries besides its polygon. Every span has one entry per cell of the diagram, or is empty
// (that field is not written).
struct VtkCellFields {
    std::span<const int> fluid;
    std::span<const double> weight;
    std::span<const double> pressure;
    std::span<const Vec2> velocity;
    std::span<const Obstacle> obstacles;   // those the diagram was cut by: each cell's polygon is cut to match
};

// The diagram's non-empty cells as a .vtp document: one polygon per cell, arcs sampled (cell_outline.hpp),
// several convex polygons for a cell that an obstacle cuts. Each cell's boundary must have been kept
// (DiagramDef::keep_boundaries); `sites` (one per cell) are the centres of its arcs. Cell data, per polygon:
// `particle` (the cell's index), `area` (the whole cell's), and the fields given. Throws otfluid::Error on
// mismatched sizes or a non-empty cell without a boundary.
std::string vtk_polydata(const PowerDiagram& diagram, std::span<const Vec2> sites, const VtkCellFields& fields,
                         VtkEncoding encoding = VtkEncoding::ascii);

// Writes it atomically. Throws otfluid::Error.
void write_vtk_polydata(const std::filesystem::path& file, const PowerDiagram& diagram, std::span<const Vec2> sites,
                        const VtkCellFields& fields, VtkEncoding encoding = VtkEncoding::ascii);

// What each particle carries in a point cloud; each span has one entry per particle, or is empty.
struct VtkPointFields {
    std::span<const int> fluid;
    std::span<const double> pressure;
    std::span<const Vec2> velocity;
};

// The particles as a .vtp point cloud: one point and one vertex cell per particle, point data `particle`
// and the fields given. Throws otfluid::Error on mismatched sizes.
std::string vtk_points(std::span<const Vec2> positions, const VtkPointFields& fields, VtkEncoding encoding);
void write_vtk_points(const std::filesystem::path& file, std::span<const Vec2> positions, const VtkPointFields& fields,
                      VtkEncoding encoding);

// One file of a .pvd time series: its time and its path relative to the .pvd.
struct VtkTimeStep {
    double time = 0.0;
    std::string file;
};

// The .pvd collection of `steps`, in order.
std::string vtk_collection(std::span<const VtkTimeStep> steps);

}  // namespace otfluid
