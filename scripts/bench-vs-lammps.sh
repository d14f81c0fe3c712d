#!/usr/bin/env bash
# Side-by-side speed of sandpile and LAMMPS (gran/hooke/history) on settled 2D piles, one
# core each, in one run, using the LAMMPS inputs in ../shared/peer/lammps. The two codes are
# run in turn, ROUNDS times per table width, so that a slow spell of a shared machine hits
# both; the medians and their ratio are printed. Installs Debian's lammps if it is missing.
#   bash scripts/bench-vs-lammps.sh [LAMMPS_STEPS] [ROUNDS]     (defaults 50000, 3)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-50000}
rounds=${2:-3}
peer=${PEER_DIR:-../shared/peer/lammps}
command -v lmp >/dev/null || { export DEBIAN_FRONTEND=noninteractive; apt-get update -qq; apt-get install -y -qq lammps; }
if [ ! -x build/bin/sandpile-bench ]; then
  bash scripts/install-deps.sh
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j"$(nproc)"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$peer"/*.lmp "$work"/
out="$work/rates.txt"
for w in 80 160; do
  (cd "$work" && lmp -in in.pile2d_build.lmp -var w $w -log none > build$w.out)
  for r in $(seq "$rounds"); do
    (cd "$work" && lmp -in in.pile2d_time.lmp -var w $w -var nsteps "$steps" -var model hooke -log none > time$w.out)
    line=$(grep -P 'Loop time of \S+ on 1 procs for \d+ steps with \d+ atoms' "$work/time$w.out" | tail -1)
    echo "lammps w$w $(echo "$line" | awk '{print $12 * $9 / $4, $12}')" >> "$out"
    build/bin/sandpile-bench --json --scene "w${w}_settled" --steps 100000 --repeats 3 |
      python3 -c "import json,sys; d=json.load(sys.stdin)['scenes']['w${w}_settled']; print('sandpile w$w', d['median'], d['particles'])" >> "$out"
    tail -2 "$out"
  done
done
build/bin/sandpile-bench --json --scene w80_fed_T2 --scene w80_settled_frictionless --scene w80_settled \
  --scene law_cost --steps 100000 --repeats 3 > "$work/extra.json"
python3 - "$out" "$work/extra.json" <<'PY'
import json, statistics, sys
rates = {}
for line in open(sys.argv[1]):
    code, scene, rate, n = line.split()
    rates.setdefault((code, scene), []).append((float(rate), float(n)))
for w in ("w80", "w160"):
    l = statistics.median(r for r, _ in rates[("lammps", w)])
    s = statistics.median(r for r, _ in rates[("sandpile", w)])
    print(f"{w} settled: LAMMPS {l:.3g} ({rates[('lammps', w)][0][1]:.0f} atoms), "
          f"sandpile {s:.3g} ({rates[('sandpile', w)][0][1]:.0f} particles), ratio {s / l:.2f}")
extra = json.load(open(sys.argv[2]))
e = extra["particle_steps_per_second"]
l80 = statistics.median(r for r, _ in rates[("lammps", "w80")])
print(f"w80 fed T=2: sandpile {e['w80_fed_T2']:.3g}, {e['w80_fed_T2'] / l80:.2f} x LAMMPS settled w80")
print(f"w80 frictionless / frictional, whole step (the frictionless pile slumps): "
      f"{e['w80_settled_frictionless'] / e['w80_settled']:.2f}")
law = extra["contact_stage_seconds_w80"]
print(f"contact stage alone, same frozen w80 pile: frictional {law['frictional'] * 1e6:.2f} us, "
      f"frictionless {law['frictionless'] * 1e6:.2f} us, ratio {law['frictionless'] / law['frictional']:.2f}")
PY
