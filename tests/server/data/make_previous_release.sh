#!/usr/bin/env bash
# Writes tests/server/data/previous_release.sql and previous_release_answers.json: a database
# written by a release of nonholo (run this with that release's `nonholo`, built from its
# commit) and the answers that release gave for it. previous_release_test.cc opens the database
# with today's code and checks that it still reads, shows and re-runs as it did.
#   usage: tests/server/data/make_previous_release.sh path/to/nonholo
# What is stored: the paper preset (0.5 s, both controllers), the figure eight (0.3 s), a run
# that fails (state bound), a cancelled run, a grid study (2 x 2 over the nominal R and L) and a
# Monte Carlo study (3 plants), all short and recorded at 50 Hz so that the dump stays small.
set -euo pipefail
NONHOLO="$(realpath "${1:?usage: $0 path/to/nonholo}")"
TOP="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
OUT="$TOP/tests/server/data"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/nonholo-previous.XXXXXX")"
SERVER_PID=""
cleanup() {
  if [ -n "$SERVER_PID" ] && kill -0 "$SERVER_PID" 2>/dev/null; then kill "$SERVER_PID"; fi
  rm -rf "$WORK"
}
trap cleanup EXIT

"$NONHOLO" serve --port 0 --db "$WORK/p.db" --web "$TOP/web" --presets "$TOP/data/presets" \
  --study-presets "$TOP/data/studies" --workers 1 --quiet >"$WORK/serve.out" 2>"$WORK/serve.err" &
SERVER_PID=$!
BASE=""
for _ in $(seq 1 200); do
  BASE="$(sed -n 's|.*serving \(http://[^ ]*\)/ .*|\1|p' "$WORK/serve.out")"
  if [ -n "$BASE" ] && curl -fsS "$BASE/api/health" >/dev/null 2>&1; then break; fi
  sleep 0.05
done
[ -n "$BASE" ] || { cat "$WORK/serve.err" >&2; exit 1; }

post() { curl -sS --fail-with-body -X POST -H 'Content-Type: application/json' --data-binary "@$2" "$BASE$1"; }
short() { jq --arg name "$2" --argjson d "$3" \
  '.name = $name | .simulation.duration = $d | .simulation.record_rate = 50' "$1"; }

short "$TOP/data/presets/paper-cdc2022.json" paper 0.5 >"$WORK/paper.json"
short "$TOP/data/presets/figure-eight.json" figure-eight 0.3 >"$WORK/eight.json"
short "$TOP/data/presets/paper-cdc2022.json" state-bound 0.5 |
  jq '.simulation.state_bound = 2.6' >"$WORK/failed.json"
# One worker: the cancelled run waits behind a long one and is cancelled while it is queued.
jq '.name = "long" | .simulation.duration = 20 | .simulation.record_rate = 5 |
    .simulation.metrics_rate = 100000 | .controllers |= .[:1]' \
  "$TOP/data/presets/paper-cdc2022.json" >"$WORK/long.json"
short "$TOP/data/presets/paper-cdc2022.json" cancelled 0.5 | jq '.controllers |= .[:1]' \
  >"$WORK/cancelled.json"
for f in paper eight failed; do post '/api/runs?wait=true' "$WORK/$f.json" >/dev/null; done
post /api/runs "$WORK/long.json" >/dev/null
cancelled="$(post /api/runs "$WORK/cancelled.json" | jq '.run_ids[0]')"
curl -fsS -X POST "$BASE/api/runs/$cancelled/cancel" >/dev/null

jq -n --slurpfile base "$WORK/paper.json" '{name: "grid 2x2", description: "nominal R and L",
  base: $base[0], design: {type: "grid"}, parameters: [
    {pointer: "/nominal/R", relative_to: "/plant/R", linspace: [0.8, 1.2, 2]},
    {pointer: "/nominal/L", relative_to: "/plant/L", linspace: [0.8, 1.2, 2]}]}' >"$WORK/grid.json"
jq --slurpfile base "$WORK/paper.json" '.name = "monte carlo 3" | .base = ($base[0] |
  .simulation.duration = 0.3) | .design.samples = 3' \
  "$TOP/data/studies/plant-monte-carlo.json" >"$WORK/mc.json"
post /api/studies "$WORK/grid.json" >/dev/null
post /api/studies "$WORK/mc.json" >/dev/null
for _ in $(seq 1 600); do
  states="$(curl -fsS "$BASE/api/studies" | jq -c '[.studies[].status] | unique')"
  [ "$states" = '["succeeded"]' ] && break
  sleep 0.1
done
for _ in $(seq 1 600); do
  [ "$(curl -fsS "$BASE/api/runs/$cancelled" | jq -r .status)" = cancelled ] && break
  sleep 0.1
done

# The answers to keep, one a line: every run, job and study, the studies' samples, a series.
{
  echo '{'
  sep=""
  for path in $(curl -fsS "$BASE/api/runs?limit=100" | jq -r '.runs[] | "/api/runs/\(.id) /api/jobs/\(.job_id)"') \
    $(curl -fsS "$BASE/api/studies" | jq -r '.studies[] | "/api/studies/\(.id) /api/studies/\(.id)/samples?limit=100"') \
    /api/runs /api/studies "/api/runs/1/series"; do
    printf '%s"%s": %s\n' "$sep" "$path" "$(curl -fsS "$BASE$path" | jq -S -c .)"
    sep=","
  done
  echo '}'
} >"$OUT/previous_release_answers.json"

kill "$SERVER_PID"
wait "$SERVER_PID" 2>/dev/null || true
SERVER_PID=""
{
  echo "-- Written by tests/server/data/make_previous_release.sh with $("$NONHOLO" --version) (commit $(git -C "$TOP" rev-parse --short HEAD))"
  sqlite3 "$WORK/p.db" .dump
  echo "PRAGMA user_version = $(sqlite3 "$WORK/p.db" 'PRAGMA user_version');"
} >"$OUT/previous_release.sql"
echo "wrote $OUT/previous_release.sql ($(wc -c <"$OUT/previous_release.sql") bytes)"
