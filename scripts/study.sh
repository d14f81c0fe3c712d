#!/usr/bin/env bash
# The paper's study, part by part (docs/reproduction.md; the parts are docs/reproduction/parts/*.json):
#   bash scripts/study.sh [--commit] PART [PART ...]
# Runs each part through a sandpile-server with sandpile-study: the server at $SANDPILE_SERVER
# when set, else one this script starts on var/reproduction/study.db (port 8091, $STUDY_WORKERS
# workers, default nproc, pile cache var/piles, a sweep cap of 300 CPU hours and a job cap of
# 2e13 particle-steps: the cost model counts every particle awake, so it puts the sleeping fw-*
# parts at 10 to 40 times their cost, a series of 1e6 at w = 160 at 1.0e13 particle-steps (over
# the default job cap of 2e12) and fw-w160's two at about 130 CPU hours) and stops at the end.
# `build/bin/sandpile-study plan` shows each part's estimate. Interrupted, the same
# command resumes: the server's store keeps the sweep and its children's checkpoints, and
# var/reproduction/PART.sweep names the sweep. A finished part's results are in
# docs/reproduction/PART/; --commit commits each as soon as it finishes, then regenerates the
# report. Build first (README); nothing here installs or builds. A server this script starts
# stops when it ends: to run several study.sh at once (parts of few children leave a worker
# idle), start the server yourself with the options below and set SANDPILE_SERVER for each.
# The fed initial piles (scene.pile.preparation "fed") that parts prepared are kept in
# docs/reproduction/piles/ and committed with the part (--commit), and copied into var/piles
# at the start, so that a part on another machine or day starts from the same piles without
# paying their preparation again (at w = 80 one to two minutes a pile, docs/model.md "The fed
# preparation"; ten piles per width). Remove a file there to have its pile prepared again. With
# $SANDPILE_SERVER, that server's pile cache should be this checkout's var/piles for this.
# With --commit the piles are also committed while the parts still run, every
# $STUDY_PILE_COMMIT_SECONDS (default 300): a part cut off by the end of a session or of a
# machine then resumes elsewhere with the piles it had prepared, losing only its runs (the
# w = 160 piles, 3 to 6 minutes each, are the part piles-w160's alone).
set -euo pipefail
cd "$(dirname "$0")/.."
commit=0
if [ "${1:-}" = --commit ]; then commit=1; shift; fi
[ $# -gt 0 ] || { sed -n '2,26p' "$0"; exit 2; }
mkdir -p var/reproduction var/piles
piles=docs/reproduction/piles
cp -n "$piles"/pile-*.bin var/piles/ 2>/dev/null || true
if [ -z "${SANDPILE_SERVER:-}" ]; then
  build/bin/sandpile-server --port 8091 --db var/reproduction/study.db --insecure --max-sweep-cpu-hours 300 --max-particle-steps 2e13 \
      --workers "${STUDY_WORKERS:-$(nproc)}" --pile-cache var/piles >> var/reproduction/server.log 2>&1 &
  server=$!
  export SANDPILE_SERVER=http://127.0.0.1:8091
  for _ in $(seq 100); do curl -sf "$SANDPILE_SERVER/health" >/dev/null && break; sleep 0.1; done
fi
label="commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(nproc) cores, $(date -u +%Y-%m-%d)"
# Copies the fed piles (they carry a preparation record, tagged "PREC") that var/piles has and
# $piles lacks into $piles and stages them; the caller holds the commit lock.
stage_new_piles() {
  for f in var/piles/pile-*.bin; do
    [ -e "$f" ] && [ ! -e "$piles/${f##*/}" ] && grep -q PREC "$f" && mkdir -p "$piles" && cp "$f" "$piles/"
  done
  if [ -d "$piles" ]; then git add "$piles"; fi
}
# Commits the new fed piles alone (another study.sh may have staged a part of its own).
commit_new_piles() {
  (
    flock 9
    stage_new_piles
    if ! git diff --cached --quiet -- "$piles"; then
      git commit -q -m "Study: fed piles new in var/piles ($(git diff --cached --name-only -- "$piles" | sed 's,.*/,,' | paste -sd' ')), committed while parts still run so that a part resumed on another machine loads them instead of preparing them again. They were prepared on this server while this study.sh ran $*; another study.sh following the same server may have prepared some of them" -- "$piles" ||
        echo "study.sh: could not commit the new piles" >&2
    fi
  ) 9> var/reproduction/commit.lock
}
pile_loop=
if [ "$commit" = 1 ]; then
  ( while sleep "${STUDY_PILE_COMMIT_SECONDS:-300}"; do commit_new_piles "$@"; done ) &
  pile_loop=$!
fi
# On the way out (the parts done, or stopped by a signal: SIGTERM ends the script here too) the
# piles prepared since the last round are committed as well.
on_exit() {
  if [ -n "$pile_loop" ]; then
    kill "$pile_loop" 2>/dev/null || true
    commit_new_piles "$@" || true
  fi
  if [ -n "${server:-}" ]; then kill "$server" 2>/dev/null; wait "$server" 2>/dev/null || true; fi
}
trap 'on_exit "$@"' EXIT
for part in "$@"; do
  build/bin/sandpile-study run "$part" --label "$label" | tee "var/reproduction/$part.log"
  if [ "$commit" = 1 ] && [ -f "docs/reproduction/$part/meta.json" ]; then
    (  # one study.sh at a time stages and commits (several may follow one server)
      flock 9
      build/bin/sandpile-study report
      stage_new_piles
      git add "docs/reproduction/$part" docs/reproduction.md
      for extra in docs/reproduction/*.svg docs/reproduction/*.csv; do
        if [ -e "$extra" ]; then git add "$extra"; fi
      done
      git commit -q -m "Study part $part: results of its sweep ($(grep -o '[0-9]* of [0-9]* children successful, .*' "var/reproduction/$part.log" | tail -1))" ||
        echo "study.sh: nothing committed for $part" >&2
    ) 9> var/reproduction/commit.lock
  fi
done
build/bin/sandpile-study report
