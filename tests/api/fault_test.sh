#!/usr/bin/env bash
# Faults and load against a real `nonholo serve`: kill -9 with jobs queued and running, then a
# restart on the same database (every accepted job is still there and ends succeeded or
# interrupted, integrity_check is ok, nothing half-written is visible); SIGTERM stops cleanly
# (running runs become interrupted, queued ones resume); 200 POSTs from 8 parallel clients.
# Every answer is recorded and checked against the OpenAPI document at the end.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
preset="$TOP/data/presets/paper-cdc2022.json"
db="$WORK/fault.db"

sql() { sqlite3 -batch -noheader "$db" "$1"; }

# wait_idle: polls until no run is queued or running (at most 5 minutes).
wait_idle() {
  for _ in $(seq 1 3000); do
    [ "$(get_json '/api/runs?status=queued,running&limit=1' | jq '.runs | length')" = 0 ] && return 0
    sleep 0.1
  done
  return 1
}

# no_half_writes: runs that have not ended have no series; ended runs have all their chunks.
no_half_writes() {
  test "$(sql "SELECT COUNT(*) FROM runs r WHERE r.state IN ('queued','running') AND
                 (EXISTS (SELECT 1 FROM series_chunks c WHERE c.run_id = r.id) OR
                  EXISTS (SELECT 1 FROM series_columns c WHERE c.run_id = r.id))")" = 0 &&
    test "$(sql "SELECT COUNT(*) FROM runs r WHERE r.series_rows > 0 AND
                 (SELECT COUNT(*) FROM series_chunks c WHERE c.run_id = r.id) !=
                 (SELECT COUNT(*) FROM series_columns c WHERE c.run_id = r.id) *
                 ((r.series_rows + 4095) / 4096)")" = 0
}

# --- kill -9 with jobs queued and running ---------------------------------------------------
start_server "$db" --workers 2 --quiet
# About 3 s of work per run (6e6 fixed RK4 steps): still running when the server is killed.
jq '.name = "long" | .simulation.duration = 120 | .simulation.integrator = "rk4" |
    .simulation.dt = 2e-5' "$preset" >"$WORK/long.json"
jq '.name = "short" | .simulation.duration = 1' "$preset" >"$WORK/short.json"
: >"$WORK/jobs"
for file in long long short short short; do
  post_json '/api/runs' "$WORK/$file.json" | jq .id >>"$WORK/jobs"
  check "POST $file answers 202" test "$(cat "$WORK/status")" = 202
done
for _ in $(seq 1 200); do
  [ "$(get_json /api/health | jq .runs.running)" -ge 1 ] && break
  sleep 0.02
done
check "runs are running before the kill" test "$(get_json /api/health | jq .runs.running)" -ge 1
check "runs are queued before the kill" test "$(get_json /api/health | jq .runs.queued)" -ge 1
stop_server KILL

check "integrity_check after kill -9" test "$(sql 'PRAGMA integrity_check')" = ok
check "nothing half-written after kill -9" no_half_writes
check "runs were left running" test "$(sql "SELECT COUNT(*) FROM runs WHERE state = 'running'")" -ge 1

start_server "$db" --workers 2 --quiet
check "restart recovered the runs left running" grep -q 're-queued' "$WORK/serve.err"
check "the restarted server finishes every run" wait_idle
while read -r job; do
  check "job $job is still there" test "$(recorded_curl "$BASE/api/jobs/$job")" = 200
  check "job $job ended succeeded or interrupted" \
    jq -e '[.runs[].status] | all(. == "succeeded" or . == "interrupted") and length == 2' \
    "$WORK/body" >/dev/null
done <"$WORK/jobs"
check "re-run runs succeeded" test "$(sql "SELECT COUNT(*) FROM runs WHERE state = 'succeeded'")" = 10

# --- SIGTERM: running runs become interrupted, queued runs resume --------------------------
post_json '/api/runs' "$WORK/long.json" >"$WORK/term.json"
post_json '/api/runs' "$WORK/short.json" >"$WORK/queued.json"
for _ in $(seq 1 200); do
  [ "$(get_json /api/health | jq .runs.running)" -ge 2 ] && break
  sleep 0.02
done
kill -TERM "$SERVER_PID"
code=0
wait "$SERVER_PID" || code=$?
SERVER_PID=""
check "SIGTERM exits 0" test "$code" = 0
term_runs="$(jq -r '.run_ids | join(",")' "$WORK/term.json")"
check "SIGTERM records running runs as interrupted" \
  test "$(sql "SELECT group_concat(DISTINCT state) FROM runs WHERE id IN ($term_runs)")" = interrupted
queued_runs="$(jq -r '.run_ids | join(",")' "$WORK/queued.json")"
check "SIGTERM leaves queued runs queued" \
  test "$(sql "SELECT group_concat(DISTINCT state) FROM runs WHERE id IN ($queued_runs)")" = queued
check "integrity_check after SIGTERM" test "$(sql 'PRAGMA integrity_check')" = ok
check "nothing running after SIGTERM" test "$(sql "SELECT COUNT(*) FROM runs WHERE state = 'running'")" = 0

start_server "$db" --workers 2 --quiet
check "queued runs resume after a restart" wait_idle
check "resumed runs succeeded" \
  test "$(sql "SELECT group_concat(DISTINCT state) FROM runs WHERE id IN ($queued_runs)")" = succeeded

# --- load: 200 POSTs from 8 parallel clients ------------------------------------------------
jq '.name = "load" | .simulation.duration = 0.05 | .controllers = [.controllers[1]]' "$preset" \
  >"$WORK/load.json"
mkdir "$WORK/load"
seq 1 200 | xargs -P 8 -I{} sh -c 'curl -sS -o "$1.body" -D "$1.headers" -w "%{json}" -X POST \
  -H "Content-Type: application/json" --data-binary @"$2" "$3/api/runs" >"$1.write"' \
  _ "$WORK/load/{}" "$WORK/load.json" "$BASE"
for i in $(seq 1 200); do
  record_answer "$WORK/load/$i.write" "$WORK/load/$i.headers" "$WORK/load/$i.body"
  jq -r .http_code "$WORK/load/$i.write"
done >"$WORK/load.codes"
check "200 parallel POSTs all answered 202" test "$(grep -c '^202$' "$WORK/load.codes")" = 200
check "the load's runs all complete" wait_idle
check "the load's 200 runs succeeded" \
  test "$(sql "SELECT COUNT(*) FROM runs WHERE name = 'load' AND state = 'succeeded'")" = 200
check_recorded_answers
stop_server TERM
check "integrity_check at the end" test "$(sql 'PRAGMA integrity_check')" = ok
finish
