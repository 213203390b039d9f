#!/usr/bin/env bash
# Builds otfluid's libFuzzer targets with clang (ASan + UBSan + coverage, OTFLUID_FUZZ=ON) and runs each for
# a while on its seed corpus: fuzz_scene (scene files; seeds: scenes/*.toml and fuzz/corpus/scene, small
# scenes the target lays out and steps), fuzz_overrides (--set lines
# on the drop preset), fuzz_csv (CSV tables), fuzz_state_dump (state dumps); the scene targets with the
# dictionary fuzz/toml.dict.
#   bash fuzz/run_fuzzers.sh [--seconds N] [--build DIR] [TARGET...]
# N: seconds per target (default 60); DIR: the build folder (default ./build-fuzz), where the growing corpus
# (DIR/corpus/TARGET) and any finding (DIR/findings/TARGET-crash-…, replay with DIR/fuzz/fuzz_TARGET FILE)
# are kept. Exit 0: nothing found; 1: a finding or a failed build; 77: no clang++ or libFuzzer (the ctest
# test fuzz_smoke is then skipped). docs/validation.md, "Sanitizers and fuzzing".
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds=60
build="$here/build-fuzz"
targets=()
while (($#)); do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,12p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=(scene overrides csv state_dump)

if ! command -v clang++ > /dev/null; then echo "run_fuzzers: no clang++: skipped" >&2; exit 77; fi
probe="$(mktemp -d)"
trap 'rm -rf "$probe"' EXIT
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' > "$probe/p.cpp"
if ! clang++ -fsanitize=fuzzer "$probe/p.cpp" -o "$probe/p" 2> /dev/null; then
  echo "run_fuzzers: clang++ cannot link libFuzzer (Debian: libfuzzer-14-dev): skipped" >&2; exit 77
fi

jobs="$(nproc 2>/dev/null || echo 2)"
cmake -S "$here" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOTFLUID_FUZZ=ON \
  -DOTFLUID_USE_OPENMP=OFF -DOTFLUID_BUILD_TESTS=OFF -DOTFLUID_BUILD_APPS=OFF -DOTFLUID_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build "$build" --parallel "$jobs" --target $(printf 'fuzz_%s ' "${targets[@]}")

mkdir -p "$build/findings"
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
for target in "${targets[@]}"; do
  seeds=("$here/fuzz/corpus/$target")
  dict=()
  case "$target" in
    scene) seeds+=("$here/scenes"); dict=(-dict="$here/fuzz/toml.dict") ;;
    overrides) dict=(-dict="$here/fuzz/toml.dict") ;;
  esac
  corpus="$build/corpus/$target"
  mkdir -p "$corpus"
  echo "run_fuzzers: fuzz_$target for ${seconds} s (seeds: ${seeds[*]#$here/})"
  if ! "$build/fuzz/fuzz_$target" "${dict[@]}" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$build/findings/$target-" "$corpus" "${seeds[@]}" \
      > "$build/findings/$target.log" 2>&1; then
    echo "run_fuzzers: fuzz_$target found a problem; the input is in $build/findings/, the log:" >&2
    tail -n 40 "$build/findings/$target.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$build/findings/$target.log" | tr '\n' ' '
    echo
  fi
done
exit $status
