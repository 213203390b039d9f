#!/usr/bin/env bash
# The long runs of docs/validation.md, "Long runs": every preset at its own size for 10⁴ steps, one after
# the other and niced (the machine is shared), without pictures and with a dump every 1000 steps (an
# interrupted run goes on with `otfluid-run --resume DIR`); then one line per preset from its metrics.csv:
# the rows, whether the run completed, the largest relative deviation of the fluid volume (Σ cell areas)
# from the scene's, the largest relative area error, the final kinetic and total energies, the wall time.
#   benchmarks/long_runs.sh [--steps N] [--out DIR] [PRESET...]
# The program is the README's build (build/apps/otfluid-run/otfluid-run); DIR defaults to ./long-runs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
app=$root/build/apps/otfluid-run/otfluid-run
steps=10000
out=$root/long-runs
presets=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --steps) steps=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) presets+=("$1"); shift ;;
  esac
done
[[ -x $app ]] || { echo "long_runs: build first (cmake --build build): no $app" >&2; exit 2; }
((${#presets[@]})) || mapfile -t presets < <("$app" --list-presets | cut -d' ' -f1)
mkdir -p "$out"
for preset in "${presets[@]}"; do
  folder=$out/$preset
  start=$(date +%s)
  code=0
  if [[ -f $folder/metrics.csv ]]; then
    nice -n 10 "$app" --resume "$folder" --steps "$steps" --quiet || code=$?
  else
    nice -n 10 "$app" --preset "$preset" --steps "$steps" --no-frames --no-gif --dump-every 1000 --quiet --out "$folder" || code=$?
  fi
  echo "$preset $code $(( $(date +%s) - start ))" >> "$out/runs.txt"
done
/usr/bin/python3 -s - "$out" "$steps" "${presets[@]}" <<'PY'
import csv, math, sys, tomllib
out, steps, presets = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def area(shape):
    if shape["shape"] == "disk": return math.pi * shape["radius"] ** 2
    return (shape["max"][0] - shape["min"][0]) * (shape["max"][1] - shape["min"][1])
print("| preset | particles | rows | status | max \\|V − V₀\\| / V₀ | max area error | final kinetic | final total energy |")
print("|---|---|---|---|---|---|---|---|")
for preset in presets:
    folder = f"{out}/{preset}"
    scene = tomllib.load(open(f"{folder}/scene.toml", "rb"))
    volume = sum(area(s) for f in scene["fluid"] for s in f["region"])
    box = scene["box"]
    box_area = (box["max"][0] - box["min"][0]) * (box["max"][1] - box["min"][1])
    volume = min(volume, box_area)
    rows = list(csv.DictReader(open(f"{folder}/metrics.csv")))
    finite = all(math.isfinite(float(v)) for r in rows for k, v in r.items() if k != "solver")
    deviation = max(abs(float(r["fluid_volume"]) - volume) / volume for r in rows)
    error = max(float(r["max_relative_area_error"]) for r in rows)
    summary = open(f"{folder}/summary.json").read()
    status = "ok" if '"status": "ok"' in summary else ("failed" if '"status": "failed"' in summary else "interrupted")
    particles = sum(f["particles"] for f in scene["fluid"])
    last = rows[-1]
    print(f"| {preset} | {particles} | {len(rows)} | {status}{'' if finite else ' (non-finite!)'} | {deviation:.2e} | "
          f"{error:.2e} | {float(last['kinetic_energy']):.4g} | {float(last['total_energy']):.4g} |")
PY
