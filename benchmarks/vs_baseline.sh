#!/usr/bin/env bash
# Runs this build's benchmark programs against a baseline build's, interleaved (baseline, this, baseline,
# this, …), on the same seeded inputs, and writes one CSV of every run plus the medians. Builds nothing.
# docs/benchmarks.md, "Against 9271412", quotes only the files this writes.
#
#   benchmarks/vs_baseline.sh                     uniform and blob cold solves at 10⁴ and 10⁵, 3 runs each,
#                                                 the diagram against a bare insertion, a warm dam-break solve
#   benchmarks/vs_baseline.sh --with-1e6          also uniform at 10⁶, once per build (about 2 minutes each)
#   benchmarks/vs_baseline.sh --only diagram      one section: cold, diagram, warm, 1e6 (comma-separated)
#
#   OTFLUID_BUILD=build                           this build (default: build/ of the work tree)
#   OTFLUID_BASELINE_BUILD=/work/base/build       the baseline's build, 9271412 (the default path)
#   OTFLUID_BASELINE_NAME=9271412                 its name in the CSV and the file names
#
# Writes benchmarks/results/vs_<name>_runs.csv (one row per run: the solve's own seconds from the program's
# CSV, its diagrams and factorisation seconds, and the whole process's peak RSS from /usr/bin/time) and
# benchmarks/results/vs_<name>_summary.csv (per case: the median of each build and their ratio). Each solve
# is its own process, so that the peak RSS is that solve's. The machine is shared: the load average at
# each run is recorded beside it.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
new=${OTFLUID_BUILD:-$root/build}
base=${OTFLUID_BASELINE_BUILD:-/work/base/build}
name=${OTFLUID_BASELINE_NAME:-9271412}
results=$root/benchmarks/results
runs_csv=$results/vs_${name}_runs.csv
summary_csv=$results/vs_${name}_summary.csv
repeats=3
sections="cold,diagram,warm"
while [ $# -gt 0 ]; do
    case $1 in
        --with-1e6) sections="$sections,1e6" ;;
        --only) shift; sections=$1 ;;
        -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "vs_baseline.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
for b in "$new" "$base"; do
    for p in otfluid-bench-solvers otfluid-bench-diagram; do
        [ -x "$b/benchmarks/$p" ] || { echo "vs_baseline.sh: $b/benchmarks/$p is missing (build it first)" >&2; exit 2; }
    done
done
has() { case ",$sections," in *",$1,"*) return 0 ;; *) return 1 ;; esac; }
mkdir -p "$results"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -f "$runs_csv" ] || echo "section,build,case,n,run,seconds,evaluations,diagram_seconds,factorisation_seconds,final_error,peak_rss_bytes,load,commit,date" >"$runs_csv"
commit_of() { if [ "$1" = "$base" ]; then echo "$name"; else git -C "$root" rev-parse --short HEAD; fi; }
load() { cut -d' ' -f1 /proc/loadavg; }
stamp() { date -u +%Y-%m-%dT%H:%M:%SZ; }

# One cold solve: `goal` (its CSV's seconds are the solve's own profile.total_ms), under /usr/bin/time.
cold() {  # build label problem n run
    local b=$1 label=$2 problem=$3 n=$4 run=$5 l
    l=$(load)
    /usr/bin/time -f "%M" -o "$tmp/time" "$b/benchmarks/otfluid-bench-solvers" --threads 2 goal --problem "$problem" \
        --n "$n" --tolerance 1e-6 --out "$tmp/goal.csv" 2>/dev/null
    local kib; kib=$(tail -1 "$tmp/time")
    # goal's columns: …,evaluations(10),newton_steps,rejected_steps,seconds(13),diagram_seconds,factorisation_seconds,final_error(16),…
    tail -1 "$tmp/goal.csv" | awk -F, -v s=cold -v b="$label" -v c="$problem" -v n="$n" -v r="$run" -v k="$kib" \
        -v l="$l" -v m="$(commit_of "$b")" -v d="$(stamp)" \
        '{printf "%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%d,%s,%s,%s\n", s,b,c,n,r,$13,$10,$14,$15,$16,k*1024,l,m,d}' >>"$runs_csv"
    rm -f "$tmp/goal.csv"
}

if has cold; then
    for problem in uniform blob; do
        for n in 10000 100000; do
            for run in $(seq 1 $repeats); do
                echo "cold $problem N=$n run $run" >&2
                cold "$base" baseline "$problem" "$n" "$run"
                cold "$new" this "$problem" "$n" "$run"
            done
        done
    done
fi
if has 1e6; then
    echo "cold uniform N=1000000 (once per build)" >&2
    cold "$base" baseline uniform 1000000 1
    cold "$new" this uniform 1000000 1
fi

