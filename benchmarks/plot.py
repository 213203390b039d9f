"""Charts and markdown tables from the benchmark CSVs (benchmarks/run_benchmarks.sh runs it).

    /usr/bin/python3 benchmarks/plot.py benchmarks/results docs/img

Writes docs/img/solver_error_vs_evaluations.png, solver_error_vs_seconds.png, diagram_backends.png,
linear_solvers.png, blob_damping.png and
<results>/tables.md (the tables of docs/benchmarks.md, so that the numbers there are copied, not typed).
Needs matplotlib (the system Python has it; run with /usr/bin/python3).
"""
import csv
import json
import math
import statistics
import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RESULTS = Path(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results")
IMAGES = Path(sys.argv[2] if len(sys.argv) > 2 else "docs/img")
IMAGES.mkdir(parents=True, exist_ok=True)

STARTS = ["cold", "cold-air", "warm-grid", "warm-random"]
STYLE = {"cold": "-", "cold-air": "--", "warm-grid": ":", "warm-random": "-."}
COLOUR = {"newton": "tab:blue", "lbfgs": "tab:orange"}
SIZES = [1000, 10000, 100000]


def read(name):
    """Rows of one CSV, or of every CSV matching a glob pattern (the convergence sections)."""
    if "*" in name:
        return [row for path in sorted(RESULTS.glob(name)) for row in read(path.name)]
    path = RESULTS / name
    if not path.exists():
        return []
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    # Google Benchmark's CSV starts with a few lines of context (date, CPU, load) before its header.
    start = next((k for k, line in enumerate(lines) if line.startswith("name,")), 0)
    return list(csv.DictReader(lines[start:]))


def size_class(n):
    """warm-grid rounds N to a square (1024, 99856): file it under the nearest power of ten."""
    return min(SIZES, key=lambda s: abs(s - int(n)) / s)


def finish_axes(ax, xlabel, title, log_x=True):
    """The common look of the charts: log axes, grid, legend."""
    if log_x:
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def label_n(n):
    return {1000: "10³", 10000: "10⁴", 100000: "10⁵", 1000000: "10⁶"}.get(n, str(n))


out = []  # markdown


# --- solver charts -----------------------------------------------------------------------------------
history = defaultdict(list)
for r in read("history_*.csv"):
    history[(r["method"], r["start"], size_class(r["n"]))].append(r)
convergence = read("convergence_*.csv")

if history:
    for x_key, x_label, name in [("evaluations", "diagram evaluations", "solver_error_vs_evaluations.png"),
                                 ("seconds_proportional", "seconds (time ∝ evaluations within each run)",
                                  "solver_error_vs_seconds.png")]:
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), sharey=True)
        for ax, n in zip(axes, SIZES):
            for method in ["newton", "lbfgs"]:
                for start in STARTS:
                    rows = history.get((method, start, n))
                    if not rows:
                        continue
                    xs = [float(r[x_key]) for r in rows]
                    # The best error so far: what the solver would return if stopped there (L-BFGS's
                    # raw errors zigzag through its line searches; Newton's accepted steps are monotone).
                    ys, best = [], float("inf")
                    for r in rows:
                        best = min(best, max(float(r["error"]), 1e-16))
                        ys.append(best)
                    ax.plot(xs, ys, STYLE[start], color=COLOUR[method], lw=1.6,
                            label=f"{'Newton' if method == 'newton' else 'L-BFGS'}, {start}")
            if x_key == "seconds_proportional":
                # The per-tolerance reruns: measured, not attributed.
                for r in convergence:
                    if size_class(r["n"]) == n and r["timing"] == "measured":
                        ax.plot(float(r["seconds"]), float(r["final_error"]) if float(r["final_error"]) > 0 else 1e-16,
                                "o", ms=3.5, color=COLOUR[r["method"]], alpha=0.7)
            for t in [1e-2, 1e-4, 1e-6, 1e-8, 1e-10]:
                ax.axhline(t, color="0.85", lw=0.7, zorder=0)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_ylim(1e-14, 10)
            ax.set_title(f"N = {label_n(n)}")
            ax.set_xlabel(x_label)
            ax.grid(True, which="major", alpha=0.3)
        axes[0].set_ylabel("max relative cell-area error (best so far)")
        axes[0].legend(fontsize=7, loc="lower left")
        title = "best error so far against " + ("evaluations" if x_key == "evaluations" else "time") + \
                ": Newton (blue) vs L-BFGS (orange), uniform targets, 2 threads, shared 2-core machine"
        if x_key != "evaluations":
            title += "\n(dots: solves rerun to one tolerance and timed whole)"
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        fig.savefig(IMAGES / name, dpi=110)
        plt.close(fig)


# --- convergence tables ------------------------------------------------------------------------------
def cell(r):
    if r is None:
        return "–"
    if r["reached"] != "1":
        return f"✗ (stops at {float(r['final_error']):.1e})"
    mark = "" if r["timing"] == "measured" else " ᵖ"
    return f"{r['evaluations']} / {float(r['seconds']):.3g} s{mark}"


