// otfluid-run against what goes wrong around it: runs that stop before their end (SIGINT and SIGTERM to a
// child process, SIGKILL at any moment, really and simulated by cutting a finished run's files the way a
// kill leaves them), `--resume` to the files of the uninterrupted run, folders that cannot be resumed,
// checks on output folders, failures of the output itself (a full disk, a folder removed mid-run), and the
// hostile inputs of the issue 11 audit, each refused with exit code 2.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "cli_support.hpp"
#include "otfluid/error.hpp"
#include "otfluid/render.hpp"
#include "otfluid/scene.hpp"
#include "otfluid/state_io.hpp"
#include "support.hpp"

#ifdef OTFLUID_RUN_EXE

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using namespace otfluid::test::cli;
using otfluid::test::read_text;
using otfluid::test::write_text;

namespace {

// A run long enough to be signalled while it goes on; the tests resume it to a few steps past where it
// stopped.
const std::string small_run = "--preset drop --set fluid.0.particles=120 --frame-every 3 --dump-every 10 --image-size 48";

std::vector<std::string> words(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string word; in >> word;) out.push_back(word);
    return out;
}

// otfluid-run started in `folder` with `arguments` (split at spaces), stdout and stderr into files there;
// the caller signals it and waits for it.
pid_t spawn_app(const fs::path& folder, const std::string& arguments) {
    std::vector<std::string> args = words(arguments);
    args.insert(args.begin(), OTFLUID_RUN_EXE);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string out = (folder / "_stdout.txt").string();
    const std::string err = (folder / "_stderr.txt").string();
    const std::string where = folder.string();
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        // Only async-signal-safe calls between fork and exec.
        if (::chdir(where.c_str()) != 0) ::_exit(127);
        const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (o < 0 || e < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(127);
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    return pid;
}

// The wait status of a child.
int wait_for(pid_t pid) {
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    return status;
}

// Lines in a file (metrics.csv rows + 1), 0 while it does not exist.
long lines_in(const fs::path& file) {
    const std::string text = read_text(file);
    return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
}

// Polls until metrics.csv has `rows` rows or the child ended (a minute at most).
void wait_for_rows(const fs::path& metrics, long rows, pid_t pid) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
    while (lines_in(metrics) < rows + 1 && std::chrono::steady_clock::now() < deadline) {
        int status = 0;
        if (::waitpid(pid, &status, WNOHANG) == pid) FAIL("otfluid-run ended before " << rows << " rows");
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

long summary_integer(const std::string& summary, const std::string& key) {
    std::smatch match;
    REQUIRE(std::regex_search(summary, match, std::regex("\"" + key + "\": (-?[0-9]+)")));
    return std::stol(match[1].str());
}

bool has_temporary_file(const fs::path& folder) {
    for (const std::string& file : files_under(folder))
        if (file.find(".tmp-") != std::string::npos) return true;
    return false;
}

// Two run folders hold the same run: the same files, byte for byte, metrics.csv without its timing
// columns, summary.json apart (it has timings, and says whether the run was resumed).
void require_same_run(const fs::path& expected, const fs::path& actual) {
    std::vector<std::string> files = files_under(expected);
    files.erase(std::remove_if(files.begin(), files.end(), [](const std::string& f) { return f.starts_with("_"); }), files.end());
    std::vector<std::string> others = files_under(actual);
    others.erase(std::remove_if(others.begin(), others.end(), [](const std::string& f) { return f.starts_with("_"); }), others.end());
    REQUIRE(files == others);
    for (const std::string& file : files) {
        INFO(file);
        if (file == "summary.json") continue;
        if (file == "metrics.csv")
            CHECK(without_timings(read_text(expected / file)) == without_timings(read_text(actual / file)));
        else
            CHECK(read_text(expected / file) == read_text(actual / file));
    }
}

// A copy of a finished run as a SIGKILL after the dump of step `dump` (or before any dump, -1) leaves it:
// later dumps gone, metrics.csv cut in the middle of a later row, a later frame, the animation only as
// the killed writer's temporary file cut in the middle of a frame, a dump's temporary file, no summary.
void as_killed(const fs::path& finished, const fs::path& copy, long dump, int frames_drawn) {
    fs::remove_all(copy);
    fs::copy(finished, copy, fs::copy_options::recursive);
    fs::remove(copy / "summary.json");
    for (const auto& entry : fs::directory_iterator(copy / "state")) {
        const otfluid::StateDump d = otfluid::read_state_dump(entry.path());
        if (d.state.step > dump) fs::remove(entry.path());
    }
    const std::string metrics = read_text(copy / "metrics.csv");
    std::size_t cut = 0;
    for (long line = 0; line < dump + 5 && cut != std::string::npos; ++line) cut = metrics.find('\n', cut + 1);
    write_text(copy / "metrics.csv", metrics.substr(0, cut == std::string::npos ? metrics.size() : cut - 7));
    for (const auto& entry : fs::directory_iterator(copy / "frames")) {
        const std::string name = entry.path().filename().string();
        if (std::stoi(name.substr(6, 5)) > frames_drawn) fs::remove(entry.path());
    }
    // The writer had written every frame up to the dump's, and was in the middle of the next one.
    const std::string gif = read_text(copy / "animation.gif");
    fs::remove(copy / "animation.gif");
    const int needed = dump < 0 ? 0 : static_cast<int>(dump / 4 + 1);
    std::size_t lo = 0;
    std::size_t hi = gif.size();
    while (lo + 1 < hi) {   // the shortest prefix with `needed` complete frames
        const std::size_t mid = (lo + hi) / 2;
        write_text(copy / ".animation.gif.tmp-4242", gif.substr(0, mid));
        int complete = -1;   // a file cut inside its header has no frames at all
        try {
            complete = otfluid::gif_complete_frames(copy / ".animation.gif.tmp-4242");
        } catch (const otfluid::Error&) {
        }
        (complete >= needed ? hi : lo) = mid;
    }
    write_text(copy / ".animation.gif.tmp-4242", gif.substr(0, hi + 100));
    write_text(copy / "state" / ".step_00063.csv.tmp-4242", "id,fluid\n0,");
}

}  // namespace

TEST_CASE("SIGINT, SIGTERM and SIGHUP end a run between steps with its final state, a playable animation and exit 128 + the signal", "[cli][robustness]") {
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) {
        const std::string name = signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "SIGHUP";
        DYNAMIC_SECTION(name) {
            const fs::path folder = scratch_folder("signal-" + name);
            const pid_t pid = spawn_app(folder, small_run + " --steps 100000 --out run");
            wait_for_rows(folder / "run" / "metrics.csv", 12, pid);
            REQUIRE(::kill(pid, signal) == 0);
            const int status = wait_for(pid);
            REQUIRE(WIFEXITED(status));
            CHECK(WEXITSTATUS(status) == 128 + signal);

            const fs::path run = folder / "run";
            const std::string summary = read_text(run / "summary.json");
            CHECK_THAT(summary, Contains("\"status\": \"interrupted\"") && Contains("\"interrupted_by\": \"" + name + "\"") &&
                                    Contains("\"failure\": null"));
            CHECK(summary_integer(summary, "exit_code") == 128 + signal);
            const long k = summary_integer(summary, "steps_completed");
            CHECK(k >= 12);
            // The step under way when the signal came was finished and recorded; nothing after it.
            CHECK(read_metrics(run / "metrics.csv").rows.size() == static_cast<std::size_t>(k + 1));
            const otfluid::StateDump dump = otfluid::read_state_dump(run / "state" / otfluid::state_dump_name(k));
            CHECK(dump.state.step == k);
            const int frames = static_cast<int>(k / 3 + 1);
            CHECK(decode_gif(run / "animation.gif").frames == frames);
            CHECK(otfluid::gif_complete_frames(run / "animation.gif") == frames);
            CHECK(summary_integer(summary, "frame_count") == frames);
            CHECK_FALSE(has_temporary_file(run));
            const std::vector<std::string> err = lines_of(read_text(folder / "_stderr.txt"));
            REQUIRE_FALSE(err.empty());
            CHECK_THAT(err.back(), Contains("interrupted by " + name + " at step " + std::to_string(k)) &&
                                       Contains(otfluid::state_dump_name(k)) && Contains("go on with: otfluid-run --resume run"));

            // Resumed a little further, it gives the files of a run that went there at once.
            const std::string steps = " --steps " + std::to_string(k + 8);
            const Outcome resumed = run_app(folder, "--resume run --quiet" + steps);
            REQUIRE(resumed.code == 0);
            CHECK_THAT(read_text(run / "summary.json"), Contains("\"resumed_from_step\": " + std::to_string(k)));
            REQUIRE(run_app(folder, small_run + steps + " --quiet --out whole").code == 0);
            require_same_run(folder / "whole", run);
        }
    }
}

