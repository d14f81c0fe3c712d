#!/usr/bin/env bash
# Installs the build and test dependencies from Debian's packages (Debian 12), only what is
# missing, so the README's commands work on a fresh machine. Run as root.
set -euo pipefail
pkgs=(build-essential cmake pkg-config libeigen3-dev libfftw3-dev libcpp-httplib-dev
      nlohmann-json3-dev libsqlite3-dev libgtest-dev libgmock-dev libbenchmark-dev
      python3-numpy python3-scipy)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
