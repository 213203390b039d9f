#!/usr/bin/env bash
# The validation suite in one command: builds otfluid-validate (Release, in ./build), runs every reference
# case into apps/otfluid-validate/results (about 90 minutes on a 2-core machine; --quick: the smallest
# sizes, seconds), then draws the charts into docs/img and rewrites the generated part of
# docs/validation.md.
#   bash apps/otfluid-validate/run_validation.sh [--quick] [case ...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
quick=()
cases=()
for arg in "$@"; do
  case "$arg" in
    --quick) quick=(--quick) ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) cases+=("$arg") ;;
  esac
done
[ ${#cases[@]} -eq 0 ] && cases=(all)
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$root/build" -j2 --target otfluid-validate
results="$here/results"
[ ${#quick[@]} -gt 0 ] && results="$root/build/validation-quick"
"$root/build/apps/otfluid-validate/otfluid-validate" "${cases[@]}" "${quick[@]}" --out "$results"
if [ ${#quick[@]} -eq 0 ]; then
  /usr/bin/python3 -s "$here/plot.py" "$results" "$root/docs/img" "$root/docs/validation.md"
fi
