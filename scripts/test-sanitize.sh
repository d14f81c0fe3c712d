#!/usr/bin/env bash
# The whole default test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (cmake -DSANDPILE_SANITIZE=ON, -fno-sanitize-recover: the first report fails its test), in
# its own build folder so that the Release build is untouched. A full build takes 20+ minutes
# on 2 cores. Usage: bash scripts/test-sanitize.sh [BUILD_DIR] (default build-asan); JOBS=N.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-asan}
jobs=${JOBS:-$(nproc)}
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1 -DNDEBUG" -DSANDPILE_SANITIZE=ON "${launcher[@]}"
cmake --build "$build" -j"$jobs"
# halt_on_error: stop at the first report; detect_leaks: leaks fail the test too.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:abort_on_error=0:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
# The default suite (not the validation studies, not SLURM: it needs root and a cluster).
ctest --test-dir "$build" --output-on-failure -j"$jobs" -LE 'validation|slurm' --timeout 3000
