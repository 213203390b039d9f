// otfluid-validate: runs the reference cases of docs/validation.md and writes their CSV tables.
//   otfluid-validate all --out apps/otfluid-validate/results
//   otfluid-validate rayleigh-taylor --quick --out /tmp/v
// apps/otfluid-validate/run_validation.sh runs every case and then plot.py (charts and the report).
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>

#include "otfluid/error.hpp"
#include "validate.hpp"

int main(int argc, char** argv) {
    using namespace otfluid_validate;
    const std::map<std::string, std::function<void(const CaseOptions&)>> cases{
        {"free-fall", case_free_fall},       {"hydrostatic", case_hydrostatic},
        {"taylor-green", case_taylor_green}, {"rayleigh-taylor", case_rayleigh_taylor},
        {"elliptical-drop", case_elliptical_drop}, {"dam-break", case_dam_break},
        {"stability", case_stability},       {"air-remedy", case_air_remedy},
        {"ghost-air", case_ghost_air},
        {"archimedes", case_archimedes},
        {"sloshing", case_sloshing},
        {"surface-tension", case_surface_tension},
        {"capillary-waves", case_capillary_waves},
        {"pressurised-drop", case_pressurised_drop}, {"rotating-disk", case_rotating_disk},
    };
    CLI::App app{"otfluid-validate: the reference cases of docs/validation.md, as CSV tables", "otfluid-validate"};
    std::vector<std::string> names;
    std::string out = "validation-results";
    bool quick = false;
    std::string choices = "all";
    for (const auto& [name, run] : cases) choices += ", " + name;
    app.add_option("cases", names, "Cases to run (" + choices + ")")->required();
    app.add_option("--out", out, "Folder for the tables")->capture_default_str();
    app.add_flag("--quick", quick, "Smallest sizes only (a smoke test)");
    CLI11_PARSE(app, argc, argv);
    try {
        CaseOptions options{out, quick};
        std::filesystem::create_directories(options.out);
        std::vector<std::string> chosen;
        for (const std::string& name : names) {
            if (name == "all") {
                for (const auto& [n, run] : cases) chosen.push_back(n);
            } else if (cases.count(name) == 0) {
                std::cerr << "otfluid-validate: unknown case " << name << " (cases: " << choices << ")\n";
                return 2;
            } else {
                chosen.push_back(name);
            }
        }
        for (const std::string& name : chosen) cases.at(name)(options);
    } catch (const std::exception& e) {
        std::cerr << "otfluid-validate: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
