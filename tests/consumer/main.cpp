// The consumer test's program: includes only the umbrella header of the installed package, builds one
// power diagram and exits 0 exactly when the cells tile the box (their areas sum to 1).
#include <otfluid/otfluid.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

int main() {
    try {
        const std::vector<otfluid::Vec2> sites{{0.2, 0.3}, {0.7, 0.2}, {0.5, 0.8}, {0.4, 0.5}, {0.9, 0.9}};
        const std::vector<double> weights{0.0, 0.01, 0.02, 0.0, 0.005};
        const otfluid::PowerDiagram diagram = otfluid::compute_power_diagram(sites, weights);
        const double total = diagram.fluid_area();
        std::printf("otfluid consumer: %zu cells, areas sum to %.17g\n", diagram.cells.size(), total);
        return diagram.cells.size() == sites.size() && std::abs(total - 1.0) <= 1e-12 ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "otfluid consumer: %s\n", e.what());
        return 2;
    }
}
