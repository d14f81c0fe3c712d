#!/usr/bin/env bash
# Side-by-side speed of sandpile and LAMMPS (gran/hooke/history) on the settled 3D pile of
# the paper's §6 (plate diameter 30), one core each, in one run, using the LAMMPS inputs in
# ../shared/peer/lammps. As scripts/bench-vs-lammps.sh does for 2D: the two codes run in turn,
# ROUNDS times, and the medians and their ratio are printed. Particles are counted as LAMMPS
# counts them (the fixed ones included: LAMMPS's plate spheres, our rim spheres).
#   bash scripts/bench3d-vs-lammps.sh [LAMMPS_STEPS] [ROUNDS]     (defaults 20000, 3)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-20000}
rounds=${2:-3}
peer=${PEER_DIR:-../shared/peer/lammps}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$peer"/*.lmp "$work"/
(cd "$work" && lmp -in in.pile3d_build.lmp -var model hooke -log none > build.out)
out="$work/rates.txt"
for r in $(seq "$rounds"); do
  (cd "$work" && lmp -in in.pile3d_time.lmp -var nsteps "$steps" -var model hooke -log none > time.out)
  line=$(grep -P 'Loop time of \S+ on 1 procs for \d+ steps with \d+ atoms' "$work/time.out" | tail -1)
  echo "lammps $(echo "$line" | awk '{print $12 * $9 / $4, $12}')" >> "$out"
  build/bin/sandpile-bench --json --scene w30_3d_settled --steps "$steps" --repeats 1 |
    python3 -c "import json,sys; d=json.load(sys.stdin)['scenes']['w30_3d_settled']; print('sandpile', d['median'], d['particles'])" >> "$out"
  tail -2 "$out"
done
python3 - "$out" <<'PY'
import statistics, sys
rates = {}
for line in open(sys.argv[1]):
    code, rate, n = line.split()
    rates.setdefault(code, []).append((float(rate), float(n)))
l = statistics.median(r for r, _ in rates["lammps"])
s = statistics.median(r for r, _ in rates["sandpile"])
print(f"3D w30 settled: LAMMPS {l:.3g} ({rates['lammps'][0][1]:.0f} atoms), "
      f"sandpile {s:.3g} ({rates['sandpile'][0][1]:.0f} particles), ratio {s / l:.2f}")
PY
