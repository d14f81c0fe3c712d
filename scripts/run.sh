#!/usr/bin/env bash
# The README's run command: installs what is missing, builds, and runs the main job.
# Until the HTTP server lands, the main job is the engine CLI on the quick example.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
build/bin/sandpile-run api/examples/quick-2d.json --out out/quick
