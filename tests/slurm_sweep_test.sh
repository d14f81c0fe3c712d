#!/usr/bin/env bash
# The SLURM path of a sweep, for real: a single-node SLURM (scripts/slurm-single-node.sh), the
# server, one sweep submitted twice with the same request, once for the server's own workers
# (executor "local") and once for SLURM (executor "external": sandpile-sweep export, sbatch
# --wait, sandpile-sweep import). Every child's series must be byte-identical between the two,
# with the same state_hash, and the two results tables the same numbers.
# Usage: tests/slurm_sweep_test.sh BIN_DIR. Exit 77 (skipped) when not root: SLURM needs it.
set -euo pipefail
BIN=$(realpath "$1")
ROOT=$(cd "$(dirname "$0")/.." && pwd)
if [ "$(id -u)" != 0 ]; then echo "skipped: needs root to run slurmctld/slurmd"; exit 77; fi
W=$(mktemp -d /tmp/sandpile-slurm-XXXXXX)
export SLURM_CI_DIR=$W/slurm SLURM_CONF=$W/slurm/slurm.conf
SERVER_PID=
cleanup() {
  [ -n "$SERVER_PID" ] && kill "$SERVER_PID" 2>/dev/null && wait "$SERVER_PID" 2>/dev/null || true
  bash "$ROOT/scripts/slurm-single-node.sh" stop || true
  rm -rf "$W"
}
trap cleanup EXIT
KEEP_RUNNING=1 bash "$ROOT/scripts/slurm-single-node.sh"

"$BIN/sandpile-server" --port 0 --db "$W/db.sqlite" --workers 2 --pile-cache "$W/piles" >"$W/server.out" 2>&1 &
SERVER_PID=$!
for _ in $(seq 100); do grep -q "listening on" "$W/server.out" && break; sleep 0.1; done
URL=$(sed -n 's/^listening on \(http:[^ ]*\).*/\1/p' "$W/server.out")
[ -n "$URL" ] || { cat "$W/server.out"; exit 1; }

json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }
request() {  # $1 = executor
  cat <<JSON
{"base": {"scene": {"table_width": 8, "pile": {"settle_time": 20}},
          "run": {"duration": 60, "transient": 10, "seed": 11},
          "analysis": {"spectrum": {"segment_length": 20}, "fit": {"f_lo": 0.1, "f_hi": 2}}},
 "grid": [{"field": "scene.feed.interval", "values": [2, 5]}],
 "replicas": 2, "executor": "$1"}
JSON
}
LOCAL=$(request local | curl -sS --fail-with-body --json @- "$URL/sweeps" | json 'd["sweepID"]')
EXT=$(request external | curl -sS --fail-with-body --json @- "$URL/sweeps" | json 'd["sweepID"]')
echo "local sweep $LOCAL, external sweep $EXT"

"$BIN/sandpile-sweep" export --db "$W/db.sqlite" --sweep "$EXT" --dir "$W/export" --run "$BIN/sandpile-run"
test "$(curl -sS "$URL/sweeps/$EXT" | json 'd["counts"]["running"]')" = 4
sbatch --wait "$W/export/sweep.sbatch"
"$BIN/sandpile-sweep" import --db "$W/db.sqlite" --dir "$W/export" | tee "$W/import.txt"
grep -q "imported 4, failed 0, pending 0" "$W/import.txt"
# importing again changes nothing
"$BIN/sandpile-sweep" import --db "$W/db.sqlite" --dir "$W/export" | grep -q "imported 0, failed 0, pending 0, already final 4"

for _ in $(seq 600); do
  [ "$(curl -sS "$URL/sweeps/$LOCAL" | json 'd["status"]')" = successful ] && break; sleep 0.2
done
for s in "$LOCAL" "$EXT"; do
  test "$(curl -sS "$URL/sweeps/$s" | json 'd["status"]')" = successful
done

# Child by child (same point and replica): identical series bytes and state hash.
children() { curl -sS "$URL/jobs?sweep=$1&limit=100" | json '"\n".join(j["jobID"] for j in d["jobs"])'; }
mapfile -t L < <(children "$LOCAL")
mapfile -t E < <(children "$EXT")
test "${#L[@]}" = 4 && test "${#E[@]}" = 4
for i in 0 1 2 3; do
  curl -sS "$URL/jobs/${L[$i]}/series" -o "$W/l$i.csv"
  curl -sS "$URL/jobs/${E[$i]}/series" -o "$W/e$i.csv"
  cmp "$W/l$i.csv" "$W/e$i.csv"
  hl=$(curl -sS "$URL/jobs/${L[$i]}/results" | json 'd["state_hash"]')
  he=$(curl -sS "$URL/jobs/${E[$i]}/results" | json 'd["state_hash"]')
  test "$hl" = "$he"
  cmp <(curl -sS "$URL/jobs/${L[$i]}/spectrum") <(curl -sS "$URL/jobs/${E[$i]}/spectrum")
  echo "child $i: $(wc -l < "$W/l$i.csv") series lines identical, state_hash $hl"
done
# The results tables: the same numbers (the job ids differ, the rest must not).
table() { curl -sS "$URL/sweeps/$1/results?format=csv"; }
cmp <(table "$LOCAL") <(table "$EXT")
table "$EXT"
echo "slurm sweep test: OK"
