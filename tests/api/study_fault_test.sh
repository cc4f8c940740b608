#!/usr/bin/env bash
# Studies against faults of a real `nonholo serve`: kill -9 in the middle of a study, then a
# restart on the same database resumes it (stored samples are not run again) and it ends with
# exactly the rows of an uninterrupted run of the same document (`nonholo study`): nothing lost,
# nothing doubled; SIGTERM puts a running study back in the queue and the next start finishes it.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
db="$WORK/fault.db"
sql() { sqlite3 -batch -noheader "$db" "$1"; }

# A Monte Carlo of 150 plants on a 1 s paper scenario, by fixed RK4 steps of 2e-5 s (about 25 ms
# a run) so that the study is still running when the faults come.
jq '.simulation.duration = 1 | .simulation.integrator = "rk4" | .simulation.dt = 2e-5' \
  "$TOP/data/presets/paper-cdc2022.json" >"$WORK/base.json"
jq -n --slurpfile base "$WORK/base.json" '{name: "fault-mc", base: $base[0],
  design: {type: "monte_carlo", samples: 150, seed: 5},
  parameters: [
    {pointer: "/plant/m", relative_to: "/plant/m", distribution: {type: "uniform", min: 0.7, max: 1.3}},
    {pointer: "/plant/friction/1", relative_to: "/plant/friction/1", distribution: {type: "uniform", min: 0.7, max: 1.3}}]}' \
  >"$WORK/mc.json"

# The uninterrupted rows of the same (resolved) document, from `nonholo study`.
"$NONHOLO" study "$WORK/mc.json" --presets "$TOP/data/presets" --out "$WORK/reference.db" \
  --threads 2 >/dev/null
study_rows "$WORK/reference.db" >"$WORK/reference.rows"
check "the reference has 300 rows" test "$(wc -l <"$WORK/reference.rows")" = 300

# --- kill -9 in the middle ------------------------------------------------------------------
start_server "$db" --workers 2 --quiet
id="$(post_json /api/studies "$WORK/mc.json" | jq .id)"
check "POST answers 202" test "$(cat "$WORK/status")" = 202
check "20 samples are stored before the kill" wait_rows "$db" "$id" 20
stop_server KILL
done_at_kill="$(sql "SELECT samples_done FROM studies WHERE id = $id")"
echo "killed with $done_at_kill of 150 samples stored"
check "the kill came in the middle" test "$done_at_kill" -lt 150
check "the study was left running" test "$(sql "SELECT state FROM studies WHERE id = $id")" = running
check "integrity_check after kill -9" test "$(sql 'PRAGMA integrity_check')" = ok
check "only whole samples are stored" \
  test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $id")" = "$((done_at_kill * 2))"
check "samples_done counts the stored samples" \
  test "$(sql "SELECT COUNT(DISTINCT sample) FROM study_samples WHERE study_id = $id")" = "$done_at_kill"

start_server "$db" --workers 2 --quiet
check "the restart resumed the study" grep -q 'recovered studies left running: 1 resumed' "$WORK/serve.err"
check "the resumed study succeeds" test "$(wait_done "$id")" = succeeded
check "only the missing samples ran again" \
  grep -q "study $id succeeded: $((150 - done_at_kill)) samples run here, 150 of 150 stored" "$WORK/serve.err"
check "every sample is stored once" test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $id")" = 300
check "its rows equal the uninterrupted run's" cmp -s "$WORK/reference.rows" <(study_rows "$db" "$id")
summary="$(curl -fsS "$BASE/api/studies/$id")"
check "the counts are the rows'" jq -e '.samples_done == 150 and .counts.succeeded + .counts.failed == 300' <<<"$summary" >/dev/null
check "the statistics cover every sample" jq -e '.statistics.samples == 150 and .statistics.controllers[0].n == 150' <<<"$summary" >/dev/null

# --- SIGTERM: the running study is queued again and the next start finishes it ---------------
jq '.name = "fault-term"' "$WORK/mc.json" >"$WORK/term.json"
term="$(post_json /api/studies "$WORK/term.json" | jq .id)"
check "20 samples are stored before SIGTERM" wait_rows "$db" "$term" 20
kill -TERM "$SERVER_PID"
code=0
wait "$SERVER_PID" || code=$?
SERVER_PID=""
check "SIGTERM exits 0" test "$code" = 0
check "SIGTERM leaves the study queued" test "$(sql "SELECT state FROM studies WHERE id = $term")" = queued
stored="$(sql "SELECT samples_done FROM studies WHERE id = $term")"
check "with whole samples stored" \
  test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $term")" = "$((stored * 2))"
start_server "$db" --workers 2 --quiet
check "the queued study finishes after the restart" test "$(wait_done "$term")" = succeeded
# The same document under another name: the same rows.
check "its rows equal the uninterrupted run's" cmp -s "$WORK/reference.rows" <(study_rows "$db" "$term")
stop_server TERM
check "integrity_check at the end" test "$(sql 'PRAGMA integrity_check')" = ok
finish
