#!/usr/bin/env bash
# The HTTP figures of README "Speed", measured on loopback against a real `nonholo serve`:
#   bash tests/bench/http_bench.sh build/nonholo [seconds per wrk run, default 10]
# 1. POST the paper preset with ?wait=true (end to end, median of 10, curl);
# 2. database bytes taken by a 20 s run recorded at 1 kHz (the long-20s preset, single-stage);
# 3. GET /api/runs/{id} with wrk, 16 connections: requests/s and p99;
# 4. a decimated series request (6 channels, 2,000 points) of that 20 s run: p50/p99 with wrk
#    on one connection.
set -euo pipefail
NONHOLO="$(realpath "${1:?usage: $0 path/to/nonholo [seconds]}")"
SECONDS_PER_RUN="${2:-10}"
TOP="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/nonholo-bench.XXXXXX")"
PID=""
trap '[ -n "$PID" ] && kill "$PID" 2>/dev/null; rm -rf "$WORK"' EXIT

"$NONHOLO" serve --port 0 --db "$WORK/bench.db" --quiet --presets "$TOP/data/presets" \
  --web "$TOP/web" >"$WORK/out" 2>"$WORK/err" &
PID=$!
BASE=""
for _ in $(seq 1 200); do
  BASE="$(sed -n 's|.*serving \(http://[^ ]*\)/ .*|\1|p' "$WORK/out")"
  [ -n "$BASE" ] && curl -fsS "$BASE/api/health" >/dev/null 2>&1 && break
  sleep 0.05
done
post() {
  curl -fsS -o "$WORK/answer" -w '%{time_total}\n' -X POST -H 'Content-Type: application/json' \
    --data-binary @"$1" "$BASE/api/runs?wait=true"
}
median() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }

echo "== POST paper preset ?wait=true (2 controllers), 10 times"
for _ in $(seq 1 10); do post "$TOP/data/presets/paper-cdc2022.json"; done >"$WORK/post.times"
echo "post_wait_ms median $(median <"$WORK/post.times" | awk '{printf "%.1f", $1 * 1000}')" \
  "max $(sort -g "$WORK/post.times" | tail -1 | awk '{printf "%.1f", $1 * 1000}')"
run="$(jq '.run_ids[0]' "$WORK/answer")"

echo "== database size of a 20 s run at 1 kHz"
jq '.controllers = [.controllers[0]]' "$TOP/data/presets/long-20s.json" >"$WORK/long.json"
size() { sqlite3 "$WORK/bench.db" 'PRAGMA wal_checkpoint(TRUNCATE);' >/dev/null
  sqlite3 "$WORK/bench.db" 'SELECT page_count * page_size - freelist_count * page_size
                            FROM pragma_page_count, pragma_page_size, pragma_freelist_count'; }
before="$(size)"
post "$WORK/long.json" >/dev/null
after="$(size)"
long="$(jq '.run_ids[0]' "$WORK/answer")"
rows="$(curl -fsS "$BASE/api/runs/$long" | jq '.series.rows * (.series.channels | length)')"
echo "run_bytes $((after - before)) for $rows stored values ($((rows * 8)) bytes as raw doubles)"

echo "== wrk GET /api/runs/$run, 16 connections, ${SECONDS_PER_RUN}s"
BENCH_PATH="/api/runs/$run" wrk -t2 -c16 -d"${SECONDS_PER_RUN}s" -s "$TOP/tests/bench/run_get.lua" \
  "$BASE" | grep -E 'requests/s|p50|p90|p99|errors'

series="/api/runs/$long/series?channels=q,e_q&max_points=2000"
echo "== wrk GET $series, 1 connection, ${SECONDS_PER_RUN}s"
curl -fsS "$BASE$series" | jq -c '{columns: (.columns | length), rows, window_rows}'
BENCH_PATH="$series" wrk -t1 -c1 -d"${SECONDS_PER_RUN}s" -s "$TOP/tests/bench/run_get.lua" \
  "$BASE" | grep -E 'requests/s|p50|p90|p99|errors'
