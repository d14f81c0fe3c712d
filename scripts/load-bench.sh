#!/usr/bin/env bash
# The HTTP load bench of docs/reliability.md (issue 13): a fresh sandpile-server on a free
# loopback port, one finished job whose 20 000-row series is downloaded as CSV, two jobs
# (w = 80) running meanwhile, and 50 keep-alive clients polling the status and downloading
# the CSV (sandpile-load-bench) for 60 s. Prints the bench's figures and the server's memory.
#   bash scripts/load-bench.sh [SECONDS] [CLIENTS] [SERVER]
# SERVER: the sandpile-server binary (default build/bin/sandpile-server), e.g. another
# build's, for a before/after comparison on the same machine. Needs a build (scripts/test.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
clients=${2:-50}
server_bin=${3:-build/bin/sandpile-server}
bench=build/bin/sandpile-load-bench
dir=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$dir"' EXIT

"$server_bin" --port 0 --db "$dir/sandpile.db" --workers 2 --pile-cache "$dir/piles" > "$dir/out" 2> "$dir/err" &
pid=$!
for _ in $(seq 1 100); do grep -q "listening on" "$dir/out" && break; sleep 0.1; done
url=$(sed -n 's/^listening on \(http:[^ ]*\)$/\1/p' "$dir/out")
[ -n "$url" ] || { cat "$dir/err"; exit 1; }

submit() { curl -sS --json "$1" "$url/jobs" | python3 -c 'import json,sys; print(json.load(sys.stdin)["jobID"])'; }
status() { curl -sS "$url/jobs/$1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])'; }

# The downloaded job: w = 20, 200 time units sampled every 0.01 (20 000 rows).
csv_job=$(submit '{"scene":{"table_width":20,"feed":{"interval":5}},"run":{"duration":200,"transient":5,"sample_interval":0.01,"seed":1},"analysis":{"spectrum":{"segment_length":10},"fit":{"f_lo":0.15,"f_hi":2}}}')
for _ in $(seq 1 600); do [ "$(status "$csv_job")" = successful ] && break; sleep 1; done
[ "$(status "$csv_job")" = successful ] || { echo "the CSV job did not finish"; exit 1; }
rows=$(curl -sS "$url/jobs/$csv_job/series" | tail -n +3 | wc -l)

# Two jobs running during the whole bench (dismissed at the end).
long='{"scene":{"table_width":80,"feed":{"interval":2}},"run":{"duration":5000,"transient":5,"seed":SEED}}'
run1=$(submit "${long/SEED/1}")
run2=$(submit "${long/SEED/2}")
for _ in $(seq 1 100); do
  [ "$(status "$run1")" = running ] && [ "$(status "$run2")" = running ] && break; sleep 0.2
done

echo "server $server_bin ($(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)); CSV job $rows rows"
echo "jobs running at the start: $(status "$run1"), $(status "$run2")"
"$bench" --server "$url" --job "$csv_job" --clients "$clients" --seconds "$seconds" || echo "(the bench saw errors)"
echo "jobs running at the end: $(status "$run1"), $(status "$run2")"
grep -E '^(VmRSS|VmHWM)' "/proc/$pid/status" | tr -s ' \t' ' ' | sed 's/^/server /'
curl -sS -o /dev/null -X DELETE "$url/jobs/$run1"
curl -sS -o /dev/null -X DELETE "$url/jobs/$run2"
