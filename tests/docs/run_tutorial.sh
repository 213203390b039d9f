#!/usr/bin/env bash
# Runs every ```sh block of docs/tutorial.md, in order, in an empty folder, with the built otfluid-run first
# on PATH: the tutorial's commands work as written. Usage: run_tutorial.sh TUTORIAL.md OTFLUID_RUN WORK_DIR
set -euo pipefail
tutorial="$1"
program="$2"
work="$3"
rm -rf "$work"
mkdir -p "$work/bin"
ln -s "$program" "$work/bin/otfluid-run"
script="$work/tutorial.sh"
{
  echo 'set -euo pipefail'
  awk '/^```sh$/ { inside = 1; next } /^```$/ { inside = 0; next } inside { print }' "$tutorial"
} > "$script"
blocks=$(grep -c '^```sh$' "$tutorial")
if [[ "$blocks" -lt 4 ]]; then
  echo "run_tutorial.sh: expected the tutorial's four sh blocks, found $blocks" >&2
  exit 1
fi
cd "$work"
PATH="$work/bin:$PATH" bash "$script"
# What the tutorial says the commands leave behind.
for file in first/animation.gif first/summary.json my-dam/metrics.csv dam-250/metrics.csv dam-1000/metrics.csv \
            pv/vtk/cells.pvd pv/vtk/particles.pvd; do
  [[ -s "$file" ]] || { echo "run_tutorial.sh: $file is missing or empty" >&2; exit 1; }
done
header=$(head -n 1 my-dam/metrics.csv)
[[ "$header" == *,front,right_wall_x,right_wall_y ]] || { echo "run_tutorial.sh: my-dam/metrics.csv lacks the probe columns: $header" >&2; exit 1; }
rows=$(($(wc -l < my-dam/metrics.csv) - 1))
[[ "$rows" -eq 51 ]] || { echo "run_tutorial.sh: my-dam ran $rows rows, the tutorial says 50 steps" >&2; exit 1; }
echo "run_tutorial.sh: the tutorial's commands ran as written"