TEST_CASE("a second signal ends the run at once, and the folder still resumes", "[cli][robustness]") {
    const fs::path folder = scratch_folder("second-signal");
    const pid_t pid = spawn_app(folder, small_run + " --steps 100000 --out run");
    wait_for_rows(folder / "run" / "metrics.csv", 12, pid);
    REQUIRE(::kill(pid, SIGINT) == 0);
    REQUIRE(::kill(pid, SIGTERM) == 0);
    const int status = wait_for(pid);
    // Ended by a signal's default action: no summary, as a kill -9 would leave it. Sent back to back, the two
    // may reach two threads at once, and then either is the one the handler saw second and re-raised.
    REQUIRE(WIFSIGNALED(status));
    CHECK((WTERMSIG(status) == SIGTERM || WTERMSIG(status) == SIGINT));
    CHECK_FALSE(fs::exists(folder / "run" / "summary.json"));
    std::string last_dump;
    for (const std::string& file : files_under(folder / "run"))
        if (file.starts_with("state/step_")) last_dump = file;
    REQUIRE_FALSE(last_dump.empty());
    const long k = otfluid::read_state_dump(folder / "run" / last_dump).state.step;
    const std::string steps = " --steps " + std::to_string(k + 5);
    REQUIRE(run_app(folder, "--resume run --quiet" + steps).code == 0);
    REQUIRE(run_app(folder, small_run + steps + " --quiet --out whole").code == 0);
    require_same_run(folder / "whole", folder / "run");
}