if convergence:
    out.append("### Evaluations / seconds to each tolerance\n")
    out.append("Each cell: diagrams built / seconds of the solve, to reach the max relative area error in the row. "
               "ᵖ: seconds attributed ∝ evaluations from the one full run (not rerun); ✗: not reached, with the "
               "error where the solve stopped.\n")
    by = {(r["method"], r["start"], size_class(r["n"]), r["tolerance"]): r for r in convergence}
    tols = []
    for r in convergence:
        if r["tolerance"] not in tols:
            tols.append(r["tolerance"])
    for n in SIZES:
        present = [s for s in STARTS if any((m, s, n, t) in by for m in ["newton", "lbfgs"] for t in tols)]
        if not present:
            continue
        out.append(f"\n**N = {label_n(n)}**\n")
        head = "| tolerance | " + " | ".join(f"Newton {s} | L-BFGS {s}" for s in present) + " |"
        out.append(head)
        out.append("|" + "---|" * (1 + 2 * len(present)))
        for t in tols:
            cells = []
            for s in present:
                cells += [cell(by.get(("newton", s, n, t))), cell(by.get(("lbfgs", s, n, t)))]
            out.append(f"| {float(t):.0e} | " + " | ".join(cells) + " |")
        notes = []
        for s in present:
            for m in ["newton", "lbfgs"]:
                r = by.get((m, s, n, tols[-1]))
                if r is None:
                    continue
                extra = []
                if r["status"] != "converged":
                    extra.append(f"{r['status']}: {r['reason'].strip(chr(34))}")
                if r["start_empty_cells"] not in ("", "0"):
                    extra.append(f"{r['start_empty_cells']} empty cells at the warm start")
                extra.append(f"full run {r['run_evaluations']} evaluations, {float(r['run_seconds']):.3g} s, cap "
                             f"{r['max_evaluations']}, one diagram {1e3 * float(r['diagram_seconds']):.3g} ms, N = {r['n']}")
                notes.append(f"- {m} {s}: " + "; ".join(extra))
        out.append("")
        out.extend(notes)
    out.append("")


# --- diagram backends --------------------------------------------------------------------------------
VARIANTS = [("cgal_no_air", "-o"), ("cgal_air", "--o"), ("clipper_no_air", "-s"), ("clipper_air", "--s"),
            ("cgal_insert_only_no_air", ":^")]
diagrams = {}
for threads in [2, 1]:
    d = {}
    for r in read(f"diagram_{threads}thread.csv"):
        if r["name"].endswith("_median"):
            _, variant, n, _ = r["name"].split("/", 3)
            d[(variant, int(n))] = float(r["real_time"])  # ms
    if d:
        diagrams[threads] = d
if diagrams:
    fig, axes = plt.subplots(1, len(diagrams), figsize=(6.0 * len(diagrams), 4.6), sharey=True, squeeze=False)
    for ax, (threads, d) in zip(axes[0], diagrams.items()):
        for variant, style in VARIANTS:
            pts = sorted((n, t) for (v, n), t in d.items() if v == variant)
            if pts:
                colour = "tab:grey" if "insert" in variant else "tab:green" if variant.startswith("cgal") else "tab:red"
                ax.plot([p[0] for p in pts], [p[1] for p in pts], style, color=colour, label=variant.replace("_", " "))
        finish_axes(ax, "sites N", f"{threads} thread{'s' if threads > 1 else ''}")
    axes[0][0].set_ylabel("ms per diagram (median of 3)")
    fig.suptitle("compute_power_diagram: CGAL vs the O(N²) clipper and a bare CGAL insertion, uniform random sites "
                 "(shared 2-core machine)", fontsize=10)
    fig.tight_layout()
    fig.savefig(IMAGES / "diagram_backends.png", dpi=110)
    plt.close(fig)

    out.append("### One power diagram: CGAL vs clipper\n")
    for threads, d in diagrams.items():
        out.append(f"\n**{threads} thread{'s' if threads > 1 else ''}** (median of 3 repetitions)\n")
        out.append("| N | CGAL, no air | clipper, no air | clipper / CGAL | CGAL, air | clipper, air | clipper / CGAL |")
        out.append("|---|---|---|---|---|---|---|")
        for n in sorted({n for (_, n) in d}):
            def ms(v):
                t = d.get((v, n))
                return f"{t:.3g} ms" if t is not None else "–"

            def ratio(a, b):
                return f"{d[(b, n)] / d[(a, n)]:.1f}×" if (a, n) in d and (b, n) in d else "–"

            out.append(f"| {n} | {ms('cgal_no_air')} | {ms('clipper_no_air')} | {ratio('cgal_no_air', 'clipper_no_air')} | "
                       f"{ms('cgal_air')} | {ms('clipper_air')} | {ratio('cgal_air', 'clipper_air')} |")
    out.append("")
    out.append("### One CGAL diagram against a bare CGAL insertion of the same weighted points\n")
    for threads, d in diagrams.items():
        out.append(f"\n**{threads} thread{'s' if threads > 1 else ''}** (median of 3 repetitions; insertion: "
                   "`Regular_triangulation_2::insert(first, last)`, spatial sort included)\n")
        out.append("| N | bare insertion, no air | CGAL diagram, no air | diagram / insertion | bare insertion, air weights | "
                   "CGAL diagram, air | diagram / insertion |")
        out.append("|---|---|---|---|---|---|---|")
        for n in sorted({n for (v, n) in d if v.startswith("cgal_insert")}):
            row = [str(n)]
            for bare, diagram in [("cgal_insert_only_no_air", "cgal_no_air"), ("cgal_insert_only_air", "cgal_air")]:
                if (bare, n) in d and (diagram, n) in d:
                    row += [f"{d[(bare, n)]:.3g} ms", f"{d[(diagram, n)]:.3g} ms", f"{d[(diagram, n)] / d[(bare, n)]:.2f}×"]
                else:
                    row += ["–", "–", "–"]
            out.append("| " + " | ".join(row) + " |")
    out.append("")


