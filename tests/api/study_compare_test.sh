#!/usr/bin/env bash
# Two studies side by side (GET /api/studies/compare): the same draws with and without the
# disturbance share their samples and are paired (a pair within one study equals that study's
# own paired statistics, the ECDFs are the studies' own); other draws, or another N, are not,
# and the answer says why; bad queries are 4xx naming the parameter. Every answer is checked
# against the OpenAPI document. Also: warnings on study answers, and what /api/health tells.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/c.db" --workers 2 --quiet

# 8 plants (mass +-20 %, friction drawn) on a 0.5 s paper scenario; both controllers.
jq '.simulation.duration = 0.5' "$TOP/data/presets/paper-cdc2022.json" >"$WORK/base.json"
study() {  # study NAME SEED SAMPLES DISTURBANCE
  jq -n --slurpfile base "$WORK/base.json" --arg name "$1" --argjson seed "$2" \
    --argjson n "$3" --argjson dist "$4" '{name: $name, base: ($base[0] | .disturbance.enabled = $dist),
    design: {type: "monte_carlo", samples: $n, seed: $seed},
    parameters: [
      {pointer: "/plant/m", relative_to: "/plant/m", distribution: {type: "uniform", min: 0.8, max: 1.2}},
      {pointer: "/plant/friction/0", distribution: {type: "uniform", min: 0, max: 0.2}}]}' >"$WORK/$1.json"
  post_json /api/studies "$WORK/$1.json" | jq .id
}
a="$(study with-disturbance 5 8 true)"
b="$(study without-disturbance 5 8 false)"
c="$(study other-draws 6 8 true)"
d="$(study fewer 5 4 true)"
for id in "$a" "$b" "$c" "$d"; do
  check "study $id succeeds" test "$(wait_done "$id")" = succeeded
done

# The same draws with and without the disturbance: paired.
cmp="$(get_json "/api/studies/compare?ids=$a,$b&metric=e_q.l2")"
check "the metric and its unit" jq -e '.metric == "e_q.l2" and (.unit | length > 0)' <<<"$cmp" >/dev/null
check "the studies in the order asked" jq -e --argjson a "$a" --argjson b "$b" '[.studies[].id] == [$a, $b]' <<<"$cmp" >/dev/null
check "paired, no reason" jq -e '.paired != null and .reason == null' <<<"$cmp" >/dev/null
check "every two of the 4 (study, controller): 6 pairs" jq -e '.paired | length == 6' <<<"$cmp" >/dev/null
check "each pair over the 8 samples" jq -e 'all(.paired[]; .statistics.n == 8 and .statistics.wins + .statistics.losses + .statistics.ties == 8)' <<<"$cmp" >/dev/null
get_json "/api/studies/$a" >"$WORK/a.json"
check "a pair within study a equals its own paired statistics" \
  jq -e --slurpfile s "$WORK/a.json" --argjson a "$a" \
  '(.paired[] | select(.a.study == $a and .b.study == $a) | .statistics) == ($s[0].statistics.paired[0].metrics["e_q.l2"])' <<<"$cmp" >/dev/null
check "the ECDFs and medians are the study's own" \
  jq -e --slurpfile s "$WORK/a.json" \
  '[.studies[0].controllers[] | {ecdf, median}] == [$s[0].statistics.controllers[] | .metrics["e_q.l2"] | {ecdf, median}]' <<<"$cmp" >/dev/null
check "counts per controller" jq -e 'all(.studies[].controllers[]; .n == 8 and .n_succeeded + .n_failed == 8)' <<<"$cmp" >/dev/null
check "a run against itself without the disturbance is a real comparison" \
  jq -e --argjson a "$a" --argjson b "$b" \
  '.paired[] | select(.a == {study: $a, controller: 0} and .b == {study: $b, controller: 0}) | .statistics.n_ratio == 8 and .statistics.median_ratio != 1' <<<"$cmp" >/dev/null

# Other draws, another N: not paired, and why.
cmp="$(get_json "/api/studies/compare?ids=$a,$c")"
check "other draws: paired null" jq -e '.paired == null' <<<"$cmp" >/dev/null
check "other draws: the reason names the sample and the field" \
  jq -e '.reason | test("sample 0 differs in /plant/m")' <<<"$cmp" >/dev/null