TEST_CASE("a pipe closed under the run ends it as a signal would: interrupted, resumable", "[cli][robustness]") {
    const fs::path folder = scratch_folder("broken-pipe");
    // The progress lines (every 10% of the steps) go into a pipe that `head` closes after one byte.
    const Outcome piped = run_app(folder, small_run + " --steps 300 --out run 2>&1 | head -c 1");
    CHECK(piped.code == 0);
    const std::string summary = read_text(folder / "run" / "summary.json");
    CHECK_THAT(summary, Contains("\"status\": \"interrupted\"") && Contains("\"interrupted_by\": \"SIGPIPE\""));
    CHECK(summary_integer(summary, "exit_code") == 128 + SIGPIPE);
    REQUIRE(run_app(folder, "--resume run --quiet").code == 0);
    REQUIRE(run_app(folder, small_run + " --steps 300 --quiet --out whole").code == 0);
    require_same_run(folder / "whole", folder / "run");
}

TEST_CASE("a run killed at any moment resumes to the files of the uninterrupted run", "[cli][robustness]") {
    const fs::path folder = scratch_folder("kill");
    const std::string run = "--preset drop --set fluid.0.particles=120 --frame-every 4 --dump-every 7 --image-size 48 --steps 60";
    REQUIRE(run_app(folder, run + " --quiet --out whole").code == 0);

    SECTION("really killed, at three moments") {
        for (const long rows : {2, 20, 45}) {
            INFO("killed after " << rows << " rows");
            fs::remove_all(folder / "killed");
            const pid_t pid = spawn_app(folder, run + " --quiet --out killed");
            wait_for_rows(folder / "killed" / "metrics.csv", rows, pid);
            ::kill(pid, SIGKILL);
            wait_for(pid);
            const Outcome resumed = run_app(folder, "--resume killed --quiet");
            INFO(resumed.err);
            REQUIRE(resumed.code == 0);
            require_same_run(folder / "whole", folder / "killed");
            CHECK_FALSE(has_temporary_file(folder / "killed"));
        }
    }

    SECTION("files cut as a kill leaves them, after each dump and before the first") {
        for (const long dump : {-1L, 0L, 7L, 28L, 56L}) {
            INFO("killed after the dump of step " << dump);
            as_killed(folder / "whole", folder / "cut", dump, static_cast<int>(dump / 4 + 2));
            const Outcome resumed = run_app(folder, "--resume cut --quiet");
            INFO(resumed.err);
            REQUIRE(resumed.code == 0);
            require_same_run(folder / "whole", folder / "cut");
            CHECK_FALSE(has_temporary_file(folder / "cut"));
        }
    }
}