# --- goals -------------------------------------------------------------------------------------------
def seconds_text(r):
    return f"{float(r['seconds']):.3g}" if r.get("seconds") else "–"


goals = [r for r in read("goals.csv") if "problem" in r]  # rows of the current format only
if goals:
    out.append("### Newton cold starts (2 threads; one process per problem and N)\n")
    out.append("| problem | N | tolerance | status | evaluations | Newton steps | rejected trials | seconds | "
               "diagrams | factorisations | final error | peak RSS |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in goals:
        rss = f"{float(r['peak_rss_mib']):.0f} MiB" if r.get("peak_rss_mib") else "–"
        err = f"{float(r['final_error']):.1e}" if r.get("final_error") else "–"
        d = f"{float(r['diagram_seconds']):.3g} s" if r.get("diagram_seconds") else "–"
        f = f"{float(r['factorisation_seconds']):.3g} s" if r.get("factorisation_seconds") else "–"
        out.append(f"| {r['problem']} | {r['n']} | {r['tolerance']} | {r['status']} | {r['evaluations'] or '–'} | "
                   f"{r['newton_steps'] or '–'} | {r['rejected_steps'] or '–'} | {seconds_text(r)} | {d} | {f} | {err} | {rss} |")
    out.append("")
split = [r for r in read("newton_split.csv") if "total_ms" in r]
if split:
    out.append("### Where a Newton solve's time goes (OtResult::profile of the last solve of each row above)\n")
    out.append("| problem | N | evaluations | steps | total | start | Jacobian | factorisation | linear solve | "
               "line search | of which diagrams | per diagram |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in split:
        t = float(r["total_ms"])

        def part(k):
            return f"{float(r[k]) / 1e3:.3g} s ({float(r[k]) / t:.0%})"

        out.append(f"| {r['problem']} | {r['n']} | {r['evaluations']} | {r['newton_steps']} | {t / 1e3:.3g} s | {part('start_ms')} | "
                   f"{part('jacobian_ms')} | {part('factorisation_ms')} | {part('linear_solve_ms')} | {part('line_search_ms')} | "
                   f"{part('diagram_ms')} | {float(r['ms_per_diagram']):.3g} ms |")
    out.append("")
floor_rows = read("newton_floor.csv")
if floor_rows:
    out.append("### Newton's damping norm and its rounding floor (cold start, tolerance 1e-10)\n")
    out.append("| N | solve | rescaled targets sum to 1 + b | floor sqrt(N)·b | max error: now → after one full step | "
               "ℓ2 error: now → after one full step | ratio (accepted if ≤ 0.5 at α = 1) |")
    out.append("|---|---|---|---|---|---|---|")
    for r in floor_rows:
        out.append(f"| {r['n']} | {r['solve_status']}, {r['solve_evaluations']} evaluations | {float(r['target_sum_bias']):.3g} | "
                   f"{float(r['l2_floor']):.3g} | {float(r['max_before']):.3g} → {float(r['max_after_full_step']):.3g} | "
                   f"{float(r['l2_before']):.3g} → {float(r['l2_after_full_step']):.3g} | {float(r['l2_ratio']):.2f} |")
    out.append("")

linear = [r for r in read("linear_solvers.csv") if "problem" in r]
if linear:
    out.append("### Newton linear solvers (uniform sites, cold start to 1e-6, 2 threads)\n")
    out.append("| N | linear solver | status | evaluations | seconds | of which factorisation (or set-up) | peak RSS |")
    out.append("|---|---|---|---|---|---|---|")
    for r in linear:
        f = f"{float(r['factorisation_seconds']):.3g} s" if r.get("factorisation_seconds") else "–"
        rss = f"{float(r['peak_rss_mib']):.0f} MiB" if r.get("peak_rss_mib") else "–"
        out.append(f"| {r['n']} | {r['linear_solver']} | {r['status']} | {r['evaluations'] or '–'} | {seconds_text(r)} | {f} | {rss} |")
    out.append("")
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for solver, style in [("cholmod", "-o"), ("boomeramg", "-s"), ("cholesky", "--^"), ("conjugate_gradient", ":v")]:
        pts = sorted((int(r["n"]), float(r["seconds"])) for r in linear
                     if r["linear_solver"] == solver and r["status"] == "converged" and r.get("seconds"))
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=solver)
    finish_axes(ax, "sites N", "Newton linear solvers: uniform random sites, no air, 2 threads (shared machine)")
    ax.set_ylabel("seconds, cold solve to 1e-6")
    fig.tight_layout()
    fig.savefig(IMAGES / "linear_solvers.png", dpi=110)
    plt.close(fig)

line_search = read("line_search.csv")
if line_search:
    out.append("### The blob's damping and start (cold start to 1e-6, CHOLMOD, 2 threads)\n")
    out.append("| N | line search | start | status | evaluations | Newton steps | rejected trials | seconds |")
    out.append("|---|---|---|---|---|---|---|---|")
    for r in line_search:
        start = "fitted (N8)" if r["start"] == "cold" else "λ/π (balls)"
        out.append(f"| {r['n']} | {r['line_search']} | {start} | {r['status']} | {r['evaluations']} | {r['newton_steps']} | "
                   f"{r['rejected_steps']} | {seconds_text(r)} |")
    out.append("")

damping = read("line_search_history.csv")
if damping:
    sizes = sorted({int(r["n"]) for r in damping})
    fig, axes = plt.subplots(1, len(sizes), figsize=(6.0 * len(sizes), 4.4), sharey=True, squeeze=False)
    for ax, n in zip(axes[0], sizes):
        for (line_search, start), style in [(("armijo", "cold"), "-o"), (("armijo", "balls"), "--o"),
                                             (("kmt", "cold"), "-s"), (("kmt", "balls"), "--s")]:
            rows = [r for r in damping if int(r["n"]) == n and r["line_search"] == line_search and r["start"] == start]
            if rows:
                label = f"{line_search}, {'fitted start (N8)' if start == 'cold' else 'λ/π start'}"
                ax.plot([int(r["entry"]) for r in rows], [max(float(r["error"]), 1e-16) for r in rows], style,
                        markersize=3, label=label)
        finish_axes(ax, "accepted Newton step", f"blob, N = {label_n(n)}", log_x=False)
    axes[0][0].set_ylabel("max relative area error")
    fig.tight_layout()
    fig.savefig(IMAGES / "blob_damping.png", dpi=110)
    plt.close(fig)

comparison = read("comparison.csv")
if comparison:
    out.append("### The same points with f5c63f4 and with this library (`otfluid-run solve`, tolerance 1e-6, 2 threads)\n")
    out.append("Median of the repeats; the solve's own time; peak RSS of the whole process.\n")
    out.append("| problem | N | f5c63f4 seconds | evaluations | peak RSS | this library seconds | evaluations | peak RSS | "
               "faster by | repeats |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    groups = defaultdict(list)
    for r in comparison:
        groups[(r["problem"], int(r["n"]), r["version"])].append(r)
    for problem, n in sorted({(p, n) for (p, n, _) in groups}, key=lambda k: (k[0] != "uniform", k[1])):
        row, medians = [problem, label_n(n)], {}
        for version in ["baseline", "current"]:
            rows = [r for r in groups.get((problem, n, version), []) if r["status"] == "converged" and r["seconds"]]
            if not rows:
                row += ["–", "–", "–"]
                continue
            medians[version] = statistics.median(float(r["seconds"]) for r in rows)
            evals = "/".join(sorted({r["evaluations"] for r in rows}))
            peak = max(int(r["peak_rss_kib"]) for r in rows if r["peak_rss_kib"]) * 1024
            row += [f"{medians[version]:.3g}", evals, f"{peak / 1e9:.3g} GB"]
        row.append(f"{medians['baseline'] / medians['current']:.2f}×" if len(medians) == 2 else "–")
        row.append(str(max(len(groups.get((problem, n, v), [])) for v in ["baseline", "current"])))
        out.append("| " + " | ".join(row) + " |")
    out.append("")


# --- simulation --------------------------------------------------------------------------------------
steps = read("dam_break.csv")
if steps:
    out.append("### Dam break, warm-started solves (tolerance 1e-8, steps 10–99)\n")
    out.append("| particles | steps | evaluations mean / median / max | ms per solve mean / median / max | "
               "steps whose warm start had an empty cell | warm-start error median | mean / max move per step |")
    out.append("|---|---|---|---|---|---|---|")
    by_n = defaultdict(list)
    for r in steps:
        by_n[r["particles"]].append(r)
    for n, rows in by_n.items():
        rows = [r for r in rows if int(r["step"]) >= 10]
        ev = [int(r["evaluations"]) for r in rows]
        ms = [float(r["solve_ms"]) for r in rows]
        empty = sum(r["start_had_empty_cells"] == "1" for r in rows)
        err = statistics.median(float(r["start_error"]) for r in rows)
        move = statistics.mean(float(r["mean_move_h"]) for r in rows)
        max_move = max(float(r["max_move_h"]) for r in rows)
        out.append(f"| {n} | {len(rows)} | {statistics.mean(ev):.1f} / {statistics.median(ev):g} / {max(ev)} | "
                   f"{statistics.mean(ms):.0f} / {statistics.median(ms):.0f} / {max(ms):.0f} | {empty} | {err:.2g} | "
                   f"{move:.2f} h / {max_move:.2f} h |")
    out.append("")


# --- default scene -----------------------------------------------------------------------------------
runs = read("default_scene_runs.csv")
parts = read("default_scene_split.csv")
if runs:
    secs = [float(r["seconds"]) for r in runs]
    out.append("### Default scene (`otfluid-run --out DIR --overwrite --quiet`: drop, 1000 particles, 200 steps)\n")
    out.append(f"Wall time of the whole process, {len(secs)} runs: median **{statistics.median(secs):.2f} s** "
               f"(min {min(secs):.2f}, max {max(secs):.2f}); exit codes {', '.join(sorted({r['exit_code'] for r in runs}))}.\n")
    if parts:
        cols = [c for c in parts[0] if c.endswith("_ms")]
        out.append("| run | seconds | metrics rows | diagram evaluations | " + " | ".join(cols) + " |")
        out.append("|---|---|---|---|" + "---|" * len(cols))
        for r, w in zip(parts, runs):
            total = sum(float(r[c]) for c in cols)
            out.append(f"| {r['run']} | {float(w['seconds']):.2f} | {r['rows']} | {r['diagram_evaluations']} | " +
                       " | ".join(f"{float(r[c]) / 1e3:.2f} s ({float(r[c]) / total:.0%})" for c in cols) + " |")
    summary = RESULTS / "default_scene_summary.json"
    if summary.exists():
        s = json.loads(summary.read_text())
        out.append(f"\nLast run's summary.json: wall_time_s {s.get('wall_time_s')}, threads {s.get('threads')}, "
                   f"solver_evaluations {s.get('solver_evaluations')}.")
    out.append("")

threads = read("threads.csv")
if threads:
    out.append("### One thread against two (15 dam-break steps at 10 000 particles, whole process)\n")
    out.append("| threads | repeat | seconds | 1-min load before |")
    out.append("|---|---|---|---|")
    for r in threads:
        out.append(f"| {r['threads']} | {r['repeat']} | {float(r['seconds']):.2f} | {r['load_1min_before']} |")
    out.append("")

# --- simulation steps: warm starts, tolerance, sub-steps (issue 9) --------------------------------------
CELL = {"drop": 0.00841, "course": 0.00841, "dam-break": 0.0155, "two-drops": 0.00951, "tank": 0.02,
        "rayleigh-taylor": 0.0224}   # cell sizes h = sqrt(λ) of the presets (docs/scenes.md)
# Errors are taken over a window of steps: by default the whole run; for the tolerance study, the longest
# start of the run over which the 1e-8 run stays within 10⁻⁴ of the time-step error of the 1e-10 run. Past
# it (the dam break's wave breaking on the wall, the second drop landing in the first one's wave, the
# Rayleigh–Taylor fingers) runs that differ only at round-off drift apart, and the errors measure the flow's
# sensitivity rather than the solver.
WINDOW = {}


def runs_of(rows, *keys):
    grouped = defaultdict(list)
    for r in rows:
        grouped[tuple(r[k] for k in keys)].append(r)
    return grouped


def path_errors(run, reference, preset):
    """Largest centre-of-mass distance (in cell sizes) and kinetic-energy difference (as a fraction of the
    reference's total energy at its first row, so that a fluid at rest has a scale too) over the window,
    rows matched by step."""
    window = WINDOW.get(preset, len(reference))
    ref = {int(r["step"]): r for r in reference[:window]}
    rows = [r for r in run if int(r["step"]) in ref]
    k_max = float(reference[0]["kinetic_energy"]) + float(reference[0]["potential_energy"])
    com = max(math.hypot(float(r["com_x"]) - float(ref[int(r["step"])]["com_x"]),
                         float(r["com_y"]) - float(ref[int(r["step"])]["com_y"])) for r in rows) / CELL[preset]
    ke = max(abs(float(r["kinetic_energy"]) - float(ref[int(r["step"])]["kinetic_energy"])) for r in rows) / k_max
    return com, ke


def diagram_stats(run):
    e = [int(r["evaluations"]) for r in run]
    return statistics.mean(e), statistics.median(e), max(e)


def cost_axes(ax, ylabel, log):
    """An axis of some error against the mean diagrams per step."""
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("diagrams per step (mean)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)


def save_figure(fig, name):
    fig.tight_layout()
    fig.savefig(IMAGES / name, dpi=110)
    plt.close(fig)


def table(title, columns):
    """A markdown table's title, header and rule; the rows follow with out.append."""
    out.append(f"### {title}\n")
    out.append("| " + " | ".join(columns) + " |")
    out.append("|" + "---|" * len(columns))


warm = read("warm_starts.csv")
if warm:
    table("What each solve starts from (presets at their own tolerance and dt)",
          ["preset", "warm start", "diagrams per step: mean / median / max", "steps starting with hidden cells",
           "median start error", "rejected damping trials"])
    for (preset, start), run in runs_of(warm, "preset", "warm_start").items():
        mean, median, worst = diagram_stats(run)
        hidden = sum(r["start_had_empty_cells"] == "1" for r in run)
        start_error = statistics.median(float(r["start_error"]) for r in run if r["start_error"])
        rejected = sum(int(r["rejected_steps"]) for r in run)
        out.append(f"| {preset} | {start} | {mean:.2f} / {median:g} / {worst} | {hidden} of {len(run)} | "
                   f"{start_error:.2g} | {rejected} |")
    out.append("")

def prefix_errors(run, reference, preset):
    """Running maxima of the two errors of path_errors, step by step (the errors over each window 1..n)."""
    energy = float(reference[0]["kinetic_energy"]) + float(reference[0]["potential_energy"])
    com, ke, out = 0.0, 0.0, []
    for r, q in zip(run, reference):
        com = max(com, math.hypot(float(r["com_x"]) - float(q["com_x"]), float(r["com_y"]) - float(q["com_y"])) / CELL[preset])
        ke = max(ke, abs(float(r["kinetic_energy"]) - float(q["kinetic_energy"])) / energy)
        out.append((com, ke))
    return out


tolerance = read("tolerance.csv")
if tolerance:
    by_run = runs_of(tolerance, "preset", "tolerance", "refine")
    presets = list(dict.fromkeys(r["preset"] for r in tolerance))
    choice = []
    for preset in presets:
        reference, tight, halved = (by_run.get((preset, t, k)) for t, k in (("1e-10", "1"), ("1e-08", "1"), ("1e-10", "2")))
        if not (reference and tight and halved):
            continue
        steps = [n + 1 for n, (a, b) in enumerate(zip(prefix_errors(tight, reference, preset), prefix_errors(halved, reference, preset)))
                 if a[0] <= 1e-4 * b[0] and a[1] <= 1e-4 * b[1]]
        WINDOW[preset] = steps[-1] if steps else 1
        # The loosest tolerance whose errors stay below a tenth of the time-step error over the window.
        dt_com, dt_ke = path_errors(halved, reference, preset)
        meets = [float(k[1]) for k in by_run if k[0] == preset and k[2] == "1" and k[1] != "1e-10"
                 and all(e <= 0.1 * d for e, d in zip(path_errors(by_run[k], reference, preset), (dt_com, dt_ke)))]
        loosest = max(meets) if meets else None
        # Only a tolerance all tighter ones also meet counts (errors need not fall monotonically).
        tolerances = sorted(float(k[1]) for k in by_run if k[0] == preset and k[2] == "1" and k[1] != "1e-10")
        for t in tolerances:
            if t in meets and all(u in meets for u in tolerances if u < t):
                loosest = t
        choice.append(f"| {preset} | steps 1–{WINDOW[preset]} of {len(reference)} | {dt_com:.2g} h, {100 * dt_ke:.2g} % | "
                      f"{'%g' % loosest if loosest else 'none'} |")
    table("The loosest tolerance whose errors stay below a tenth of the time step's (over the window where the "
          "1e-8 and 1e-10 runs agree to 10⁻⁴ of it)",
          ["preset", "window", "time-step error (dt vs dt/2): centre of mass, kinetic energy", "loosest tolerance"])
    out.extend(choice)
    out.append("")
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    table("The tolerance a scene needs (errors against the tolerance-1e-10 run; dt/2: the same at half the time "
          "step, the time-discretisation error)",
          ["preset", "tolerance", "diagrams per step mean / max", "centre of mass (h)", "kinetic energy (of the energy)",
           "final drift (h)", "final KE / PE"])
    for colour, preset in zip(plt.rcParams["axes.prop_cycle"].by_key()["color"], presets):
        reference = by_run.get((preset, "1e-10", "1"))
        if not reference:
            continue
        points = []
        keys = sorted((k for k in by_run if k[0] == preset), key=lambda k: (k[2], -float(k[1])))
        for key in keys:
            run = by_run[key]
            com, ke = path_errors(run, reference, preset)
            mean, _, worst = diagram_stats(run)
            last = run[-1]
            label = key[1] + (" dt/2" if key[2] == "2" else "")
            out.append(f"| {preset} | {label} | {mean:.2f} / {worst} | {com:.2g} | {100 * ke:.2g} % | "
                       f"{float(last['max_drift_h']):.3g} | {float(last['kinetic_energy']) / max(float(last['potential_energy']), 1e-300):.2g} |")
            if key[2] == "1" and key[1] != "1e-10":
                points.append((mean, com, ke, key[1]))
            if key[2] == "2":
                for ax, value in zip(axes, (com, ke)):
                    ax.axhline(value, color=colour, linestyle=":", linewidth=1)
        for ax, k in zip(axes, (1, 2)):
            ax.plot([p[0] for p in points], [max(p[k], 1e-12) for p in points], "o-", color=colour, label=preset)
            for p in points:
                if p[3] in ("0.01", "0.0001", "1e-06", "1e-08"):
                    ax.annotate(p[3], (p[0], max(p[k], 1e-12)), fontsize=7, xytext=(3, 3), textcoords="offset points")
    for ax, name in zip(axes, ("centre-of-mass path error (cell sizes)", "kinetic energy error (fraction of the energy)")):
        cost_axes(ax, name, log=True)
    axes[0].legend(fontsize=8)
    fig.suptitle("Physical error against cost, solver tolerance 1e-2 … 1e-8 (dotted: the time-step error, dt vs dt/2)")
    save_figure(fig, "tolerance_error_vs_diagrams.png")
    out.append("")

cfl = read("max_cfl.csv")
if cfl:
    by_run = runs_of(cfl, "preset", "max_cfl", "refine")
    table("Sub-steps: cost and accuracy (errors against the run at dt/8)",
          ["preset", "max_cfl", "diagrams per step mean / max", "sub-steps per step mean / max", "centre of mass (h)",
           "kinetic energy (of the energy)"])
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for preset in dict.fromkeys(r["preset"] for r in cfl):
        reference = by_run.get((preset, "0", "8"))
        if not reference:
            continue
        points = []
        for key in sorted((k for k in by_run if k[0] == preset), key=lambda k: (k[2], -float(k[1]) if float(k[1]) else -1e9)):
            run = by_run[key]
            com, ke = path_errors(run, reference, preset)
            mean, _, worst = diagram_stats(run)
            sub = [int(r["substeps"]) for r in run]
            label = "off" if key[1] == "0" else key[1]
            if key[2] == "8":
                label = "dt/8 (reference)"
            else:
                points.append((mean, com, label))
            out.append(f"| {preset} | {label} | {mean:.2f} / {worst} | {statistics.mean(sub):.2f} / {max(sub)} | "
                       f"{com:.2g} | {100 * ke:.2g} % |")
        line, = ax.plot([p[0] for p in points], [p[1] for p in points], "o-", label=preset)
        for p in points:
            ax.annotate(p[2], (p[0], p[1]), fontsize=7, xytext=(3, 3), textcoords="offset points", color=line.get_color())
    cost_axes(ax, "centre-of-mass path error against dt/8 (cell sizes)", log=False)
    ax.set_title("simulation.max_cfl: off, 2, 1, 0.5, 0.25")
    ax.legend(fontsize=8)
    save_figure(fig, "max_cfl_error_vs_diagrams.png")
    out.append("")

goals = read("step_goals.csv")
if goals:
    table("Diagrams per step as the presets run (and the dam break at 10 000 particles, 2 threads)",
          ["preset", "particles", "steps", "diagrams per step mean / median / max",
           "steps with hidden cells at the start: count, their share of the diagrams", "other steps: diagrams per step",
           "rejected damping trials: all / in steps with hidden cells", "ms per step median (steps 10 on)"])
    for (preset, particles), run in runs_of(goals, "preset", "particles").items():
        mean, median, worst = diagram_stats(run)
        hidden = [r for r in run if r["start_had_empty_cells"] == "1"]
        others = [int(r["evaluations"]) for r in run if r["start_had_empty_cells"] != "1"]
        share = sum(int(r["evaluations"]) for r in hidden) / sum(int(r["evaluations"]) for r in run)
        rejected = sum(int(r["rejected_steps"]) for r in run)
        rejected_hidden = sum(int(r["rejected_steps"]) for r in hidden)
        ms = statistics.median(float(r["step_ms"]) for r in run[9:])
        out.append(f"| {preset} | {particles} | {len(run)} | {mean:.2f} / {median:g} / {worst} | {len(hidden)}, "
                   f"{100 * share:.0f} % | {statistics.mean(others):.2f} | {rejected} / {rejected_hidden} | {ms:.1f} |")
    out.append("")

baseline_goals = sorted(RESULTS.glob("step_goals_f5c63f4_*.csv"))
if baseline_goals:
    table("The same at f5c63f4 (tolerance 1e-6, previous weights as the warm start)",
          ["preset", "particles", "steps", "diagrams per step mean / median / max", "steps with hidden cells at the start",
           "ms per step median (steps 10 on)"])
    for path in baseline_goals:
        preset, particles = path.stem[len("step_goals_f5c63f4_"):].rsplit("_", 1)
        run = read(path.name)
        if not run:
            continue
        mean, median, worst = diagram_stats(run)
        hidden = sum(r["start_had_empty_cells"] == "1" for r in run)
        ms = statistics.median(float(r["step_ms"]) for r in run[9:])
        out.append(f"| {preset} | {particles} | {len(run)} | {mean:.2f} / {median:g} / {worst} | {hidden} | {ms:.1f} |")
    out.append("")

lbfgs_sim = read("lbfgs_simulation.csv")
if lbfgs_sim:
    table("L-BFGS inside simulations", ["preset", "dt", "steps completed", "diagrams per step mean / median / max"])
    runs = []   # in file order; a run starts at step 1 (runs of the same preset differ in their overrides)
    for r in lbfgs_sim:
        if r["step"] == "1":
            runs.append([])
        runs[-1].append(r)
    for run in runs:
        mean, median, worst = diagram_stats(run)
        dt = run[0].get("dt", "")
        out.append(f"| {run[0]['preset']} | {dt} | {len(run)} | {mean:.1f} / {median:g} / {worst} |")
    out.append("")

def whole_process_table(rows, baseline):
    """Alternating whole-process runs of the default scene, the baseline build against this one."""
    table(f"The default scene against {baseline}, alternating runs (whole process)",
          ["build", "runs", "median seconds", "min / max", "diagram evaluations", "exit codes"])
    medians = {}
    for which in (baseline, "this"):
        mine = [r for r in rows if r["build"] == which]
        if not mine:
            continue
        seconds = [float(r["seconds"]) for r in mine]
        medians[which] = statistics.median(seconds)
        out.append(f"| {which} | {len(mine)} | {medians[which]:.2f} | {min(seconds):.2f} / {max(seconds):.2f} | "
                   f"{mine[0]['diagram_evaluations']} | {' '.join(sorted(set(r['exit_code'] for r in mine)))} |")
    if len(medians) == 2:
        out.append(f"\nSpeed-up (ratio of the medians): {medians[baseline] / medians['this']:.2f}×.\n")
    out.append("")


baseline = read("default_scene_baseline.csv")
if baseline:
    whole_process_table(baseline, "f5c63f4")

# Cost against accuracy of the time step (benchmarks/cost_accuracy.sh; docs/benchmarks.md, "Cost against
# accuracy"). Rows are matched to the reference (fixed Verlet steps of dt/8, tolerance 1e-10) by time. The
# window is up to the reference's peak kinetic energy (the drop's impact; the dam break's front reaching the
# far wall), where runs that differ agree before the splash makes their paths chaotic; "post-impact" is after.
cost = read("cost_accuracy_steps.csv")
if cost:
    summary = []
    for preset, rows in runs_of(cost, "preset").items():
        preset = preset[0]
        runs = runs_of(rows, "run")
        reference = runs.pop(("reference",), None)
        if not reference:
            continue
        key = lambda r: round(float(r["time"]), 9)
        ref = {key(r): r for r in reference}
        peak = max(reference, key=lambda r: float(r["kinetic_energy"]))
        window_end = float(peak["time"])
        scale_ke = float(peak["kinetic_energy"])
        for (label,), run in runs.items():
            inside = [r for r in run if float(r["time"]) <= window_end + 1e-12 and key(r) in ref]
            after = [r for r in run if float(r["time"]) > window_end + 1e-12]
            com = max((math.hypot(float(r["com_x"]) - float(ref[key(r)]["com_x"]),
                                  float(r["com_y"]) - float(ref[key(r)]["com_y"])) for r in inside), default=float("nan"))
            ke = max((abs(float(r["kinetic_energy"]) - float(ref[key(r)]["kinetic_energy"])) for r in inside),
                     default=float("nan"))
            # Diagrams per output step, at the preset's dt: a run at 2 dt has one row per two output steps.
            per_output = float(run[0]["dt"]) / float(reference[0]["dt"]) if run else 1.0
            evaluations = [int(r["evaluations"]) / per_output for r in run]
            finished = abs(float(run[-1]["time"]) - float(reference[-1]["time"])) < 1e-9
            summary.append({
                "preset": preset, "run": label, "integrator": run[0]["integrator"], "adaptive": run[0]["adaptive"],
                "dt": run[0]["dt"], "finished": int(finished), "end_time": run[-1]["time"],
                "seconds": f"{sum(float(r['step_ms']) for r in run) / 1e3:.3f}",
                "window_end": f"{window_end:g}",
                "com_error_h": f"{com / CELL[preset]:.4g}", "kinetic_error": f"{ke / scale_ke:.4g}",
                "diagrams_mean": f"{statistics.mean(evaluations):.2f}", "diagrams_worst": f"{max(evaluations):g}",
                "diagrams_post_impact_mean": f"{statistics.mean(int(r['evaluations']) / per_output for r in after):.2f}" if after else "",
                "substeps_mean": f"{statistics.mean(int(r['substeps']) for r in run) / per_output:.2f}",
                "rejected_substeps": sum(int(r["rejected_substeps"]) for r in run),
                "max_relative_move": f"{max(float(r['max_relative_move']) for r in run):.3g}",
                "max_relative_move_window": f"{max(float(r['max_relative_move']) for r in inside):.3g}" if inside else "",
            })
    if summary:
        with open(RESULTS / "cost_accuracy.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(summary[0]))
            w.writeheader()
            w.writerows(summary)
        table("Cost against accuracy: errors up to the first impact against the reference (fixed Verlet, dt/8, 1e-10)",
              ["preset", "run", "stepping s", "centre of mass error (cells)", "kinetic energy error", "diagrams per output step mean / worst / post-impact",
               "sub-steps per step", "rejected", "largest relative move (cells)"])
        for r in summary:
            done = "" if r["finished"] else f" (failed at t = {float(r['end_time']):g} s)"
            out.append(f"| {r['preset']} | {r['run']}{done} | {r['seconds']} | {r['com_error_h']} | {r['kinetic_error']} | "
                       f"{r['diagrams_mean']} / {r['diagrams_worst']} / {r['diagrams_post_impact_mean']} | {r['substeps_mean']} | "
                       f"{r['rejected_substeps']} | {r['max_relative_move']} |")
        out.append("")
        presets = list(dict.fromkeys(r["preset"] for r in summary))
        fig, axes = plt.subplots(2, len(presets), figsize=(5.5 * len(presets), 8), squeeze=False)
        marker = {"euler": "o", "verlet": "s"}
        for c, preset in enumerate(presets):
            for row, (column, name) in enumerate((("com_error_h", "centre-of-mass error (cell sizes)"),
                                                  ("kinetic_error", "kinetic energy error (of its peak)"))):
                ax = axes[row][c]
                for integrator in ("euler", "verlet"):
                    for adaptive, style, colour in (("0", "-", "tab:blue"), ("1", "--", "tab:orange")):
                        # Against the diagrams (4/5 of a step's time, and deterministic): the stepping seconds
                        # of this shared machine are in the table, too noisy under load to rank runs by.
                        pts = sorted((float(r["diagrams_mean"]), float(r[column]), r["run"]) for r in summary
                                     if r["preset"] == preset and r["integrator"] == integrator and r["adaptive"] == adaptive
                                     and r["finished"] and float(r[column]) > 0)
                        if not pts:
                            continue
                        colour = colour if integrator == "euler" else ("tab:green" if adaptive == "0" else "tab:red")
                        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, marker=marker[integrator], color=colour,
                                label=f"{integrator} {'adaptive' if adaptive == '1' else 'fixed'}")
                        for x, y, label in pts:
                            ax.annotate(label.split(" ", 2)[-1], (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
                ax.set_xscale("log")
                ax.set_yscale("log")
                ax.set_xlabel("diagrams per output step of the preset's dt (mean)")
                ax.set_ylabel(name)
                ax.set_title(f"{preset}, up to the first impact", fontsize=10)
                ax.grid(True, which="both", alpha=0.3)
                ax.legend(fontsize=7)
        save_figure(fig, "cost_accuracy.png")

stability = read("stability_integrators.csv")
if stability:
    table("Stability of the integrators: largest energy growth (of the initial potential energy), drop at 300 particles",
          ["integrator", "ω dt", "S = 0.05", "S = 0.2", "S = 1"])
    for (integrator, omega_dt), rows in runs_of(stability, "integrator", "omega_dt").items():
        cells = []
        for r in rows:
            growth = float(r["max_energy_growth"])
            complete = r["steps"] == r["steps_requested"]
            cells.append(f"{growth:.3g}" + ("" if complete else f" (failed at step {r['steps']})"))
        out.append(f"| {integrator} | {omega_dt} | " + " | ".join(cells) + " |")
    out.append("")

against_9271412 = read("default_scene_9271412.csv")
if against_9271412:
    whole_process_table(against_9271412, "9271412")

sections = read("sections.csv")
if sections:
    out.append("### Sections of the run (load average of the shared machine before each)\n")
    out.append("| section | started (UTC) | 1-min load before | seconds |")
    out.append("|---|---|---|---|")
    for r in sections:
        out.append(f"| {r['section']} | {r['started']} | {r['load_1min_before']} | {float(r['seconds']):.0f} |")
    out.append(f"\nTotal: {sum(float(r['seconds']) for r in sections) / 60:.1f} min.\n")

(RESULTS / "tables.md").write_text("\n".join(out) + "\n")
print(f"plot.py: charts in {IMAGES}, tables in {RESULTS / 'tables.md'}")
