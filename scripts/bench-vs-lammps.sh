#!/usr/bin/env bash
# Side-by-side speed of sandpile and LAMMPS (gran/hooke/history) on settled 2D piles, one
# core each, in one run, using the LAMMPS inputs in ../shared/peer/lammps. Prints both
# figures and their ratio. Installs Debian's lammps package if it is missing.
#   bash scripts/bench-vs-lammps.sh [STEPS]       (default 100000 LAMMPS steps)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-100000}
peer=${PEER_DIR:-../shared/peer/lammps}
command -v lmp >/dev/null || { export DEBIAN_FRONTEND=noninteractive; apt-get update -qq; apt-get install -y -qq lammps; }
[ -x build/bin/sandpile-bench ] || bash scripts/install-deps.sh
[ -x build/bin/sandpile-bench ] || { cmake -S . -B build -DCMAKE_BUILD_TYPE=Release; cmake --build build -j"$(nproc)"; }
work=$(mktemp -d)
cp "$peer"/*.lmp "$work"/
declare -A lammps
for w in 80 160; do
  ( cd "$work" && [ -f pile2d_w$w.restart ] || lmp -in in.pile2d_build.lmp -var w $w -log none > build$w.out )
  ( cd "$work" && lmp -in in.pile2d_time.lmp -var w $w -var nsteps "$steps" -var model hooke -log none > time$w.out )
  atoms=$(grep -oP 'Loop time of \S+ on 1 procs for \d+ steps with \K\d+' "$work/time$w.out" | tail -1)
  secs=$(grep -oP 'Loop time of \K\S+' "$work/time$w.out" | tail -1)
  lammps[$w]=$(python3 -c "print($atoms*$steps/$secs)")
  echo "lammps gran/hooke/history w=$w: atoms=$atoms steps=$steps loop=${secs}s -> ${lammps[$w]} particle-steps/s"
done
json=$(build/bin/sandpile-bench --json --steps 20000 --repeats 5)
echo "sandpile-bench: $json"
python3 - "$json" "${lammps[80]}" "${lammps[160]}" <<'PY'
import json, sys
b = json.loads(sys.argv[1])["particle_steps_per_second"]
l80, l160 = float(sys.argv[2]), float(sys.argv[3])
print(f"ratio w=80 settled:  {b['w80_settled'] / l80:.2f}  ({b['w80_settled']:.3g} vs {l80:.3g})")
print(f"ratio w=160 settled: {b['w160_settled'] / l160:.2f}  ({b['w160_settled']:.3g} vs {l160:.3g})")
print(f"w=80 fed T=2 vs LAMMPS settled w=80: {b['w80_fed_T2'] / l80:.2f}")
print(f"frictionless / frictional (w=80): {b['w80_settled_frictionless'] / b['w80_settled']:.2f}")
PY
rm -rf "$work"