# One diagram against a bare CGAL insertion of the same points, 1 thread (the insertion is serial, and the
# second core is the one other jobs take): Google Benchmark's median of 3 repetitions, per program run.
if has diagram; then
    for run in $(seq 1 $repeats); do
        for b in "$base" "$new"; do
            label=this; [ "$b" = "$base" ] && label=baseline
            echo "diagram $label run $run" >&2
            l=$(load)
            OMP_NUM_THREADS=1 "$b/benchmarks/otfluid-bench-diagram" \
                --benchmark_filter='^bench_(diagram/cgal|insert_only/cgal_insert_only)_(no_air|air)/(10000|100000)/' \
                --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_min_time=0.2 \
                --benchmark_format=csv 2>/dev/null >"$tmp/diagram.csv"
            # rows like "bench_diagram/cgal_air/100000/real_time_median",…,real_time,cpu_time,time_unit,…
            grep '_median"' "$tmp/diagram.csv" | awk -F, -v b="$label" -v r="$run" -v l="$l" -v m="$(commit_of "$b")" \
                -v d="$(stamp)" '{gsub(/"/, "", $1); split($1, p, "/"); u=$5; f=(u=="ms")?1e-3:(u=="us")?1e-6:(u=="ns")?1e-9:1;
                    printf "diagram,%s,%s,%s,%s,%.6g,,,,,,%s,%s,%s\n", b, p[2], p[3], r, $3*f, l, m, d}' >>"$runs_csv"
        done
    done
fi

# A warm solve inside a simulation: the dam break at 10⁵ particles, the preset's tolerance and warm start;
# the solve of every step after the first (the first follows the layout's cold solve).
if has warm; then
    for run in $(seq 1 $repeats); do
        for b in "$base" "$new"; do
            label=this; [ "$b" = "$base" ] && label=baseline
            echo "warm dam-break $label run $run" >&2
            l=$(load)
            "$b/benchmarks/otfluid-bench-solvers" --threads 2 simulation --preset dam-break --particles 100000 --steps 4 \
                --out "$tmp/sim.csv" 2>/dev/null
            # simulation's columns: particles,step,status,evaluations(4),newton_steps,solve_ms(6),error(7),…
            awk -F, -v b="$label" -v r="$run" -v l="$l" -v m="$(commit_of "$b")" -v d="$(stamp)" \
                'NR > 2 {printf "warm,%s,dam-break step %s,%s,%s,%.6g,%s,,,%s,,%s,%s,%s\n", b, $2, $1, r, $6/1000, $4, $7, l, m, d}' \
                "$tmp/sim.csv" >>"$runs_csv"
            rm -f "$tmp/sim.csv"
        done
    done
fi

# The medians per (section, case, n) and build, and baseline / this.
/usr/bin/python3 -s - "$runs_csv" "$summary_csv" <<'EOF'
import csv, statistics, sys
from datetime import datetime, timedelta
rows = list(csv.DictReader(open(sys.argv[1])))
# The runs file keeps every run of every commit; each case's medians are those of its newest measurement:
# the runs of the newest commit measured for it, and the baseline's runs interleaved with them (within ten
# minutes of their span), never a mix of older sessions under another load.
when = lambda r: datetime.strptime(r["date"], "%Y-%m-%dT%H:%M:%SZ")
grouped = {}
for r in rows:
    grouped.setdefault((r["section"], r["case"].split(" step ")[0], r["n"]), []).append(r)
cases = {}
for key, rs in grouped.items():
    mine = [r for r in rs if r["build"] == "this"]
    if not mine:
        continue
    newest = max(mine, key=when)["commit"]
    mine = [r for r in mine if r["commit"] == newest]
    start, end = min(map(when, mine)) - timedelta(minutes=10), max(map(when, mine)) + timedelta(minutes=10)
    base = [r for r in rs if r["build"] == "baseline" and start <= when(r) <= end]
    cases[key] = {"baseline": base, "this": mine}
def med(rs, field):
    vals = [float(r[field]) for r in rs if r[field] not in ("", None)]
    return statistics.median(vals) if vals else None
with open(sys.argv[2], "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["section", "case", "n", "runs_baseline", "runs_this", "seconds_baseline", "seconds_this", "speedup",
                "evaluations_baseline", "evaluations_this", "peak_rss_bytes_baseline", "peak_rss_bytes_this",
                "final_error_baseline", "final_error_this", "load_median"])
    for (section, case, n), b in sorted(cases.items()):
        sb, st = med(b["baseline"], "seconds"), med(b["this"], "seconds")
        fmt = lambda x: "" if x is None else "%.4g" % x
        w.writerow([section, case, n, len(b["baseline"]), len(b["this"]), fmt(sb), fmt(st),
                    fmt(sb / st) if sb and st else "", fmt(med(b["baseline"], "evaluations")), fmt(med(b["this"], "evaluations")),
                    fmt(med(b["baseline"], "peak_rss_bytes")), fmt(med(b["this"], "peak_rss_bytes")),
                    fmt(med(b["baseline"], "final_error")), fmt(med(b["this"], "final_error")),
                    fmt(statistics.median(float(r["load"]) for r in b["baseline"] + b["this"]))])
    # One diagram over a bare insertion of the same points, per build (the goal's ratio).
    for build in ("baseline", "this"):
        for air in ("no_air", "air"):
            for n in sorted({k[2] for k in cases if k[0] == "diagram"}, key=int):
                d = cases.get(("diagram", "cgal_" + air, n), {}).get(build, [])
                i = cases.get(("diagram", "cgal_insert_only_" + air, n), {}).get(build, [])
                if d and i:
                    w.writerow(["diagram_over_insertion", build + " " + air, n, len(d), len(i), "", "",
                                "%.4g" % (med(d, "seconds") / med(i, "seconds")), "", "", "", "", "", "", ""])
print("wrote", sys.argv[2])
EOF
