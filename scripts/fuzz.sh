#!/usr/bin/env bash
# Fuzzes the four parsers of untrusted input (tests/fuzz_test.cpp: the job spec, the sweep
# request, the checkpoint loader, the pile cache's loader) under AddressSanitizer +
# UndefinedBehaviorSanitizer: builds fuzz_test in the sanitizer build and runs INPUTS mutated inputs per target (default 1e5).
# Prints each target's count; exits non-zero on the first crash, sanitizer report or
# unexpected exception (the input is kept in $SANDPILE_FUZZ_OUT, default build-asan/fuzz).
# Usage: bash scripts/fuzz.sh [INPUTS] [SEED]; BUILD=dir (default build-asan), JOBS=N.
set -euo pipefail
cd "$(dirname "$0")/.."
inputs=${1:-100000}
seed=${2:-1}
build=${BUILD:-build-asan}
jobs=${JOBS:-$(nproc)}
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -DNDEBUG" -DSANDPILE_SANITIZE=ON "${launcher[@]}"
fi
cmake --build "$build" -j"$jobs" --target fuzz_test
export SANDPILE_FUZZ_OUT=${SANDPILE_FUZZ_OUT:-$build/fuzz}
mkdir -p "$SANDPILE_FUZZ_OUT"
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
start=$(date +%s)
status=0
SANDPILE_FUZZ_INPUTS=$inputs SANDPILE_FUZZ_SEED=$seed "$build/bin/fuzz_test" > "$SANDPILE_FUZZ_OUT/report.txt" 2>&1 || status=$?
grep -E '^fuzz |FAILED|Failure|threw|ERROR: |runtime error' "$SANDPILE_FUZZ_OUT/report.txt" || true
if [ "$status" -ne 0 ] || ! grep -q 'PASSED' "$SANDPILE_FUZZ_OUT/report.txt"; then
  echo "fuzz.sh: FAILED (exit $status; see $SANDPILE_FUZZ_OUT/report.txt)" >&2
  exit 1
fi
echo "fuzz.sh: $inputs inputs per target, seed $seed, 0 crashes, $(( $(date +%s) - start )) s"
