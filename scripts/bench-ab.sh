#!/usr/bin/env bash
# Interleaved, pinned A/B of two sandpile-bench binaries (docs/performance.md "How two builds are
# compared"): each round runs A then B, each `--quick` (w80_settled, w80_settled_frictionless)
# and `--scene w30_3d_settled --steps 3000 --repeats 3`, on CPU 1; prints every round's
# particle-steps/s and the per-scene median of the per-round ratios B/A.
#   bash scripts/bench-ab.sh A/sandpile-bench B/sandpile-bench [ROUNDS]   (default 5)
set -euo pipefail
A=$1; B=$2; rounds=${3:-5}
piles=$(mktemp -d)
out=$(mktemp)
trap 'rm -rf "$piles" "$out"' EXIT
for r in $(seq "$rounds"); do
  for side in A B; do
    bin=$A; [ "$side" = B ] && bin=$B
    q=$(taskset -c 1 "$bin" --quick --pile-cache "$piles" 2>/dev/null |
        awk '$1=="w80_settled"{a=$3} $1=="w80_settled_frictionless"{b=$3} END{print a, b}')
    d=$(taskset -c 1 "$bin" --scene w30_3d_settled --steps 3000 --repeats 3 --pile-cache "$piles" 2>/dev/null |
        awk '$1=="w30_3d_settled"{print $3}')
    echo "round $r $side $q $d" | tee -a "$out"
  done
done
python3 - "$out" <<'PY'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    _, r, side, *v = line.split()
    rows.setdefault(r, {})[side] = [float(x) for x in v]
for k, name in enumerate(["w80_settled", "w80_settled_frictionless", "w30_3d_settled"]):
    ratios = [rows[r]["B"][k] / rows[r]["A"][k] for r in rows]
    print(f"{name}: B/A per round {' '.join(f'{x:.2f}' for x in ratios)}, median {statistics.median(ratios):.2f}")
PY