TEST_CASE("a finished run goes on with --steps to the files of the longer run, with and without air", "[cli][robustness]") {
    const fs::path folder = scratch_folder("longer");
    // The drop writes VTK cells too: the continued series must list the same files at the same times. The
    // adaptive Verlet drop resumes across sub-steps (a small max_relative_move splits its steps).
    for (const std::string& scene :
         {std::string("--preset drop --set fluid.0.particles=120 --vtk"),
          std::string("--preset drop --set fluid.0.particles=120 --set simulation.adaptive=true "
                      "--set 'simulation.integrator=\"verlet\"' --set simulation.max_relative_move=0.05"),
          std::string("--preset rayleigh-taylor --set fluid.0.particles=60 --set fluid.1.particles=60 --solver lbfgs"),
          // A gravity in t: the resumed run's body force must see the same times, sub-steps included.
          std::string("--preset sloshing --set fluid.0.particles=120 --set simulation.adaptive=true --set simulation.dt=0.012")}) {
        INFO(scene);
        const std::string run = scene + " --frame-every 4 --dump-every 10 --image-size 48 --quiet";
        fs::remove_all(folder / "whole");
        fs::remove_all(folder / "short");
        REQUIRE(run_app(folder, run + " --steps 33 --out whole").code == 0);
        if (scene.find("adaptive") != std::string::npos) {
            // Some step after the resume point 23 must be split.
            const Metrics metrics = read_metrics(folder / "whole" / "metrics.csv");
            bool split = false;
            for (std::size_t r = 0; r < metrics.rows.size(); ++r)
                split = split || (metrics.number(r, "step") > 23 && metrics.number(r, "substeps") > 1);
            CHECK(split);
        }
        // 23 is neither a frame nor a dump step of the longer run: its final frame and dump must go.
        REQUIRE(run_app(folder, run + " --steps 23 --out short").code == 0);
        CHECK(fs::exists(folder / "short" / "state" / "step_00023.csv"));
        const Outcome resumed = run_app(folder, "--resume short --steps 33");
        REQUIRE(resumed.code == 0);
        CHECK_THAT(resumed.out, Contains("steps 23–33 (resumed)"));
        require_same_run(folder / "whole", folder / "short");
        const Outcome again = run_app(folder, "--resume short");
        CHECK(again.code == 0);
        CHECK_THAT(again.out, Contains("is complete at step 33"));
    }
}

TEST_CASE("binary VTK cells and particle clouds resume to the files of the uninterrupted run", "[cli][robustness]") {
    const fs::path folder = scratch_folder("vtk-resume");
    const std::string run = small_run + " --quiet --no-frames --no-gif --vtk --vtk-particles --vtk-binary";
    REQUIRE(run_app(folder, run + " --steps 10 --out part").code == 0);
    CHECK(files_under(folder / "part").size() > 0);
    CHECK(fs::exists(folder / "part" / "vtk" / "particles.pvd"));
    CHECK_THAT(read_text(folder / "part" / "summary.json"), Contains("\"vtk_particle_files\": 5"));
    REQUIRE(run_app(folder, "--resume part --steps 17 --quiet").code == 0);
    REQUIRE(run_app(folder, run + " --steps 17 --out whole").code == 0);
    require_same_run(folder / "whole", folder / "part");
    // A particle file missing below the resumed step is refused, and the folder left as it was.
    fs::remove(folder / "part" / "vtk" / "particles_00002.vtp");
    const std::vector<std::string> before = files_under(folder / "part");
    const Outcome refused = run_app(folder, "--resume part --steps 30");
    CHECK(refused.code == 2);
    CHECK_THAT(refused.err, Contains("vtk/particles_00002.vtp is missing"));
    CHECK(files_under(folder / "part") == before);
}

