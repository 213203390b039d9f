#!/usr/bin/env bash
# Cost against accuracy of the time step (docs/benchmarks.md, "Cost against accuracy: integrators and the
# adaptive step"): drop and dam-break at their own 1000 particles and old dt (0.0025, 0.003), stepped with
# symplectic Euler and velocity Verlet in fixed steps of 4 dt, 2 dt, dt and dt/2, in adaptive steps of dt at
# three max_relative_move and of 2 dt at 0.5, against a reference in fixed Verlet steps of dt/8 at tolerance
# 1e-10. One thread. Then a small stability map of both integrators, and the default scene as a whole
# process, alternating this build and the baseline build of 9271412, three runs each.
#
#   benchmarks/cost_accuracy.sh [BUILD_DIR [PARTS]]   BUILD_DIR: default build (the work tree's Release
#                                                     build); PARTS: any of sweep, stability,
#                                                     default-scene and starts, comma-separated (default:
#                                                     the first three)
#
# OTFLUID_BASELINE_9271412 names the baseline's otfluid-run (default: build-bench/9271412, built from
# `git archive 9271412` by this script). Writes benchmarks/results/cost_accuracy_steps.csv (one row per
# output step of every run) and default_scene_9271412.csv; benchmarks/plot.py turns them into the chart
# docs/img/cost_accuracy.png, results/cost_accuracy.csv and the tables of docs/benchmarks.md.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
parts=${2:-sweep,stability,default-scene}
bench=$build/benchmarks/otfluid-bench-solvers
run=$build/apps/otfluid-run/otfluid-run
results=$root/benchmarks/results
python=/usr/bin/python3
[[ -x $bench && -x $run ]] || { echo "cost_accuracy: no $bench or $run (build them first)" >&2; exit 2; }

scratch=$(mktemp -d /tmp/otfluid-cost-accuracy.XXXXXX)
trap 'rm -rf "$scratch"' EXIT
steps_csv=$results/cost_accuracy_steps.csv
# One run of a preset into the steps CSV under a label; "$@": the simulation subcommand's options.
one() {
  local preset=$1 label=$2
  shift 2
  rm -f "$scratch/run.csv"
  "$bench" --threads 1 simulation --preset "$preset" --particles 0 "$@" --out "$scratch/run.csv" 2>/dev/null ||
    echo "cost_accuracy: $preset $label failed (its rows stop at its last good step)" >&2
  "$python" -s - "$scratch/run.csv" "$preset" "$label" "$steps_csv" <<'EOF'
import csv, os, sys
source, preset, label, target = sys.argv[1:]
columns = ["step", "time", "evaluations", "substeps", "rejected_substeps", "max_relative_move", "start_error",
           "start_had_empty_cells", "com_x", "com_y", "kinetic_energy", "step_ms", "integrator", "adaptive", "dt"]
rows = list(csv.DictReader(open(source))) if os.path.exists(source) else []
new = not os.path.exists(target)
with open(target, "a", newline="") as f:
    w = csv.writer(f)
    if new:
        w.writerow(["preset", "run"] + columns)
    for r in rows:
        w.writerow([preset, label] + [r[c] for c in columns])
EOF
}

[[ ,$parts, == *,sweep,* ]] && rm -f "$steps_csv"
# The study's dt and length: the presets' before they took Verlet at 2 dt (chosen from this study).
for study in "drop 0.0025 200" "dam-break 0.003 300"; do
  [[ ,$parts, == *,sweep,* ]] || break
  read -r preset dt steps <<< "$study"
  echo "== $preset (dt $dt, $steps steps; load $(cut -d' ' -f1 /proc/loadavg))" >&2
  fixed=(--set simulation.adaptive=false)
  at_dt=(--set simulation.dt="$dt" --steps "$steps")
  one "$preset" reference --set simulation.integrator='"verlet"' "${fixed[@]}" "${at_dt[@]}" --tolerance 1e-10 --refine 8
  for integrator in euler verlet; do
    i=(--set simulation.integrator="\"$integrator\"")
    for m in 4 2; do
      one "$preset" "$integrator fixed ${m}dt" "${i[@]}" "${fixed[@]}" \
        --set simulation.dt="$("$python" -c "print($m * $dt)")" --steps $((steps / m))
    done
    one "$preset" "$integrator fixed dt" "${i[@]}" "${fixed[@]}" "${at_dt[@]}"
    one "$preset" "$integrator fixed dt/2" "${i[@]}" "${fixed[@]}" "${at_dt[@]}" --refine 2
    for move in 1 0.5 0.25; do
      one "$preset" "$integrator adaptive $move" "${i[@]}" "${at_dt[@]}" --set simulation.adaptive=true \
        --set simulation.max_relative_move=$move
    done
    one "$preset" "$integrator adaptive 0.5 2dt" "${i[@]}" --set simulation.adaptive=true \
      --set simulation.dt="$("$python" -c "print(2 * $dt)")" --steps $((steps / 2))
  done
