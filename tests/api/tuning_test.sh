#!/usr/bin/env bash
# Tuning (design "optimize") through a real `nonholo serve`: the whole flow (every evaluation a
# stored row with its objective, the convergence and best gains in the report, the tuned job
# and the validation study linked on completion), bad documents (a clear 4xx with the pointer,
# nothing stored), and kill -9 in the middle of a tuning: the restart resumes it to exactly the
# rows, so the same best gains, of an uninterrupted run (`nonholo study`).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
db="$WORK/tuning.db"
sql() { sqlite3 -batch -noheader "$db" "$1"; }

# Both controllers tuned on a 2 s paper scenario, robustly over 2 plants (mass +-20 %).
jq '.simulation.duration = 2' "$TOP/data/presets/paper-cdc2022.json" >"$WORK/base.json"
jq -n --slurpfile base "$WORK/base.json" '{name: "tune-small", base: $base[0],
  design: {type: "optimize", algorithm: "neldermead", evaluations: 200, seed: 4,
           objective: [{metric: "e_q.table_norm"}, {metric: "tau.table_norm", weight: 0.1}],
           aggregate: "max", inner: "latin_hypercube", inner_samples: 2, inner_seed: 3,
           validation_samples: 6, validation_seed: 9},
  parameters: [
    {pointer: "/controllers/0/K/0", min: 1, max: 200, scale: "log"},
    {pointer: "/controllers/1/k/0", min: 0.04, max: 10, scale: "log"},
    {pointer: "/controllers/1/k/2", min: 0.2, max: 50, scale: "log"},
    {pointer: "/plant/m", relative_to: "/plant/m", distribution: {type: "uniform", min: 0.8, max: 1.2}}]}' \
  >"$WORK/tune.json"

# The uninterrupted tuning, from `nonholo study` (study 1 of its database; 2 is the validation).
"$NONHOLO" study "$WORK/tune.json" --presets "$TOP/data/presets" --out "$WORK/reference.db" \
  --threads 2 >"$WORK/reference.out" 2>&1
study_rows "$WORK/reference.db" 1 >"$WORK/reference.rows"
check "the reference has 400 rows" test "$(wc -l <"$WORK/reference.rows")" = 400
check "the command prints the best gains" grep -q '/controllers/1/k/0' "$WORK/reference.out"
check "the command prints the validation" grep -q 'validation on fresh plants' "$WORK/reference.out"
check "--shard is refused for a tuning" \
  bash -c "! '$NONHOLO' study '$WORK/tune.json' --presets '$TOP/data/presets' --shard 0/2 2>'$WORK/shard.err'"
check "--shard names the reason" grep -q "cannot be split into shards" "$WORK/shard.err"

# --- bad documents: 4xx with the pointer, nothing stored -------------------------------------
start_server "$db" --workers 2 --quiet
bad() {  # bad NAME JQ-EDIT POINTER
  jq "$2" "$WORK/tune.json" >"$WORK/bad.json"
  post_json /api/studies "$WORK/bad.json" >"$WORK/bad.out"
  check "$1: 4xx" grep -q '^4' "$WORK/status"
  check "$1: names $3" jq -e --arg p "$3" '[.. | objects | .pointer? // empty] | index($p) != null' "$WORK/bad.out" >/dev/null
}
bad "unknown algorithm" '.design.algorithm = "simplex"' /design/algorithm
bad "min >= max" '.parameters[0].min = 300' /parameters/0/min
bad "a plant field tuned" '.parameters[3] = {pointer: "/plant/Ic", min: 1, max: 2}' /parameters/3/pointer
bad "log scale with min <= 0" '.parameters[1].min = 0' /parameters/1/min
bad "unknown metric" '.design.objective[0].metric = "speed"' /design/objective/0/metric
bad "no budget" 'del(.design.evaluations)' /design/evaluations
bad "a controller without tuned field" '.parameters |= [.[1], .[2], .[3]]' /parameters
check "nothing was stored" test "$(sql 'SELECT COUNT(*) FROM studies')" = 0

