#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs the default test
# suite (every test but the long validation studies, which carry the ctest label
# "validation" and run with: ctest --test-dir build -L validation).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --with-slurm
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE validation