TEST_CASE("a folder that cannot be resumed says why, exits 2 and is left as it was", "[cli][robustness]") {
    const fs::path folder = scratch_folder("not-resumable");
    const std::string run = small_run + " --quiet --steps 23";
    REQUIRE(run_app(folder, run + " --out run").code == 0);
    REQUIRE(run_app(folder, small_run + " --quiet --steps 5 --set simulation.dt=0.5 --out failed").code == 1);
    write_text(folder / "file.txt", "x\n");
    fs::create_directories(folder / "empty");
    fs::create_directory_symlink("run", folder / "link");

    // Copies of the run, each spoiled in one way.
    const auto spoiled = [&](const std::string& name, const auto& spoil) {
        fs::remove_all(folder / name);
        fs::copy(folder / "run", folder / name, fs::copy_options::recursive);
        spoil(folder / name);
    };
    spoiled("fewer-rows", [](const fs::path& f) {
        const std::vector<std::string> lines = lines_of(read_text(f / "metrics.csv"));
        std::string text;
        for (std::size_t k = 0; k < 10; ++k) text += lines[k] + "\n";
        write_text(f / "metrics.csv", text);
    });
    spoiled("no-frame", [](const fs::path& f) { fs::remove(f / "frames" / "frame_00002.png"); });
    spoiled("no-gif", [](const fs::path& f) { fs::remove(f / "animation.gif"); });
    spoiled("bad-dump", [](const fs::path& f) {
        std::string text = read_text(f / "state" / "step_00023.csv");
        text.replace(text.rfind(",0."), 3, ",x.");
        write_text(f / "state" / "step_00023.csv", text);
    });
    // scene.toml edited by hand: its fingerprint line no longer matches (issue 20). Without the line (as an
    // otfluid-run before it wrote the file), the edit is still caught where it contradicts the run's files.
    const auto without_fingerprint = [](std::string text) { return text.substr(text.find('\n') + 1); };
    spoiled("edited-scene", [](const fs::path& f) {
        std::string text = read_text(f / "scene.toml");
        text.replace(text.find("restitution = 0.5"), 17, "restitution = 0.9");
        write_text(f / "scene.toml", text);
    });
    spoiled("other-size", [&](const fs::path& f) {
        std::string text = without_fingerprint(read_text(f / "scene.toml"));
        text.replace(text.find("image_size = 48"), 15, "image_size = 64");
        write_text(f / "scene.toml", text);
    });
    spoiled("other-scene", [&](const fs::path& f) {
        std::string text = without_fingerprint(read_text(f / "scene.toml"));
        text.replace(text.find("particles = 120"), 15, "particles = 100");
        write_text(f / "scene.toml", text);
    });

    // A metrics row edited by hand, in a column the totals do not read (issue 20).
    const auto edit_cell = [](const fs::path& f, std::size_t line, const std::string& column, const std::string& value) {
        std::vector<std::string> lines = lines_of(read_text(f / "metrics.csv"));
        const std::vector<std::string> header = split(lines[0], ',');
        std::vector<std::string> cells = split(lines[line - 1], ',');
        cells[static_cast<std::size_t>(std::find(header.begin(), header.end(), column) - header.begin())] = value;
        std::string text;
        for (std::size_t k = 0; k < lines.size(); ++k) {
            std::string row;
            for (const std::string& cell : k + 1 == line ? cells : split(lines[k], ',')) row += (row.empty() ? "" : ",") + cell;
            text += row + "\n";
        }
        write_text(f / "metrics.csv", text);
    };
    spoiled("nan-row", [&](const fs::path& f) { edit_cell(f, 6, "kinetic_energy", "nan"); });
    spoiled("text-row", [&](const fs::path& f) { edit_cell(f, 12, "com_y", "abc"); });

    struct Case {
        std::string arguments;
        std::vector<std::string> message;
    };
    const std::vector<Case> cases = {
        {"--resume nan-row --steps 30", {"metrics.csv:6: column \"kinetic_energy\": \"nan\" is not a finite number"}},
        {"--resume text-row --steps 30", {"metrics.csv:12: column \"com_y\": \"abc\" is not a finite number"}},
        {"--resume missing", {"--resume missing: no such folder"}},
        {"--resume file.txt", {"is not a folder"}},
        {"--resume empty", {"holds no run to resume"}},
        {"--resume link", {"symbolic link"}},
        {"--resume ''", {"--resume must name the folder of a run"}},
        {"--resume run --solver lbfgs", {"--solver cannot be given with --resume"}},
        {"--resume run --out elsewhere", {"--out cannot be given with --resume"}},
        {"--resume run --set simulation.dt=0.1", {"--set cannot be given with --resume"}},
        {"scene.toml --resume run", {"a scene file cannot be given with --resume"}},
        {"--resume run --steps 5", {"at step 23, beyond --steps 5", "cannot go back"}},
        {"--resume run --steps -1", {"simulation.steps", "--steps -1 stands for"}},
        {"--resume failed", {"the run failed", "left_box", "would fail the same way"}},
        {"--resume fewer-rows --steps 30", {"metrics.csv has no row for step 23"}},
        {"--resume no-frame --steps 30", {"frames/frame_00002.png is missing"}},
        {"--resume no-gif --steps 30", {"animation.gif is missing"}},
        {"--resume bad-dump --steps 30", {"step_00023.csv:", "\"x."}},
        {"--resume edited-scene --steps 30", {"scene.toml was edited since the run wrote it", "otfluid-run edited-scene/scene.toml --out"}},
        {"--resume other-scene --steps 30", {"cannot resume from", "120 particles, the scene 100"}},
        {"--resume other-size --steps 30", {"cannot continue", "animation.gif", "another image size"}},
    };
    for (const Case& c : cases) {
        INFO(c.arguments);
        const std::string name = words(c.arguments).size() > 1 ? words(c.arguments)[1] : "";
        const bool folder_case = fs::is_directory(folder / name);
        const std::vector<std::string> before = folder_case ? files_under(folder / name) : std::vector<std::string>{};
        const std::string metrics = folder_case ? read_text(folder / name / "metrics.csv") : "";
        const Outcome outcome = run_app(folder, c.arguments);
        CHECK(outcome.code == 2);
        for (const std::string& part : c.message) CHECK_THAT(outcome.err, Contains(part));
        if (folder_case) {
            CHECK(files_under(folder / name) == before);
            CHECK(read_text(folder / name / "metrics.csv") == metrics);
        }
    }

    // A folder another process works in (it holds the lock) is not touched.
    const int handle = ::open((folder / "run").c_str(), O_RDONLY | O_DIRECTORY);
    REQUIRE(handle >= 0);
    REQUIRE(::flock(handle, LOCK_EX | LOCK_NB) == 0);
    const Outcome busy = run_app(folder, "--resume run --steps 30");
    CHECK(busy.code == 2);
    CHECK_THAT(busy.err, Contains("in use by another otfluid-run"));
    const Outcome busy_out = run_app(folder, small_run + " --out run --overwrite");
    CHECK(busy_out.code == 2);
    CHECK_THAT(busy_out.err, Contains("in use by another otfluid-run"));
    ::close(handle);
    CHECK(run_app(folder, "--resume run --steps 30 --quiet").code == 0);
}

