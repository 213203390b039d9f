// VTK XML PolyData and .pvd collections (vtk.hpp). A cell's polygons are its outline (cell_outline.hpp):
// straight pieces and sampled arcs, cut to the fluid domain where obstacles meet it.
#include "otfluid/vtk.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <type_traits>
#include <vector>
#include <string>
#include <string_view>

#include "otfluid/cell_outline.hpp"
#include "otfluid/error.hpp"
#include "otfluid/files.hpp"
#include "otfluid/format.hpp"

namespace otfluid {

namespace {

template <class T>
void check_size(std::span<const T> values, std::size_t cells, const char* what) {
    if (!values.empty() && values.size() != cells)
        throw Error(std::string("VTK output: ") + what + " has " + std::to_string(values.size()) + " entries for " +
                    count_text(static_cast<long>(cells), "cell"));
}

// `text` as an XML attribute value, quotes included.
std::string xml_attribute(std::string_view text) {
    std::string out = "\"";
    for (const char c : text) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out + "\"";
}

// The data arrays of one VTK file: written into the XML as ASCII, or appended after it as raw binary, each
// block a UInt64 byte count and the values' bytes, its offset counted from the '_' that opens the data.
class DataArrays {
public:
    explicit DataArrays(VtkEncoding encoding) : encoding_(encoding) {}

    // One array of `components` values per entry; T is double (Float64), std::int64_t or std::int32_t.
    template <class T>
    void add(std::string& out, const char* name, int components, const std::vector<T>& values) {
        out += "        <DataArray type=\"";
        out += type_name<T>();
        out += "\" Name=\"";
        out += name;
        out += "\" NumberOfComponents=\"" + std::to_string(components) + "\" format=\"";
        if (encoding_ == VtkEncoding::ascii) {
            out += "ascii\">";
            for (const T v : values) {
                if constexpr (std::is_floating_point_v<T>) out += format_double(v);
                else out += std::to_string(v);
                out += ' ';
            }
            out += "</DataArray>\n";
            return;
        }
        out += "appended\" offset=\"" + std::to_string(appended_.size()) + "\"/>\n";
        const std::uint64_t bytes = values.size() * sizeof(T);
        appended_.append(reinterpret_cast<const char*>(&bytes), sizeof bytes);
        appended_.append(reinterpret_cast<const char*>(values.data()), bytes);
    }