check "other draws: still the ECDFs of both" jq -e '.studies | length == 2 and all(.[]; .controllers | length == 2)' <<<"$cmp" >/dev/null
cmp="$(get_json "/api/studies/compare?ids=$a,$b,$d")"
check "another N: the reason gives both" jq -e '.paired == null and (.reason | test("has 8 samples, the second 4"))' <<<"$cmp" >/dev/null

# Bad queries.
bad() {  # bad NAME QUERY STATUS PARAMETER
  local status
  status="$(recorded_curl "$BASE/api/studies/compare$2")"
  check "$1: $3" test "$status" = "$3"
  [ -z "$4" ] || check "$1: names $4" jq -e --arg p "$4" '.errors[0].parameter == $p or (.detail | contains($p))' "$WORK/body" >/dev/null
}
bad "no ids" "" 400 ids
bad "one id" "?ids=$a" 400 ids
bad "an id twice" "?ids=$a,$a" 400 ids
bad "not an id" "?ids=$a,x" 400 ids
bad "nine ids" "?ids=1,2,3,4,5,6,7,8,9" 400 ids
bad "an unknown metric" "?ids=$a,$b&metric=speed" 400 metric
bad "a study that does not exist" "?ids=$a,999" 404 ""
# Accepted with warnings: a logspace, a varied field the base ignores, a Sobol N not a power of
# two; in the POST answer and, computed from the stored document, in every later one.
jq -n --slurpfile base "$WORK/base.json" '{name: "warned", base: ($base[0] | .disturbance.enabled = false),
  design: {type: "sobol", samples: 6, seed: 1},
  parameters: [
    {pointer: "/plant/m", distribution: {type: "uniform", min: 2.5, max: 3.5}},
    {pointer: "/disturbance/amplitude/0", logspace: [0.1, 1, 2]},
    {pointer: "/simulation/dt", values: [1e-4]}]}' >"$WORK/warned.json"
posted="$(post_json /api/studies "$WORK/warned.json")"
check "warned: accepted" test "$(cat "$WORK/status")" = 202
check "warned: the four warnings, by pointer" \
  jq -e '[.warnings[].pointer] == ["/parameters/1/logspace", "/parameters/1/pointer", "/parameters/2/pointer", "/design/samples"]' <<<"$posted" >/dev/null
check "warned: logspace is read as geomspace" jq -e '.warnings[0].message | test("read as geomspace")' <<<"$posted" >/dev/null
w="$(jq .id <<<"$posted")"
check "warned: succeeds" test "$(wait_done "$w")" = succeeded
check "warned: GET shows the same warnings" \
  jq -e --argjson p "$(jq .warnings <<<"$posted")" '.warnings == $p' <<<"$(get_json "/api/studies/$w")" >/dev/null
check "unwarned studies have none" jq -e '.warnings == []' <<<"$(get_json "/api/studies/$a")" >/dev/null

# The health answer names the database file, not its path, and warns when uPlot is missing.
health="$(get_json /api/health)"
check "health: the database's file name" jq -e '.database == "c.db"' <<<"$health" >/dev/null
check "health: no warnings with uPlot installed" jq -e '.warnings == []' <<<"$health" >/dev/null
check_recorded_answers
stop_server TERM
mkdir -p "$WORK/bare-web"
cp "$TOP/web/index.html" "$WORK/bare-web/"
: >"$WORK/serve.err"
"$NONHOLO" serve --port 0 --db "$WORK/c.db" --web "$WORK/bare-web" --presets "$TOP/data/presets" \
  --quiet >"$WORK/serve.out" 2>"$WORK/serve.err" &
SERVER_PID=$!
for _ in $(seq 1 200); do
  BASE="$(sed -n 's|.*serving \(http://[^ ]*\)/ .*|\1|p' "$WORK/serve.out")"
  [ -n "$BASE" ] && curl -fsS "$BASE/api/health" >/dev/null 2>&1 && break
  sleep 0.05
done
check "without uPlot: a warning at start-up" grep -q "warning: the dashboard's uPlot is missing" "$WORK/serve.err"
check "without uPlot: a warning in /api/health" \
  jq -e '.warnings | length == 1 and (.[0] | test("uPlot is missing"))' <<<"$(curl -fsS "$BASE/api/health")" >/dev/null
stop_server TERM
finish