TEST_CASE("a dump that its solve does not reproduce (edited, or from another build) resumes with a warning", "[cli][robustness]") {
    const fs::path folder = scratch_folder("edited-dump");
    REQUIRE(run_app(folder, small_run + " --quiet --steps 12 --out run").code == 0);
    // One weight moved by 10⁻⁹ of itself: still a converged state, but not the run's. (A move of a few units
    // in the last place can leave every area's bits as they were, and then the solve does reproduce it.)
    const fs::path dump = folder / "run" / "state" / "step_00012.csv";
    otfluid::StateDump edited = otfluid::read_state_dump(dump);
    edited.state.weights[0] *= 1.0 + 1e-9;
    otfluid::write_state_dump(dump, edited);
    const Outcome resumed = run_app(folder, "--resume run --steps 15 --quiet");
    CHECK(resumed.code == 0);
    CHECK_THAT(resumed.err, Contains("warning: the solve at the resumed state does not reproduce state/step_00012.csv"));
    CHECK_THAT(read_text(folder / "run" / "summary.json"), Contains("does not reproduce"));
}

TEST_CASE("output folders: symbolic links, non-folders and folders inside another run are refused", "[cli][robustness]") {
    const fs::path folder = scratch_folder("out-folders");
    REQUIRE(run_app(folder, small_run + " --quiet --steps 1 --out run").code == 0);
    fs::create_directories(folder / "target");
    fs::create_directory_symlink("target", folder / "link");
    write_text(folder / "file.txt", "x\n");
    for (const auto& [out, message] : std::vector<std::pair<std::string, std::string>>{
             {"link", "is a symbolic link (to target)"},
             {"/dev/null", "exists and is not a folder"},
             {"file.txt", "exists and is not a folder"},
             {"run/frames", "is inside the folder of another run"},
             {"run/new/deeper", "is inside the folder of another run"}}) {
        INFO(out);
        const Outcome outcome = run_app(folder, small_run + " --steps 1 --out " + out);
        CHECK(outcome.code == 2);
        CHECK_THAT(outcome.err, Contains(message));
    }
    CHECK(files_under(folder / "target").empty());
    CHECK_FALSE(fs::exists(folder / "run" / "new"));
    CHECK(fs::is_character_file("/dev/null"));

    // `solve` writes no file into a run's folder (run/metrics.csv would replace the run's own), nor its two
    // outputs to one file.
    write_sites(folder / "sites.csv", 30, 5);
    const std::string metrics = read_text(folder / "run" / "metrics.csv");
    for (const std::string& flags : {std::string("--out run/metrics.csv"), std::string("--out r.csv --json run/x.json")}) {
        INFO(flags);
        const Outcome outcome = run_app(folder, "solve --sites sites.csv " + flags);
        CHECK(outcome.code == 2);
        CHECK_THAT(outcome.err, Contains("is inside the folder of a run") && Contains("run"));
    }
    CHECK(read_text(folder / "run" / "metrics.csv") == metrics);
    // A solve's own summary does not make its folder a run: the same solve again writes beside it.
    for (int twice = 0; twice < 2; ++twice)
        CHECK(run_app(folder, "solve --sites sites.csv --out r.csv --json summary.json").code == 0);
    fs::remove(folder / "r.csv");
    fs::remove(folder / "summary.json");
    const Outcome same = run_app(folder, "solve --sites sites.csv --out r.csv --json ./r.csv");
    CHECK(same.code == 2);
    CHECK_THAT(same.err, Contains("name the same file"));
    CHECK_FALSE(fs::exists(folder / "r.csv"));
}