    // The end of the file: the appended data, if any, then the closing tag.
    void finish(std::string& out) const {
        if (encoding_ == VtkEncoding::binary) {
            out += "  <AppendedData encoding=\"raw\">\n   _";
            out += appended_;
            out += "\n  </AppendedData>\n";
        }
        out += "</VTKFile>\n";
    }

private:
    static_assert(std::endian::native == std::endian::little, "the binary VTK files say byte_order=\"LittleEndian\"");
    template <class T>
    static const char* type_name() {
        if constexpr (std::is_same_v<T, double>) return "Float64";
        else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
        else return "Int32";
    }
    VtkEncoding encoding_;
    std::string appended_;
};

// (x, y, 0) for each point, as VTK's three components.
std::vector<double> three_components(std::span<const Vec2> points) {
    std::vector<double> values;
    values.reserve(3 * points.size());
    for (const Vec2 p : points) values.insert(values.end(), {p.x, p.y, 0.0});
    return values;
}

// from, from + 1, …: n indices.
std::vector<std::int64_t> counting(std::size_t n, std::int64_t from) {
    std::vector<std::int64_t> values(n);
    for (std::size_t k = 0; k < n; ++k) values[k] = from + static_cast<std::int64_t>(k);
    return values;
}

template <class T, class Index>
std::vector<T> picked(std::span<const T> values, const std::vector<Index>& which) {
    std::vector<T> out;
    out.reserve(which.size());
    for (const Index i : which) out.push_back(values[static_cast<std::size_t>(i)]);
    return out;
}

const char* file_header =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    "  <PolyData>\n";

}  // namespace

std::string vtk_polydata(const PowerDiagram& diagram, std::span<const Vec2> sites, const VtkCellFields& fields,
                         VtkEncoding encoding) {
    const std::size_t n = diagram.cells.size();
    check_size(sites, n, "sites");
    check_size(fields.fluid, n, "fluid");
    check_size(fields.weight, n, "weight");
    check_size(fields.pressure, n, "pressure");
    check_size(fields.velocity, n, "velocity");
    if (sites.size() != n) throw Error("VTK output: the sites are needed (arcs are centred on them)");

    std::vector<Vec2> points;
    std::vector<std::int64_t> offsets;   // end of each polygon in `points`
    std::vector<std::int64_t> cells;     // the particle index of each polygon
    for (std::size_t i = 0; i < n; ++i) {
        const Cell& cell = diagram.cells[i];
        if (cell.empty()) continue;
        if (cell.boundary.empty())
            throw Error("VTK output: cell " + std::to_string(i) + " has no boundary (build the diagram with keep_boundaries)");
        for (const std::vector<Vec2>& piece : outline_outside_obstacles(cell_outline(cell, sites[i]), fields.obstacles)) {
            points.insert(points.end(), piece.begin(), piece.end());
            offsets.push_back(static_cast<std::int64_t>(points.size()));
            cells.push_back(static_cast<std::int64_t>(i));
        }
    }

    DataArrays arrays(encoding);
    std::string out = file_header;
    out += "    <Piece NumberOfPoints=\"" + std::to_string(points.size()) +
           "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
           std::to_string(cells.size()) + "\">\n";
    out += "      <Points>\n";
    arrays.add(out, "Points", 3, three_components(points));
    out += "      </Points>\n      <Polys>\n";
    arrays.add(out, "connectivity", 1, counting(points.size(), 0));
    arrays.add(out, "offsets", 1, offsets);
    out += "      </Polys>\n      <CellData Scalars=\"";
    out += fields.fluid.empty() ? "area" : "fluid";
    out += "\">\n";
    arrays.add(out, "particle", 1, cells);
    std::vector<double> areas;
    for (const std::int64_t i : cells) areas.push_back(diagram.cells[static_cast<std::size_t>(i)].area);
    arrays.add(out, "area", 1, areas);
    if (!fields.fluid.empty()) {
        const std::vector<int> fluid = picked(fields.fluid, cells);
        arrays.add(out, "fluid", 1, std::vector<std::int32_t>(fluid.begin(), fluid.end()));
    }
    if (!fields.weight.empty()) arrays.add(out, "weight", 1, picked(fields.weight, cells));
    if (!fields.pressure.empty()) arrays.add(out, "pressure", 1, picked(fields.pressure, cells));
    if (!fields.velocity.empty()) arrays.add(out, "velocity", 3, three_components(picked(fields.velocity, cells)));
    out += "      </CellData>\n    </Piece>\n  </PolyData>\n";
    arrays.finish(out);
    return out;
}

std::string vtk_points(std::span<const Vec2> positions, const VtkPointFields& fields, VtkEncoding encoding) {
    const std::size_t n = positions.size();
    check_size(fields.fluid, n, "fluid");
    check_size(fields.pressure, n, "pressure");
    check_size(fields.velocity, n, "velocity");
    DataArrays arrays(encoding);
    std::string out = file_header;
    out += "    <Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfVerts=\"" + std::to_string(n) +
           "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
    out += "      <Points>\n";
    arrays.add(out, "Points", 3, three_components(positions));
    out += "      </Points>\n      <Verts>\n";
    const std::vector<std::int64_t> index = counting(n, 0);
    arrays.add(out, "connectivity", 1, index);
    arrays.add(out, "offsets", 1, counting(n, 1));   // one vertex per cell
    out += "      </Verts>\n      <PointData Scalars=\"";
    out += fields.fluid.empty() ? "particle" : "fluid";
    out += "\">\n";
    arrays.add(out, "particle", 1, index);
    if (!fields.fluid.empty()) arrays.add(out, "fluid", 1, std::vector<std::int32_t>(fields.fluid.begin(), fields.fluid.end()));
    if (!fields.pressure.empty()) arrays.add(out, "pressure", 1, std::vector<double>(fields.pressure.begin(), fields.pressure.end()));
    if (!fields.velocity.empty()) arrays.add(out, "velocity", 3, three_components(fields.velocity));
    out += "      </PointData>\n    </Piece>\n  </PolyData>\n";
    arrays.finish(out);
    return out;
}

void write_vtk_points(const std::filesystem::path& file, std::span<const Vec2> positions, const VtkPointFields& fields,
                      VtkEncoding encoding) {
    write_file_atomically(file, vtk_points(positions, fields, encoding));
}

void write_vtk_polydata(const std::filesystem::path& file, const PowerDiagram& diagram, std::span<const Vec2> sites,
                        const VtkCellFields& fields, VtkEncoding encoding) {
    write_file_atomically(file, vtk_polydata(diagram, sites, fields, encoding));
}

std::string vtk_collection(std::span<const VtkTimeStep> steps) {
    std::string out = "<?xml version=\"1.0\"?>\n"
                      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
                      "  <Collection>\n";
    for (const VtkTimeStep& step : steps)
        out += "    <DataSet timestep=\"" + format_double(step.time) + "\" group=\"\" part=\"0\" file=" +
               xml_attribute(step.file) + "/>\n";
    out += "  </Collection>\n</VTKFile>\n";
    return out;
}

}  // namespace otfluid
