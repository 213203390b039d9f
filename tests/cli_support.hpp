// Shared by the tests of otfluid-run (test_cli.cpp, test_cli_robustness.cpp): running the binary and reading
// back what it writes (CSV, metrics with their text column, PNG with libpng, GIF with giflib).
#pragma once

#include <gif_lib.h>
#include <png.h>
#include <sys/wait.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <catch2/catch.hpp>

#include "otfluid/format.hpp"
#include "support.hpp"

namespace otfluid::test::cli {

namespace fs = std::filesystem;

inline fs::path scratch_folder(const std::string& name) { return otfluid::test::scratch_folder("cli", name); }

#ifdef OTFLUID_RUN_EXE

struct Outcome {
    int code = -1;
    std::string out;
    std::string err;
};

// Runs otfluid-run with `arguments` (already shell-quoted where needed) from `folder`, stdout and stderr
// captured in files beside it.
inline Outcome run_app(const fs::path& folder, const std::string& arguments) {
    const fs::path out = folder / "_stdout.txt";
    const fs::path err = folder / "_stderr.txt";
    const std::string command = "cd '" + folder.string() + "' && '" OTFLUID_RUN_EXE "' " + arguments + " > '" +
                                out.string() + "' 2> '" + err.string() + "'";
    const int status = std::system(command.c_str());
    Outcome outcome;
    if (WIFEXITED(status)) outcome.code = WEXITSTATUS(status);
    outcome.out = read_text(out);
    outcome.err = read_text(err);
    INFO("otfluid-run " << arguments << "\nstdout: " << outcome.out << "\nstderr: " << outcome.err);
    return outcome;
}

// n random sites in the unit box, written as x,y in shortest round-trip form.
inline std::vector<otfluid::Vec2> write_sites(const fs::path& file, std::size_t n, std::uint64_t seed) {
    const std::vector<otfluid::Vec2> sites = otfluid::test::random_sites(n, seed);
    std::string text = "x,y\n";
    for (const otfluid::Vec2& p : sites) text += otfluid::format_double(p.x) + "," + otfluid::format_double(p.y) + "\n";
    write_text(file, text);
    return sites;
}

inline std::vector<std::string> split(const std::string& line, char separator) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, separator);) cells.push_back(cell);
    return cells;
}

inline std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines = split(text, '\n');
    while (!lines.empty() && lines.back().empty()) lines.pop_back();
    return lines;
}

// metrics.csv: its header and rows, every cell a finite number except `solver` (newton / lbfgs).
struct Metrics {
    std::vector<std::string> columns;
    std::vector<std::vector<std::string>> rows;

    double number(std::size_t row, const std::string& column) const {
        const auto at = std::find(columns.begin(), columns.end(), column);
        REQUIRE(at != columns.end());
        const std::string& cell = rows[row][static_cast<std::size_t>(at - columns.begin())];
        double value = 0.0;
        const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
        REQUIRE((error == std::errc{} && end == cell.data() + cell.size()));
        return value;
    }
};

inline Metrics read_metrics(const fs::path& file) {
    const std::vector<std::string> lines = lines_of(read_text(file));
    REQUIRE_FALSE(lines.empty());
    Metrics metrics;
    metrics.columns = split(lines[0], ',');
    for (std::size_t k = 1; k < lines.size(); ++k) {
        metrics.rows.push_back(split(lines[k], ','));
        REQUIRE(metrics.rows.back().size() == metrics.columns.size());
    }
    for (std::size_t r = 0; r < metrics.rows.size(); ++r)
        for (const std::string& column : metrics.columns) {
            if (column == "solver") continue;
            const double value = metrics.number(r, column);
            REQUIRE(std::isfinite(value));
        }
    return metrics;
}

// The file without the columns whose names end in _ms (timings differ from run to run).
inline std::string without_timings(const std::string& text) {
    const std::vector<std::string> lines = lines_of(text);
    const std::vector<std::string> header = split(lines.at(0), ',');
    std::string out;
    for (const std::string& line : lines) {
        const std::vector<std::string> cells = split(line, ',');
        REQUIRE(cells.size() == header.size());
        for (std::size_t c = 0; c < cells.size(); ++c)
            if (header[c].size() < 3 || header[c].substr(header[c].size() - 3) != "_ms") out += cells[c] + ",";
        out += "\n";
    }
    return out;
}

struct PngSize {
    unsigned width = 0;
    unsigned height = 0;
};

inline PngSize decode_png(const fs::path& file) {
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    REQUIRE(png_image_begin_read_from_file(&png, file.c_str()) != 0);
    png.format = PNG_FORMAT_RGB;
    std::vector<png_byte> pixels(PNG_IMAGE_SIZE(png));
    REQUIRE(png_image_finish_read(&png, nullptr, pixels.data(), 0, nullptr) != 0);
    return {png.width, png.height};
}

struct CloseDecoder {
    void operator()(GifFileType* gif) const {
        int ignored = 0;
        DGifCloseFile(gif, &ignored);
    }
};

struct GifContents {
    int frames = 0;
    int width = 0;
    int height = 0;
    std::vector<int> delays;
};

inline GifContents decode_gif(const fs::path& file) {
    int error = 0;
    const std::unique_ptr<GifFileType, CloseDecoder> gif(DGifOpenFileName(file.c_str(), &error));
    REQUIRE(gif != nullptr);
    REQUIRE(DGifSlurp(gif.get()) == GIF_OK);
    GifContents contents;
    contents.frames = gif->ImageCount;
    contents.width = gif->SWidth;
    contents.height = gif->SHeight;
    for (int k = 0; k < gif->ImageCount; ++k) {
        GraphicsControlBlock control{};
        REQUIRE(DGifSavedExtensionToGCB(gif.get(), k, &control) == GIF_OK);
        contents.delays.push_back(control.DelayTime);
    }
    return contents;
}

// Every regular file under `folder`, relative paths, sorted.
inline std::vector<std::string> files_under(const fs::path& folder) {
    std::vector<std::string> files;
    for (const auto& entry : fs::recursive_directory_iterator(folder))
        if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), folder).generic_string());
    std::sort(files.begin(), files.end());
    return files;
}

// No number written as nan or inf (the failure message in summary.json is prose, but it has no such token).
inline bool has_non_finite_token(const std::string& text) {
    static const std::regex token(R"((^|[^A-Za-z_])[-+]?(nan|inf)([^A-Za-z_]|$))", std::regex::icase);
    return std::regex_search(text, token);
}

inline const std::string small_drop = "--preset drop --set fluid.0.particles=150 --quiet";

#endif  // OTFLUID_RUN_EXE


}  // namespace otfluid::test::cli
