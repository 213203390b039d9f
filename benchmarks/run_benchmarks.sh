#!/usr/bin/env bash
# Builds the benchmarks (Release, into build-bench/) and runs all of them, writing CSVs into
# benchmarks/results/, then draws the charts into docs/img/ (benchmarks/plot.py). docs/benchmarks.md
# describes every file and the numbers of the committed run.
#
#   benchmarks/run_benchmarks.sh                 everything (about 15 minutes on 2 cores, plus the build)
#   benchmarks/run_benchmarks.sh --quick         N ≤ 10⁴ only, short caps: checks the pipeline in ~4 minutes
#   benchmarks/run_benchmarks.sh --snapshot      build the library as committed (git archive HEAD) plus the
#                                                work tree's benchmarks/, not the work tree's library sources
#                                                (in build-bench/snapshot-source, built in build-bench/snapshot)
#   benchmarks/run_benchmarks.sh --only goals,simulation    rerun some sections (names as in sections.csv);
#                                                the other sections' CSVs are kept
#
# The `comparison` section also builds the baseline, commit f5c63f4 (git archive, in build-bench/baseline),
# and runs it on the very same points as the library measured: both through `otfluid-run solve` on one
# sites CSV per problem, taking the solve's own time (f5c63f4 prints it only to a terminal: run under
# script(1)) and the peak memory of the process (/usr/bin/time).
#
# Every section's start time, load average and duration go to results/sections.csv: the machine is
# shared, and a number measured under load is only comparable with the load beside it.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-bench
results=$root/benchmarks/results
python=/usr/bin/python3   # the system Python, which has matplotlib
quick=0
snapshot=0
only=""
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --quick) quick=1 ;;
    --snapshot) snapshot=1 ;;
    --only) [[ $# -ge 2 ]] || { echo "run_benchmarks: --only needs a list of sections" >&2; exit 2; }; only=$2; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "run_benchmarks: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
wanted() { [[ -z $only || ",$only," == *",$1,"* ]]; }

source_dir=$root
if [[ $snapshot == 1 ]]; then
  # Others edit the library while benchmarks run: measure the committed library instead (its own
  # source and build folders under build-bench/).
  source_dir=$root/build-bench/snapshot-source
  build=$root/build-bench/snapshot
  rm -rf "$source_dir"
  mkdir -p "$source_dir"
  git -C "$root" archive HEAD | tar -x -C "$source_dir"
  tar -C "$root" --exclude=results -cf - benchmarks | tar -C "$source_dir" -xf -
fi

# Others edit the library concurrently: a failed build is retried after a minute, twice.
for attempt in 1 2 3; do
  if cmake -S "$source_dir" -B "$build" -DCMAKE_BUILD_TYPE=Release -DOTFLUID_BUILD_TESTS=OFF >/dev/null &&
     cmake --build "$build" -j2 --target otfluid-bench-diagram otfluid-bench-solvers otfluid-run; then
    break
  fi
  [[ $attempt == 3 ]] && { echo "run_benchmarks: the build failed three times" >&2; exit 1; }
  echo "run_benchmarks: build failed, retrying in 60 s" >&2
  sleep 60
done

bench_diagram=$build/benchmarks/otfluid-bench-diagram
bench=$build/benchmarks/otfluid-bench-solvers
run=$build/apps/otfluid-run/otfluid-run
baseline_commit=f5c63f4
baseline_run=${OTFLUID_BASELINE_RUN:-$root/build-bench/baseline/apps/otfluid-run/otfluid-run}
mkdir -p "$results"
[[ -z $only ]] && rm -f "$results"/*.csv "$results"/*.txt "$results"/*.json "$results"/*.md

{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)${only:+ (sections: $only)}"
  if [[ $snapshot == 1 ]]; then
    echo "library: commit $(git -C "$root" rev-parse --short HEAD) as committed (--snapshot)"
  else
    echo "library: work tree at commit $(git -C "$root" rev-parse --short HEAD); modified: $(git -C "$root" status --short -- libotfluid scenes | tr '\n' ' ')"
  fi
  echo "cpu: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores)"
  echo "memory: $(free -g | awk '/^Mem:/ {print $2 " GiB"}')"
  echo "compiler: $(c++ --version | head -1)"
  echo "shared machine: other engineers' builds and tests may run at the same time (see sections.csv)"
} >> "$results/machine.txt"

[[ -f $results/sections.csv ]] || echo "section,started,load_1min_before,seconds" > "$results/sections.csv"
section_name=""
section_start=0
begin() {
  section_name=$1
  # A rerun section replaces its row.
  grep -v "^$1," "$results/sections.csv" > "$results/sections.tmp" || true
  mv "$results/sections.tmp" "$results/sections.csv"
  section_start=$(date +%s.%N)
  echo "== $section_name (load $(cut -d' ' -f1 /proc/loadavg))" >&2
  section_load=$(cut -d' ' -f1 /proc/loadavg)
  section_clock=$(date -u +%H:%M:%S)
}
end() {
  local now
  now=$(date +%s.%N)
  echo "$section_name,$section_clock,$section_load,$(echo "$now - $section_start" | bc)" >> "$results/sections.csv"
}

# 1. One power diagram, CGAL against the clipper baseline (Google Benchmark; 3 repetitions, medians).
if wanted diagram; then
  begin diagram
  # With 2 threads (as everything else) and with 1, which a contended machine disturbs much less.
  for threads in 2 1; do
    OMP_NUM_THREADS=$threads "$bench_diagram" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
      --benchmark_min_time=0.3 $([[ $quick == 1 ]] && echo "--benchmark_filter=/(100|300|1000)/") \
      --benchmark_out="$results/diagram_${threads}thread.csv" --benchmark_out_format=csv >/dev/null
  done
  end
fi

# 2. Evaluations and seconds to each tolerance, per (method, N, start); one CSV pair per section.
starts="cold cold-air warm-grid warm-random"
conv() {
  "$bench" --threads 2 convergence --out "$results/convergence_$section_name.csv" \
    --history "$results/history_$section_name.csv" "$@"
}
clear_conv() { rm -f "$results/convergence_$1.csv" "$results/history_$1.csv"; }
if wanted newton; then
  clear_conv newton
  begin newton
  for n in 1000 10000 $([[ $quick == 1 ]] || echo 100000); do
    for start in $starts; do conv --method newton --n "$n" --start "$start" --max-evaluations 500; done
  done
  end
fi
if wanted lbfgs-1e3; then
  clear_conv lbfgs-1e3
  begin lbfgs-1e3
  for start in $starts; do conv --method lbfgs --n 1000 --start "$start" --max-evaluations 3000; done
  end
fi
if wanted lbfgs-1e4; then
  clear_conv lbfgs-1e4
  begin lbfgs-1e4
  for start in $starts; do
    if [[ $quick == 1 ]]; then conv --method lbfgs --n 10000 --start "$start" --max-evaluations 100
    # Reruns expected above 25 s are attributed proportionally instead (the timing column says which).
    else conv --method lbfgs --n 10000 --start "$start" --max-evaluations 3000 --rerun-budget 25; fi
  done
  end
fi
if [[ $quick == 0 ]] && wanted lbfgs-1e5; then
  # N = 10⁵: one run each, time ∝ evaluations; about 3 minutes of L-BFGS in all.
  clear_conv lbfgs-1e5
  begin lbfgs-1e5
  conv --method lbfgs --n 100000 --start cold --timing proportional --max-evaluations 600 --time-cap 90
  conv --method lbfgs --n 100000 --start warm-grid --timing proportional --max-evaluations 600 --time-cap 40
  conv --method lbfgs --n 100000 --start cold-air --timing proportional --max-evaluations 600 --time-cap 25
  conv --method lbfgs --n 100000 --start warm-random --timing proportional --max-evaluations 600 --time-cap 25
  end
fi

# 3. The goals: Newton cold starts on the two problems, 2 threads; one process per (problem, N) so that
#    ru_maxrss is that solve's peak. The blob at N = 10⁶ is stopped after 20 minutes if it has not finished.
if wanted goals; then
  rm -f "$results/goals.csv" "$results/newton_split.csv"
  begin goals
  goal() { "$bench" --threads 2 goal --out "$results/goals.csv" --split "$results/newton_split.csv" "$@"; }
  for problem in uniform blob; do
    goal --problem $problem --n 10000 --tolerance 1e-6 --tolerance 1e-10
    if [[ $quick == 0 ]]; then
      goal --problem $problem --n 100000 --tolerance 1e-6 --tolerance 1e-10
      if ! timeout 1200 "$bench" --threads 2 goal --problem $problem --n 1000000 --tolerance 1e-6 --out "$results/goals.csv" \
           --split "$results/newton_split.csv"; then
        echo "1000000,$problem,cholmod,armijo,cold,1e-06,1,timeout,\"stopped by timeout 1200 s\",,,,,,,,," >> "$results/goals.csv"
      fi
    fi
  done
  end
fi

# 3b. Each Newton linear solver on the uniform problem, cold start to 1e-6 (the chart of seconds against N).
#     Eigen's conjugate gradient stops at N = 10⁵ (45 s there at f5c63f4), SimplicialLDLT and BoomerAMG
#     at N = 10⁶ are stopped after 10 minutes.
if wanted linear-solvers; then
  rm -f "$results/linear_solvers.csv"
  begin linear-solvers
  for n in 10000 $([[ $quick == 1 ]] || echo 100000 1000000); do
    for solver in cholmod boomeramg cholesky conjugate_gradient; do
      [[ $solver == conjugate_gradient && $n -gt 100000 ]] && continue
      timeout 600 "$bench" --threads 2 goal --n "$n" --tolerance 1e-6 --linear-solver "$solver" \
        --out "$results/linear_solvers.csv" || echo "$n,uniform,$solver,armijo,cold,1e-06,1,timeout,\"stopped by timeout 600 s\",,,,,,,,," >> "$results/linear_solvers.csv"
    done
  done
  end
fi

# 3c. The blob's damping: Armijo on the dual against KMT's ℓ2 test, from the fitted cold start (N8) and from
#     λ/π ("balls", sdot's start and otfluid's before the fit), with each solve's errors and step sizes.
if wanted line-search; then
  rm -f "$results/line_search.csv" "$results/line_search_history.csv"
  begin line-search
  for n in 10000 $([[ $quick == 1 ]] || echo 100000); do
    for line_search in armijo kmt; do
      for start in cold balls; do
        "$bench" --threads 2 goal --problem blob --n "$n" --tolerance 1e-6 --line-search $line_search --start $start \
          --out "$results/line_search.csv" --history "$results/line_search_history.csv"
      done
    done
  done
  end
fi

# 3d. The same points with f5c63f4 and with this library, through `otfluid-run solve`, interleaved, 3 times
#     each (the blob at N = 10⁶ once, with this library only: f5c63f4 would take hours).
if wanted comparison; then
  begin comparison
  for attempt in 1 2 3; do
    if [[ -x $baseline_run ]] || {
         rm -rf "$root/build-bench/baseline-source" && mkdir -p "$root/build-bench/baseline-source" &&
         git -C "$root" archive $baseline_commit | tar -x -C "$root/build-bench/baseline-source" &&
         cmake -S "$root/build-bench/baseline-source" -B "$root/build-bench/baseline" -DCMAKE_BUILD_TYPE=Release \
           -DOTFLUID_BUILD_TESTS=OFF >/dev/null &&
         cmake --build "$root/build-bench/baseline" -j2 --target otfluid-run >/dev/null; }; then
      break
    fi
    [[ $attempt == 3 ]] && { echo "run_benchmarks: the baseline build failed three times" >&2; exit 1; }
    sleep 60
  done
  echo "version,problem,n,repeat,status,evaluations,seconds,peak_rss_kib,load_1min_before" > "$results/comparison.csv"
  points=$(mktemp -d /tmp/otfluid-bench-points.XXXXXX)
  compare() {  # problem n repeats versions...
    local problem=$1 n=$2 repeats=$3; shift 3
    local sites=$points/${problem}_$n.csv volume=()
    [[ $problem == blob ]] && volume=(--fluid-volume 0.5)
    "$bench" goal --problem "$problem" --n "$n" --write-sites "$sites"
    for repeat in $(seq 1 "$repeats"); do
      for version in "$@"; do
        local load log=$points/log.txt status evaluations seconds peak
        load=$(cut -d' ' -f1 /proc/loadavg)
        if [[ $version == current ]]; then
          # A failed solve must not be read from the previous one's files.
          rm -f "$points/out.csv" "$points/summary.json"
          OMP_NUM_THREADS=2 /usr/bin/time -f "peak_kib %M" -o "$points/time.txt" "$run" solve --sites "$sites" "${volume[@]}" \
            --tolerance 1e-6 --out "$points/out.csv" --json "$points/summary.json" > /dev/null 2> "$log" || true
          [[ -f $points/summary.json ]] || { cat "$log" >&2; echo "run_benchmarks: solve failed" >&2; exit 1; }
          status=$($python -c "import json,sys; print(json.load(open(sys.argv[1]))['status'])" "$points/summary.json")
          evaluations=$($python -c "import json,sys; print(json.load(open(sys.argv[1]))['evaluations'])" "$points/summary.json")
          seconds=$($python -c "import json,sys; print(json.load(open(sys.argv[1]))['profile']['total_ms'] / 1000)" "$points/summary.json")
        else
          # f5c63f4 reports its solve only to a terminal.
          OMP_NUM_THREADS=2 script -qec "/usr/bin/time -f 'peak_kib %M' -o $points/time.txt $baseline_run solve \
            --sites $sites ${volume[*]} --tolerance 1e-6 --out $points/out.csv" /dev/null > "$log" 2>&1 || true
          status=$(grep -q "solve: converged" "$log" && echo converged || echo failed)
          evaluations=$(tr '\r' '\n' < "$log" | sed -n 's/.*converged, \([0-9]*\) evaluations.*/\1/p' | tail -1)
          seconds=$(tr '\r' '\n' < "$log" | sed -n 's/.*, \([0-9.]*\) s; wrote.*/\1/p' | tail -1)
        fi
        peak=$(sed -n 's/peak_kib //p' "$points/time.txt")
        echo "$version,$problem,$n,$repeat,$status,$evaluations,$seconds,$peak,$load" >> "$results/comparison.csv"
        echo "  $version $problem N=$n #$repeat: $status, $evaluations evaluations, $seconds s, peak $peak KiB" >&2
      done
    done
  }
  for problem in uniform blob; do
    compare $problem 10000 3 baseline current
    [[ $quick == 1 ]] || compare $problem 100000 3 baseline current
  done
  if [[ $quick == 0 ]]; then
    compare uniform 1000000 3 baseline current
    compare blob 1000000 1 current
  fi
  rm -rf "$points"
  end
fi

# 4. Warm-started solves inside a simulation: the dam break at 10 000 particles (and at the preset's
#    own 1000), tolerance 1e-8, 100 steps.
if wanted simulation; then
  rm -f "$results/dam_break.csv"
  begin simulation
  for particles in 1000 $([[ $quick == 1 ]] && echo 2000 || echo 10000); do
    "$bench" --threads 2 simulation --preset dam-break --particles "$particles" --steps 100 --tolerance 1e-8 \
      --out "$results/dam_break.csv"
  done
  end
fi

# 5. Threads on a shared machine: 15 dam-break steps at 10 000 particles with 1 and with 2 threads, twice
#    (diagrams below 4096 cells run without a parallel region, so a smaller N would compare nothing).
if wanted threads; then
  begin threads
  echo "threads,repeat,seconds,load_1min_before" > "$results/threads.csv"
  for repeat in 1 2; do
    for threads in 1 2; do
      load=$(cut -d' ' -f1 /proc/loadavg)
      t0=$(date +%s.%N)
      "$bench" --threads "$threads" simulation --particles "$([[ $quick == 1 ]] && echo 5000 || echo 10000)" \
        --steps 15 --tolerance 1e-8 --out - >/dev/null 2>&1
      echo "$threads,$repeat,$(echo "$(date +%s.%N) - $t0" | bc),$load" >> "$results/threads.csv"
    done
  done
  end
fi

# 6. The default scene as a whole process, 5 times; the split from each run's metrics.csv.
if wanted default-scene; then
  rm -f "$results/default_scene_runs.csv" "$results/default_scene_split.csv"
  begin default-scene
  echo "run,seconds,exit_code,load_1min_before" > "$results/default_scene_runs.csv"
  out=$(mktemp -d /tmp/otfluid-bench-run.XXXXXX)
  for k in 1 2 3 4 5; do
    load=$(cut -d' ' -f1 /proc/loadavg)
    t0=$(date +%s.%N)
    code=0
    "$run" --out "$out" --overwrite --quiet || code=$?
    t1=$(date +%s.%N)
    echo "$k,$(echo "$t1 - $t0" | bc),$code,$load" >> "$results/default_scene_runs.csv"
    $python - "$out/metrics.csv" "$k" >> "$results/default_scene_split.csv" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
cols = [c for c in rows[0] if c.endswith("_ms")]
if sys.argv[2] == "1":
    print("run,rows,diagram_evaluations," + ",".join(cols))
print(sys.argv[2] + "," + str(len(rows)) + "," + str(sum(int(r["diagram_evaluations"]) for r in rows)) + "," +
      ",".join("%.3f" % sum(float(r[c]) for r in rows) for c in cols))
EOF
  done
  cp "$out/summary.json" "$results/default_scene_summary.json"
  rm -rf "$out"
  end
fi

# 8. A simulation step in few diagrams (docs/benchmarks.md, "Simulation steps: warm starts, sub-steps, the
#    tolerance"): one thread (the presets have 1000 particles, below the parallel loops' threshold).
sim() { "$bench" --threads 1 simulation --particles 0 --steps 0 "$@"; }
if wanted warm-starts; then
  # What each solve starts from, at the presets' own tolerance and dt.
  rm -f "$results/warm_starts.csv"
  begin warm-starts
  for start in previous extrapolated predicted; do
    for preset in drop dam-break two-drops; do sim --preset "$preset" --warm-start "$start" --out "$results/warm_starts.csv"; done
  done
  end
fi
if wanted tolerance; then
  # The physical outputs against the solver tolerance; 1e-10 is the reference, and the runs at dt/2
  # (--refine 2) measure the time-discretisation error the solver's error should stay below.
  rm -f "$results/tolerance.csv"
  begin tolerance
  for preset in drop dam-break tank two-drops rayleigh-taylor course; do
    for tolerance in 1e-2 1e-3 1e-4 1e-5 1e-6 1e-7 1e-8 1e-10; do
      sim --preset "$preset" --tolerance "$tolerance" --out "$results/tolerance.csv"
    done
    sim --preset "$preset" --tolerance 1e-10 --refine 2 --out "$results/tolerance.csv"
  done
  end
fi
if wanted max-cfl; then
  # Sub-steps: cost and accuracy against a reference at dt/8 (--refine 8), at the presets' tolerance.
  rm -f "$results/max_cfl.csv"
  begin max-cfl
  for preset in drop dam-break two-drops; do
    for cfl in 0 2 1 0.5 0.25; do sim --preset "$preset" --max-cfl "$cfl" --out "$results/max_cfl.csv"; done
    sim --preset "$preset" --max-cfl 0 --refine 8 --out "$results/max_cfl.csv"
  done
  end
fi
if wanted step-goals; then
  # The goals of docs/benchmarks.md: diagrams per step on drop, dam-break (1000 and 10 000 particles) and
  # two-drops as the presets run them, and the dam break's milliseconds per step at 10 000 (2 threads).
  rm -f "$results/step_goals.csv"
  begin step-goals
  for preset in drop dam-break two-drops; do sim --preset "$preset" --out "$results/step_goals.csv"; done
  "$bench" --threads 2 simulation --preset dam-break --particles 10000 --steps 100 --out "$results/step_goals.csv"
  end
fi
if wanted step-goals-baseline; then
  # The same at f5c63f4 (its presets' tolerance 1e-6, the previous weights as warm start), with its own
  # benchmark program (OTFLUID_BASELINE_BENCH, or built from `git archive f5c63f4` into build-bench/f5c63f4).
  # Its CSV has no preset column: one file per run.
  baseline_bench=${OTFLUID_BASELINE_BENCH:-$root/build-bench/f5c63f4/benchmarks/otfluid-bench-solvers}
  if [[ ! -x $baseline_bench ]]; then
    rm -rf "$root/build-bench/f5c63f4-source" && mkdir -p "$root/build-bench/f5c63f4-source"
    git -C "$root" archive f5c63f4 | tar -x -C "$root/build-bench/f5c63f4-source"
    cmake -S "$root/build-bench/f5c63f4-source" -B "$root/build-bench/f5c63f4" -DCMAKE_BUILD_TYPE=Release \
      -DOTFLUID_BUILD_TESTS=OFF >/dev/null
    cmake --build "$root/build-bench/f5c63f4" -j2 --target otfluid-bench-solvers otfluid-run
    baseline_bench=$root/build-bench/f5c63f4/benchmarks/otfluid-bench-solvers
  fi
  rm -f "$results"/step_goals_f5c63f4_*.csv
  begin step-goals-baseline
  base() { "$baseline_bench" --threads "$1" simulation --preset "$2" --particles "$3" --steps "$4" --tolerance 1e-6 \
             --out "$results/step_goals_f5c63f4_$2_$3.csv"; }
  base 1 drop 1000 200
  base 1 dam-break 1000 300
  base 1 two-drops 500 250
  base 2 dam-break 10000 100
  end
fi
if wanted lbfgs-simulation; then
  # L-BFGS inside simulations: the README's example, and the presets with the newton/lbfgs switch.
  rm -f "$results/lbfgs_simulation.csv"
  begin lbfgs-simulation
  # A run that fails stops at its last good step: the table counts the steps completed.
  for preset in drop two-drops; do
    sim --preset "$preset" --method lbfgs --out "$results/lbfgs_simulation.csv" || echo "lbfgs $preset: failed" >&2
  done
  # The README's examples with L-BFGS: two-drops at dt = 0.002 (its preset's 250 steps) and the dam break
  # for 400 steps.
  sim --preset two-drops --method lbfgs --set simulation.dt=0.002 \
    --out "$results/lbfgs_simulation.csv" || echo "lbfgs two-drops dt 0.002: failed" >&2
  sim --preset dam-break --method lbfgs --set simulation.steps=400 \
    --out "$results/lbfgs_simulation.csv" || echo "lbfgs dam-break 400 steps: failed" >&2
  end
fi
if wanted default-scene-baseline; then
  # The default scene as a whole process, alternating this build and f5c63f4's (built from
  # `git archive f5c63f4` by the same script, into build-bench/f5c63f4), 5 runs each.
  # OTFLUID_BASELINE_RUN may name an otfluid-run already built from f5c63f4 instead.
  baseline_source=$root/build-bench/f5c63f4-source
  baseline_build=$root/build-bench/f5c63f4
  baseline_run=${OTFLUID_BASELINE_RUN:-$baseline_build/apps/otfluid-run/otfluid-run}
  if [[ ! -x $baseline_run ]]; then
    rm -rf "$baseline_source" && mkdir -p "$baseline_source"
    git -C "$root" archive f5c63f4 | tar -x -C "$baseline_source"
    cmake -S "$baseline_source" -B "$baseline_build" -DCMAKE_BUILD_TYPE=Release -DOTFLUID_BUILD_TESTS=OFF >/dev/null
    cmake --build "$baseline_build" -j2 --target otfluid-run
  fi
  begin default-scene-baseline
  echo "build,run,seconds,exit_code,diagram_evaluations,load_1min_before" > "$results/default_scene_baseline.csv"
  out=$(mktemp -d /tmp/otfluid-bench-run.XXXXXX)
  for k in 1 2 3 4 5; do
    for which in f5c63f4 this; do
      binary=$run
      [[ $which == f5c63f4 ]] && binary=$baseline_run
      load=$(cut -d' ' -f1 /proc/loadavg)
      t0=$(date +%s.%N)
      code=0
      "$binary" --out "$out/$which" --overwrite --quiet || code=$?
      t1=$(date +%s.%N)
      evaluations=$($python -c "import json,sys; print(json.load(open(sys.argv[1]))['solver_evaluations'])" "$out/$which/summary.json")
      echo "$which,$k,$(echo "$t1 - $t0" | bc),$code,$evaluations,$load" >> "$results/default_scene_baseline.csv"
    done
  done
  rm -rf "$out"
  end
fi

# Cost against accuracy of the integrators and the adaptive step, and the default scene against 9271412
# (docs/benchmarks.md, "Cost against accuracy"): its own script, which also draws its chart.
if wanted cost-accuracy; then
  begin cost-accuracy
  "$root/benchmarks/cost_accuracy.sh" "$build"
  end
fi

# 9. Charts.
$python "$root/benchmarks/plot.py" "$results" "$root/docs/img"
echo "results in $results, charts in $root/docs/img" >&2
