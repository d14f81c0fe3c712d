#!/usr/bin/env bash
# The README's run command: installs what is missing, builds, and runs the main job: the
# HTTP job server with its SQLite store (var/sandpile.db), on 127.0.0.1:8080 unless
# SANDPILE_PORT says otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
exec build/bin/sandpile-server --port "${SANDPILE_PORT:-8080}" --db var/sandpile.db
