#!/usr/bin/env bash
# Newton cold solves with the diagrams updated in place (the default), with every diagram inserted afresh
# (--no-diagram-update: the code of the commit before the update), and at 9271412, interleaved round by
# round so that the shared machine's load falls on all three alike (docs/benchmarks.md, "Diagrams
# updated, not rebuilt"). One row per solve; the seconds are the solve's own (OtProfile::total_ms).
#
#   benchmarks/diagram_update.sh BUILD_DIR BASELINE_BUILD_DIR OUT.csv [ROUNDS]
set -euo pipefail
build=$1
baseline=$2
out=$3
rounds=${4:-3}
this="$build/benchmarks/otfluid-bench-solvers"
base="$baseline/benchmarks/otfluid-bench-solvers"

echo "round,build,problem,n,status,evaluations,seconds,inserted,updated,flips,given_up,triangulation_ms,peak_mib,load" > "$out"
# One solve: its log line (otfluid-bench-solvers goal's) as a CSV row.
solve() {
    local round=$1 label=$2 binary=$3 problem=$4 n=$5
    shift 5
    local load line
    load=$(cut -d' ' -f1 /proc/loadavg)
    line=$(nice "$binary" goal --problem "$problem" --n "$n" --tolerance 1e-6 --out /dev/null "$@" 2>&1 >/dev/null | grep '^goal' | tail -1)
    local re='^goal [a-z]+ N=[0-9]+ [^:]*: ([a-z_]+), ([0-9]+) evaluations, ([0-9.e+-]+) s, peak ([0-9.e+-]+) MiB(; diagrams: ([0-9]+) inserted, ([0-9]+) updated \(([0-9]+) flips\), ([0-9]+) updates given up, ([0-9.e+-]+) ms)?'
    if [[ $line =~ $re ]]; then
        local m=("${BASH_REMATCH[@]}")
        echo "$round,$label,$problem,$n,${m[1]},${m[2]},${m[3]},${m[6]},${m[7]},${m[8]},${m[9]},${m[10]},${m[4]},$load" >> "$out"
    else
        echo "unexpected output of $binary: $line" >&2
        exit 1
    fi
}

for round in $(seq 1 "$rounds"); do
    for problem_n in "uniform 100000" "blob 10000"; do
        set -- $problem_n
        solve "$round" 9271412 "$base" "$1" "$2"
        solve "$round" rebuild "$this" "$1" "$2" --no-diagram-update
        solve "$round" update "$this" "$1" "$2"
    done
done