done

# A small stability map for each integrator (docs/validation.md, "Where the methods fail", measures Euler's
# over a larger grid): the drop at 300 particles over ω dt and the softness S, 0.45 s (at least 150 steps);
# energy growth is E − E(0) above 5 % of the initial potential energy, as there.
if [[ ,$parts, == *,stability,* ]]; then
  echo "integrator,omega_dt,softness,epsilon,dt,steps_requested,steps,max_energy_growth" > "$results/stability_integrators.csv"
  for integrator in euler verlet; do
    for omega_dt in 1.0 1.5 1.9 2.2; do
      for softness in 0.05 0.2 1.0; do
        read -r epsilon dt steps < <("$python" -s -c "import math
h = math.sqrt(math.pi * 0.15**2 / 300)
eps = math.sqrt($softness * h / 9.81)
dt = $omega_dt * eps
print(repr(eps), repr(dt), max(150, round(0.45 / dt)))")
        rm -f "$scratch/map.csv"
        "$bench" --threads 1 simulation --preset drop --particles 300 --steps "$steps" \
          --set simulation.integrator="\"$integrator\"" --set simulation.epsilon="$epsilon" --set simulation.dt="$dt" \
          --out "$scratch/map.csv" 2>/dev/null || true
        "$python" -s - "$scratch/map.csv" "$integrator,$omega_dt,$softness,$epsilon,$dt,$steps" \
          >> "$results/stability_integrators.csv" <<'EOF'
import csv, os, sys
rows = list(csv.DictReader(open(sys.argv[1]))) if os.path.exists(sys.argv[1]) else []
energy = lambda r: float(r["kinetic_energy"]) + float(r["potential_energy"]) + float(r["spring_energy"])
# The first row is step 1: its energy stands for the initial one (the drop starts at rest, one step in).
growth = max((energy(r) - energy(rows[0])) / float(rows[0]["potential_energy"]) for r in rows) if rows else float("nan")
print(f"{sys.argv[2]},{len(rows)},{growth:.4g}")
EOF
      done
    done
  done
fi

# The default scene, whole process, against 9271412 (the presets' own settings, written output included).
if [[ ,$parts, == *,default-scene,* ]]; then
baseline=${OTFLUID_BASELINE_9271412:-$root/build-bench/9271412/apps/otfluid-run/otfluid-run}
if [[ ! -x $baseline ]]; then
  rm -rf "$root/build-bench/9271412-source" && mkdir -p "$root/build-bench/9271412-source"
  git -C "$root" archive 9271412 | tar -x -C "$root/build-bench/9271412-source"
  cmake -S "$root/build-bench/9271412-source" -B "$root/build-bench/9271412" -DCMAKE_BUILD_TYPE=Release \
    -DOTFLUID_BUILD_TESTS=OFF >/dev/null
  cmake --build "$root/build-bench/9271412" -j2 --target otfluid-run
fi
echo "build,run,seconds,exit_code,diagram_evaluations,load_1min_before" > "$results/default_scene_9271412.csv"
for k in 1 2 3; do
  for which in 9271412 this; do
    binary=$run
    [[ $which == 9271412 ]] && binary=$baseline
    load=$(cut -d' ' -f1 /proc/loadavg)
    t0=$(date +%s.%N)
    code=0
    "$binary" --out "$scratch/$which" --overwrite --quiet || code=$?
    t1=$(date +%s.%N)
    evaluations=$("$python" -c "import json,sys; print(json.load(open(sys.argv[1]))['solver_evaluations'])" "$scratch/$which/summary.json")
    echo "$which,$k,$(echo "$t1 - $t0" | bc),$code,$evaluations,$load" >> "$results/default_scene_9271412.csv"
  done
done
fi
# The solves after an impact (docs/math.md, (S9); docs/benchmarks.md, "Diagrams per output step after an
# impact"): the three presets as they are (two-drops also at 200 steps, past its collision) with this build,
# appended to results/splash_starts_steps.csv under the work tree's commit, then one summary row per run in
# results/splash_starts.csv: diagrams per 0.0025 s (mean, worst, after the impact) and, where the sweep has a
# reference, the errors up to its peak kinetic energy (centre of mass in box units, kinetic energy / peak).
if [[ ,$parts, == *,starts,* ]]; then
  label=$(git -C "$root" rev-parse --short HEAD)
  starts=$results/splash_starts_steps.csv
  for run in "drop 0" "dam-break 0" "two-drops 0" "two-drops 200"; do
    read -r preset steps <<< "$run"
    rm -f "$scratch/starts.csv"
    "$bench" --threads 1 simulation --preset "$preset" --particles 0 --steps "$steps" --out "$scratch/starts.csv" 2>/dev/null ||
      echo "cost_accuracy: $preset failed (its rows stop at its last good step)" >&2
    "$python" -s - "$scratch/starts.csv" "$label" "$preset" "$starts" <<'EOF'
import csv, os, sys
source, label, preset, target = sys.argv[1:]
columns = ["step", "time", "dt", "evaluations", "newton_steps", "rejected_steps", "start_had_empty_cells", "start_error",
           "max_relative_move", "step_sizes", "com_x", "com_y", "kinetic_energy"]
rows = list(csv.DictReader(open(source))) if os.path.exists(source) else []
new = not os.path.exists(target)
with open(target, "a", newline="") as f:
    w = csv.writer(f)
    if new:
        w.writerow(["build", "preset", "steps"] + columns)
    for r in rows:
        w.writerow([label, preset, len(rows)] + [r[c] for c in columns])
EOF
  done
  "$python" -s - "$starts" "$results/splash_starts.csv" "$results/cost_accuracy_steps.csv" <<'EOF'
import csv, math, statistics, sys
# argv: steps_csv summary_csv reference_steps_csv
steps, out, reference = sys.argv[1:]
ref = {}
for r in csv.DictReader(open(reference)):
    if r["run"] == "reference":
        ref.setdefault(r["preset"], {})[round(float(r["time"]), 9)] = r
runs = {}
for r in csv.DictReader(open(steps)):
    runs.setdefault((r["build"], r["preset"], r["steps"]), []).append(r)
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["build", "preset", "steps", "dt", "diagrams", "per_0.0025s_mean", "per_0.0025s_worst",
                "post_impact_from", "per_0.0025s_post_impact_mean", "hidden_starts", "com_error", "kinetic_error"])
    for (build, preset, n), rows in runs.items():
        dt = float(rows[0]["dt"])
        per = 0.0025 / dt
        ev = [int(r["evaluations"]) for r in rows]
        com = ke = ""
        if preset in ref:
            rr = ref[preset]
            peak = max(rr.values(), key=lambda q: float(q["kinetic_energy"]))
            end = float(peak["time"])
            inside = [r for r in rows if float(r["time"]) <= end + 1e-12 and round(float(r["time"]), 9) in rr]
            c = max(math.hypot(float(r["com_x"]) - float(rr[round(float(r["time"]), 9)]["com_x"]),
                               float(r["com_y"]) - float(rr[round(float(r["time"]), 9)]["com_y"])) for r in inside)
            k = max(abs(float(r["kinetic_energy"]) - float(rr[round(float(r["time"]), 9)]["kinetic_energy"])) for r in inside)
            com = f"{c:.4g}"
            ke = f"{k / float(peak['kinetic_energy']):.4g}"
            after = [r for r in rows if float(r["time"]) > end + 1e-12]
            start = f"t > {end:g} (the reference's peak kinetic energy)"
        else:
            first = next(i for i, r in enumerate(rows) if r["start_had_empty_cells"] == "1" or float(r["max_relative_move"]) > 1)
            after = rows[first:]
            start = f"step {rows[first]['step']} (the first start over a cell of relative move or hiding cells)"
        w.writerow([build, preset, n, f"{dt:g}", sum(ev), f"{statistics.mean(ev) * per:.2f}", f"{max(ev) * per:.3g}", start,
                    f"{statistics.mean(int(r['evaluations']) for r in after) * per:.2f}",
                    sum(r["start_had_empty_cells"] == "1" for r in rows), com, ke])
EOF
fi
"$python" -s "$root/benchmarks/plot.py" "$results" "$root/docs/img"
