// The README's first program, part 1: the power diagram of four weighted sites in the unit square.
#include <cstdio>
#include <otfluid/otfluid.hpp>

int main() {
    const std::vector<otfluid::Vec2> sites{{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}};
    const std::vector<double> weights{0.0, 0.02, 0.0, -0.02};      // larger weight, larger cell
    const otfluid::PowerDiagram diagram = otfluid::compute_power_diagram(sites, weights);
    for (std::size_t i = 0; i < sites.size(); ++i) {
        const otfluid::Cell& cell = diagram.cells[i];
        std::printf("cell %zu: area %.4f, centroid (%.4f, %.4f)\n", i, cell.area, cell.centroid.x, cell.centroid.y);
    }
    return diagram.fluid_area() > 0.999999 ? 0 : 1;                 // the cells tile the box
}
