#!/usr/bin/env bash
# What k_l and k_r count (docs/model.md "What k_l and k_r count"): runs each job spec with
# observables.k_lr_counts set to each of COUNTS (default "pile all") through sandpile-run and
# prints, per run, the avalanche statistics of the results (T_a and T_a_deflickered with their
# run counts, alpha_K, the mode fractions) and of K and K' (modes.csv): the fraction of samples
# with K = 1 (k_l < k_r), the number of changes of K per 100 time units, and the fractions of
# K' = 1, 0, -1. Then, per COUNTS value, T_a pooled over the runs (the mean duration of all
# their runs, as a sweep pools replicas) and the means of the other columns.
#
# usage: scripts/k-lr-counts-study.sh OUT_DIR SPEC.json [SPEC.json ...]
#        COUNTS="pile" scripts/k-lr-counts-study.sh ...   (one definition only)
# Needs build/bin/sandpile-run (built), jq and awk. The piles are cached in OUT_DIR/piles.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { sed -n '2,13p' "$0"; exit 2; }
out=$1
shift
run=build/bin/sandpile-run
[ -x "$run" ] || { echo "build $run first (cmake --build build --target sandpile-run)" >&2; exit 2; }
mkdir -p "$out"
: > "$out/table.txt"
counts=${COUNTS:-pile all}
printf '%-16s %-5s %8s %5s %8s %5s %8s %6s %6s %6s %6s %7s %6s %6s %6s %s\n' \
  spec counts T_a runs T_a_dfl runs alpha_K L R C "K=1" "dK/100" "K'=1" "K'=0" "K'=-1" state_hash
for spec in "$@"; do
  name=$(basename "$spec" .json)
  for c in $counts; do
    dir="$out/$name-$c"
    jq --arg c "$c" '.observables.k_lr_counts = $c' "$spec" > "$out/$name-$c.json"
    "$run" "$out/$name-$c.json" --out "$dir" --pile-cache "$out/piles" --quiet
    k=$(awk -F, 'NR > 2 { n++; if ($2 == 1) up++; if (NR > 3 && $2 != last) flips++; last = $2;
                          if ($3 == 1) p++; else if ($3 == 0) z++; else m++;
                          if (n == 1) t0 = $1; t1 = $1 }
                 END { printf "%.4f %.3f %.4f %.4f %.4f", up / n, 100 * flips / (t1 - t0), p / n, z / n, m / n }' \
          "$dir/modes.csv")
    jq -r --arg spec "$name" --arg c "$c" --arg k "$k" '
      def f(x): if x == null then "-" else (x * 1000 | round / 1000 | tostring) end;
      [$spec, $c, f(.T_a.value), (.T_a.count | tostring), f(.T_a_deflickered.value),
       (.T_a_deflickered.count | tostring), f(.alpha_K.value), f(.modes.left), f(.modes.right),
       f(.modes.competitive)] + ($k | split(" ")) + [.state_hash] | @tsv' "$dir/results.json" |
      awk -F'\t' '{ printf "%-16s %-5s %8s %5s %8s %5s %8s %6s %6s %6s %6s %7s %6s %6s %6s %s\n",
                           $1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16 }' |
      tee -a "$out/table.txt"
  done
done
echo
echo "pooled over the specs above (T_a: all runs together; the rest: means):"
for c in $counts; do
  awk -v c="$c" '$2 == c && $3 != "-" { n++; ta += $3 * $4; r += $4; td += $5 * $6; rd += $6;
                                         ak += $7; k1 += $11; dk += $12 }
                 END { if (n) printf "%-5s runs %d: T_a %.3f (%d runs), T_a_deflickered %.3f (%d runs), alpha_K %.3f, K=1 %.4f, dK/100 %.3f\n",
                                     c, n, ta / r, r, td / rd, rd, ak / n, k1 / n, dk / n }' "$out/table.txt"
done
