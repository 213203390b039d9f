#!/usr/bin/env bash
# ASan + UBSan (float-cast-overflow included): builds otfluid with OTFLUID_SANITIZE=ON in ./build-sanitize,
# then runs a fast subset of the test suite (the scene reader, files, CSV, dumps, pictures, and every
# test of otfluid-run, which runs the sanitized binary: presets, solve, bad input, interruption and
# resume) and a CLI smoke run. Any sanitizer report stops the program that made it, so it fails the run.
#   bash cmake/sanitize.sh            build, tests, smoke run
#   bash cmake/sanitize.sh smoke      only the smoke run (after a build)
# docs/validation.md, "Sanitizers and fuzzing", says what it found.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$here/build-sanitize"
mode="${1:-all}"
case "$mode" in all|smoke) ;; *) echo "usage: cmake/sanitize.sh [all|smoke]" >&2; exit 2 ;; esac
jobs="$(nproc 2>/dev/null || echo 2)"
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

if [[ "$mode" == all ]]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOTFLUID_SANITIZE=ON -DOTFLUID_BUILD_BENCHMARKS=OFF
  cmake --build "$build" --parallel "$jobs"
  "$build/tests/otfluid-tests" "[scene],[state_io],[csv],[files],[format],[names],[render],[cli],[docs]"
fi

app="$build/apps/otfluid-run/otfluid-run"
smoke="$build/smoke"
rm -rf "$smoke" && mkdir -p "$smoke" && cd "$smoke"
for preset in $("$app" --list-presets | cut -d' ' -f1); do
  extra=()
  # The hydrostatic presets need whole rows of their lattice: they run at their own size.
  [[ "$preset" != tank && "$preset" != rayleigh-taylor ]] && extra=(--set fluid.0.particles=80)
  "$app" --preset "$preset" "${extra[@]}" --steps 6 --frame-every 2 --dump-every 3 --image-size 64 --quiet --out "$preset"
done
"$app" --preset drop --set fluid.0.particles=80 --steps 6 --solver lbfgs --backend clipper --quiet --out lbfgs
"$app" --resume drop --steps 9 --quiet
"$app" solve --sites drop/state/step_00006.csv --fluid-volume 0.0706858 --out cells.csv --json cells.json
# Bad input exits 2 and a failing run 1; anything else (a sanitizer abort) fails the script.
for bad in "--preset nope" "--steps -1" "--set box.max=[1e308,1]" "--set fluid.0.particles=1000000000"; do
  code=0; "$app" $bad --out bad --quiet 2> /dev/null || code=$?
  [[ $code == 2 ]] || { echo "sanitize: '$bad' exited $code, not 2" >&2; exit 1; }
done
code=0; "$app" --preset drop --set fluid.0.particles=80 --set simulation.dt=0.5 --quiet --out failing 2> /dev/null || code=$?
[[ $code == 1 ]] || { echo "sanitize: the failing run exited $code, not 1" >&2; exit 1; }
echo "sanitize: no sanitizer report; the smoke run is in $smoke"
