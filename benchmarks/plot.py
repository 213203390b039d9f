"""Charts and markdown tables from the benchmark CSVs (benchmarks/run_benchmarks.sh runs it).

    /usr/bin/python3 benchmarks/plot.py benchmarks/results docs/img

Writes docs/img/solver_error_vs_evaluations.png, solver_error_vs_seconds.png, diagram_backends.png,
linear_solvers.png, blob_damping.png and
<results>/tables.md (the tables of docs/benchmarks.md, so that the numbers there are copied, not typed).
Needs matplotlib (the system Python has it; run with /usr/bin/python3).
"""
import csv
import json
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
