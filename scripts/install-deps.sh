#!/usr/bin/env bash
# Installs the build and test dependencies from Debian's packages (Debian 12), only what is
# missing, so the README's commands work on a fresh machine. Run as root.
#   --with-slurm   also slurm-wlm and munge, for the SLURM sweep test (scripts/test.sh)
set -euo pipefail
pkgs=(build-essential cmake pkg-config libeigen3-dev libfftw3-dev libcpp-httplib-dev
      nlohmann-json3-dev libsqlite3-dev libgtest-dev libgmock-dev libbenchmark-dev
      python3-numpy python3-scipy curl librsvg2-bin
      # the browser view's tests (a real browser) and the Python path (docs/python.md)
      chromium-headless-shell python3-pandas python3-matplotlib)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js with npm/npx (the OpenAPI lint runs @redocly/cli): Debian's packages, unless the
# machine already has a Node.js with npx (some images ship one that bundles npm; installing
# Debian's npm beside it would conflict).
command -v npx >/dev/null 2>&1 || missing+=(nodejs npm)
if [ "${1:-}" = --with-slurm ]; then
  for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