TEST_CASE("otfluid-run --overwrite removes the temporary files a killed run left, which count as a run", "[cli][robustness]") {
    const fs::path folder = scratch_folder("stale");
    fs::create_directories(folder / "out" / "state");
    write_text(folder / "out" / ".animation.gif.tmp-12345", "GIF89a");
    write_text(folder / "out" / "state" / ".step_00003.csv.tmp-12345", "id,");
    const Outcome refused = run_app(folder, small_run + " --quiet --steps 2 --out out");
    CHECK(refused.code == 2);
    CHECK_THAT(refused.err, Contains("already holds a run") && Contains(".animation.gif.tmp-12345"));
    const Outcome replaced = run_app(folder, small_run + " --quiet --steps 2 --out out --overwrite");
    REQUIRE(replaced.code == 0);
    CHECK_FALSE(has_temporary_file(folder / "out"));
    CHECK(decode_gif(folder / "out" / "animation.gif").frames == 2);
}

TEST_CASE("a failed animation write is reported, and neither summary.json nor the last line names the animation", "[cli][robustness]") {
    const fs::path folder = scratch_folder("full-disk");
    // A full disk, as a file size limit (512-byte blocks) that the growing GIF reaches first: its frames
    // at 160 pixels take a few kB each, a dump of 120 particles some 20 kB.
    const std::string limited = "trap '' XFSZ; ulimit -f 60; exec '" OTFLUID_RUN_EXE "'";
    const std::string command = "cd '" + folder.string() + "' && (" + limited +
                                " --preset drop --set fluid.0.particles=120 --steps 80 --frame-every 1 --image-size 160 "
                                "--no-frames --out limited) > _stdout.txt 2> _stderr.txt";
    const int status = std::system(command.c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    const std::string err = read_text(folder / "_stderr.txt");
    CHECK_THAT(err, Contains("cannot write") && Contains("animation.gif"));
    const std::vector<std::string> err_lines = lines_of(err);
    REQUIRE_FALSE(err_lines.empty());
    CHECK_THAT(err_lines.back(), Contains("the run failed") && !Contains("animation.gif"));
    const std::string summary = read_text(folder / "limited" / "summary.json");
    CHECK_THAT(summary, Contains("\"animation\": null") && Contains("\"status\": \"failed\""));
    CHECK_FALSE(fs::exists(folder / "limited" / "animation.gif"));
    CHECK_FALSE(has_temporary_file(folder / "limited"));
}

TEST_CASE("a run whose disk fills up fails resumable, and --resume goes on once there is space", "[cli][robustness]") {
    const fs::path folder = scratch_folder("full-disk-resume");
    // The file size limit (512-byte blocks) stops metrics.csv near row 60; the dumps of 60 particles stay below it.
    const std::string run = "--preset drop --set fluid.0.particles=60 --steps 80 --no-frames --no-gif --dump-every 10 --quiet";
    const std::string command = "cd '" + folder.string() + "' && (trap '' XFSZ; ulimit -f 28; exec '" OTFLUID_RUN_EXE "' " +
                                run + " --out full) > _stdout.txt 2> _stderr.txt";
    const int status = std::system(command.c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    const std::string summary = read_text(folder / "full" / "summary.json");
    CHECK_THAT(summary, Contains("\"status\": \"failed\"") && Contains("cannot write") && Contains("\"resumable\": true"));
    CHECK(summary_integer(summary, "steps_completed") < 80);
    REQUIRE(run_app(folder, "--resume full --quiet").code == 0);
    REQUIRE(run_app(folder, run + " --out whole").code == 0);
    require_same_run(folder / "whole", folder / "full");
    // A step that fails is not resumable: it would fail the same way.
    REQUIRE(run_app(folder, small_run + " --quiet --steps 5 --set simulation.dt=0.5 --out failed").code == 1);
    CHECK_THAT(read_text(folder / "failed" / "summary.json"), Contains("\"resumable\": false"));
}

TEST_CASE("a run whose folder is removed while it goes on fails and says nothing is left", "[cli][robustness]") {
    const fs::path folder = scratch_folder("removed");
    const pid_t pid = spawn_app(folder, small_run + " --steps 100000 --out gone");
    wait_for_rows(folder / "gone" / "metrics.csv", 5, pid);
    // Moved away in one step (rename), then removed: the run cannot write into it between the two.
    fs::rename(folder / "gone", folder / "removed");
    fs::remove_all(folder / "removed");
    const int status = wait_for(pid);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    const std::vector<std::string> err = lines_of(read_text(folder / "_stderr.txt"));
    REQUIRE_FALSE(err.empty());
    CHECK_THAT(err.back(), Contains("the output folder gone/ is gone") && Contains("nothing of the run is left"));
    CHECK_FALSE(fs::exists(folder / "gone"));
}

TEST_CASE("the audit's hostile inputs exit 2 with a message naming what is wrong, and write nothing", "[cli][robustness]") {
    const fs::path folder = scratch_folder("hostile");
    std::string deep = "name = \"deep\"\na";
    for (int k = 0; k < 100000; ++k) deep += ".a";
    write_text(folder / "deep.toml", deep + " = 1\n");
    REQUIRE(::mkfifo((folder / "pipe.toml").c_str(), 0600) == 0);
    write_sites(folder / "sites.csv", 20, 9);
    struct Case {
        std::string arguments;
        std::vector<std::string> message;
    };
    const std::vector<Case> cases = {
        {"deep.toml", {"deep.toml:2", "nested 100001 deep"}},
        {"--preset drop --set 'fluid.0.region=[{shape=\"disk\",centre=[0.5,0.5],radius=1e-200}]'", {"has area 0"}},
        {"--preset drop --set 'box.min=[-1e308,0.0]' --set 'box.max=[1e308,1.0]'", {"overflows a double"}},
        {"--preset drop --steps 99999999999999999999", {"--steps 99999999999999999999"}},
        {"--preset drop --set fluid.0.particles=1000000000", {"more than the 10000000 particles", "GB"}},
        {"--preset drop --threads 1000000", {"--threads 1000000: must lie in [1, 256]"}},
        {"/dev/zero", {"/dev/zero", "not a regular file"}},
        {"pipe.toml", {"pipe.toml", "not a regular file"}},
        {"--preset ''", {"unknown preset \"\""}},
        {"solve --sites sites.csv --box 0,0,1e60,1e60 --out r.csv", {"--box 0,0,1e60,1e60", "within ±1e+50"}},
        {"solve --sites /dev/zero --out r.csv", {"/dev/zero", "not a regular file"}},
        {"solve --sites pipe.toml --out r.csv", {"not a regular file"}},
        {"solve --sites sites.csv --out ''", {"--out must name a file"}},
    };
    // Velocity expressions (issue 20): a list where one value is meant, a NUL, a 200 000-character formula.
    const std::string drop(otfluid::preset_text("drop"));
    const auto with_velocity = [&](const std::string& name, const std::string& velocity) {
        std::string text = drop;
        text.replace(text.find("[[fluid]]"), 9, "[[fluid]]\nvelocity = " + velocity);
        write_text(folder / name, text);
    };
    with_velocity("comma.toml", "[\"1, 2\", \"0\"]");
    with_velocity("nul.toml", "[\"x\\u0000+1\", \"0\"]");
    std::string long_sum = "1";
    while (long_sum.size() < 200000) long_sum += "+x";
    with_velocity("long.toml", "[\"" + long_sum + "\", \"0\"]");
    const std::vector<Case> velocity_cases = {
        {"comma.toml", {"comma.toml:", "\"1, 2\" is a list of 2 values", "one expression per component"}},
        {"nul.toml", {"nul.toml:", "control character", "at character 2"}},
        {"long.toml", {"long.toml:", "has 200001 characters, more than the 4096"}},
    };
    for (const Case& c : velocity_cases) {
        INFO(c.arguments);
        const Outcome outcome = run_app(folder, c.arguments + " --out out");
        CHECK(outcome.code == 2);
        for (const std::string& part : c.message) CHECK_THAT(outcome.err, Contains(part));
        CHECK(outcome.err.size() < 1000);
        CHECK(outcome.err.find('\0') == std::string::npos);
        CHECK_FALSE(fs::exists(folder / "out"));
    }
    for (const Case& c : cases) {
        INFO(c.arguments);
        const std::string out = c.arguments.starts_with("solve") ? "" : " --out out";
        const Outcome outcome = run_app(folder, c.arguments + out);
        CHECK(outcome.code == 2);
        for (const std::string& part : c.message) CHECK_THAT(outcome.err, Contains(part));
        CHECK(outcome.err.size() < 1000);
        CHECK_FALSE(fs::exists(folder / "out"));
        CHECK_FALSE(fs::exists(folder / "r.csv"));
    }
}

#endif  // OTFLUID_RUN_EXE