# --- kill -9 in the middle, then the restart resumes --------------------------------------------
id="$(post_json /api/studies "$WORK/tune.json" | jq .id)"
check "POST answers 202" test "$(cat "$WORK/status")" = 202
check "evaluations are stored before the kill" wait_rows "$db" "$id" 1
stop_server KILL
done_at_kill="$(sql "SELECT samples_done FROM studies WHERE id = $id")"
echo "killed with $done_at_kill of 200 evaluations stored"
check "the kill came in the middle" test "$done_at_kill" -lt 200
check "only whole evaluations are stored" \
  test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $id")" = "$((done_at_kill * 2))"

start_server "$db" --workers 2 --quiet
check "the resumed tuning succeeds" test "$(wait_done "$id")" = succeeded
check "every evaluation is stored once" \
  test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $id")" = 400
check "its rows equal the uninterrupted run's" cmp -s "$WORK/reference.rows" <(study_rows "$db" "$id")
get_json "/api/studies/$id" >"$WORK/study.json"
study="$(cat "$WORK/study.json")"
reference_best="$(sqlite3 -batch -noheader "$WORK/reference.db" \
  "SELECT controller, printf('%.17g', MIN(objective)) FROM study_samples WHERE study_id = 1 GROUP BY controller")"
served_best="$(jq -r '.statistics.tuning[] | "\(.index)|\(.best_objective)"' <<<"$study")"
echo "best objectives: $(tr '\n' ' ' <<<"$reference_best")"
check "the best objectives are the uninterrupted run's" \
  test "$(awk -F'|' '{printf "%d|%.12g\n", $1, $2}' <<<"$reference_best")" = \
       "$(awk -F'|' '{printf "%d|%.12g\n", $1, $2}' <<<"$served_best")"
check "the report has the convergence of every evaluation" \
  jq -e '.statistics.tuning | length == 2 and all(.[]; (.objective | length) == 200 and (.best_so_far | length) == 200 and (.best_gains | length) == (.parameters | length))' <<<"$study" >/dev/null
check "best so far never rises" \
  jq -e '.statistics.tuning | all(.[]; [.best_so_far | to_entries[] | select(.key > 0)] | length >= 0) and all(.[]; .best_so_far as $b | [range(1; $b | length)] | all(. as $i | $b[$i] <= $b[$i - 1]))' <<<"$study" >/dev/null
check "the best gains beat the starting ones" \
  jq -e '.statistics.tuning | all(.[]; .best_objective <= .objective[0])' <<<"$study" >/dev/null
get_json "/api/studies/$id/samples?controller=1&limit=3" >"$WORK/samples.json"
check "a sample row holds its objective and gains" \
  jq -e --slurpfile t "$WORK/study.json" \
  '.samples[0].objective == $t[0].statistics.tuning[1].objective[0] and (.samples[0].parameters | length) == 4' \
  "$WORK/samples.json" >/dev/null

# --- the comparisons ------------------------------------------------------------------------------
job="$(jq .tuned_job_id <<<"$study")"
validation="$(jq .validation_study_id <<<"$study")"
check "a tuned job is linked" test "$job" != null
check "a validation study is linked" test "$validation" != null
check "the validation study succeeds" test "$(wait_done "$validation")" = succeeded
vstudy="$(get_json "/api/studies/$validation")"
check "the validation runs the tuned gains on 6 fresh plants" \
  jq -e --slurpfile t "$WORK/study.json" '.samples == 6 and .document.design.seed == 9 and
    .document.base.controllers[1].k[0] == $t[0].statistics.tuning[1].best_gains[0] and
    (.statistics.paired | length) == 1' <<<"$vstudy" >/dev/null
for _ in $(seq 1 300); do
  state="$(curl -fsS "$BASE/api/jobs/$job" | jq -r .status)"
  case "$state" in queued | running) sleep 0.1 ;; *) break ;; esac
done
check "the tuned job finishes" test "$state" = finished
curl -fsS "$BASE/api/jobs/$job" >"$WORK/job.json"
check "both tuned runs succeed" jq -e '.runs | length == 2 and all(.[]; .status == "succeeded")' "$WORK/job.json" >/dev/null
check "the tuned job's scenario has the best gains" \
  jq -e --slurpfile t "$WORK/study.json" \
  '.controllers[1].k[0] == $t[0].statistics.tuning[1].best_gains[0] and .controllers[0].K[0] == $t[0].statistics.tuning[0].best_gains[0]' \
  <(curl -fsS "$BASE/api/runs/$(jq '.run_ids[0]' "$WORK/job.json")" | jq .scenario) >/dev/null
check_recorded_answers
finish
