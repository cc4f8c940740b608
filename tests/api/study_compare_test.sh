#!/usr/bin/env bash
# Two studies side by side (GET /api/studies/compare): the same draws with and without the
# disturbance share their samples and are paired (a pair within one study equals that study's
# own paired statistics, the ECDFs are the studies' own); other draws, or another N, are not,
# and the answer says why; bad queries are 4xx naming the parameter. Every answer is checked
# against the OpenAPI document.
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
check_recorded_answers
finish
