#!/usr/bin/env bash
# A study over a plant parameter with curl against a real `nonholo serve` (issue 21): a grid
# over the tractor-trailer's trailer mass /plant/parameters/m1, once absolute and once with the
# controllers' nominal mass relative to it (relative_to); each sample's values are the ones
# asked for, a re-simulated sample's scenario carries them, both controllers ran every sample;
# an unknown parameter name is 422 at /parameters/0/pointer listing the plant's parameters, with
# nothing stored; every answer conforms to the OpenAPI document.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/s.db" --quiet

# The trailer preset over a short horizon, as the study's base.
get_json /api/presets/tractor-trailer | jq '.simulation.duration = 0.5' >"$WORK/base.json"
study_of() {  # study_of PARAMETERS-JSON: a grid study document over the base
  jq --argjson p "$1" '{name: "trailer-m1", base: ., design: {type: "grid"}, parameters: $p}' \
    "$WORK/base.json"
}

# Absolute values of the trailer mass.
study_of '[{"pointer": "/plant/parameters/m1", "values": [1.0, 2.0]}]' >"$WORK/abs.json"
post_json /api/studies "$WORK/abs.json" >"$WORK/abs.out"
check "the study over /plant/parameters/m1 is accepted (202)" test "$(cat "$WORK/status")" = 202
abs="$(jq .id "$WORK/abs.out")"
check "it carries the parameter's unit" jq -e '.parameters == [{"pointer": "/plant/parameters/m1",
  "relative_to": null, "unit": "kg"}]' "$WORK/abs.out" >/dev/null
check "it succeeds" test "$(wait_done "$abs")" = succeeded
samples="$(get_json "/api/studies/$abs/samples")"
check "one row per sample and controller" test "$(jq '.samples | length' <<<"$samples")" = 4
check "the samples take m1 = 1 and 2 kg" test \
  "$(jq -c '[.samples[] | select(.controller == 0) | .parameters[0]]' <<<"$samples")" = '[1,2]'
check "both controllers ran every sample and succeeded" test "$(jq -c '[.samples[] |
  [.sample, .controller, .status]]' <<<"$samples")" \
  = '[[0,0,"succeeded"],[0,1,"succeeded"],[1,0,"succeeded"],[1,1,"succeeded"]]'
check "the trailer mass changes the error" jq -e '[.samples[] | select(.controller == 0) |
  .metrics."e_q.table_norm"] | .[0] != .[1]' <<<"$samples" >/dev/null

# The controllers' nominal trailer mass relative to the true one: 0.5 and 1.5 times it.
study_of '[{"pointer": "/plant/parameters/m1", "values": [1.0, 2.0]},
  {"pointer": "/nominal/parameters/m1", "relative_to": "/plant/parameters/m1",
   "values": [0.5, 1.5]}]' >"$WORK/rel.json"
post_json /api/studies "$WORK/rel.json" >"$WORK/rel.out"
check "the study with relative_to is accepted (202)" test "$(cat "$WORK/status")" = 202
rel="$(jq .id "$WORK/rel.out")"
check "it says what the nominal mass is relative to" jq -e '.parameters[1] ==
  {"pointer": "/nominal/parameters/m1", "relative_to": "/plant/parameters/m1", "unit": "kg"}' \
  "$WORK/rel.out" >/dev/null
check "it succeeds" test "$(wait_done "$rel")" = succeeded
samples="$(get_json "/api/studies/$rel/samples")"
check "every pair of the grid, the nominal mass as the factor times the true one" test \
  "$(jq -c '[.samples[] | select(.controller == 0) | .parameters]' <<<"$samples")" \
  = '[[1,0.5],[1,1.5],[2,1],[2,3]]'
check "both controllers ran the 4 samples" test \
  "$(jq -c '[.samples[] | select(.status == "succeeded") | .controller] | group_by(.) |
  map(length)' <<<"$samples")" = '[4,4]'
# The last sample re-simulated: its scenario is the base with m1 = 2 kg and nominal m1 = 3 kg.
job="$(recorded_curl -X POST "$BASE/api/studies/$rel/samples/3/runs")"
check "re-simulating sample 3 is 202" test "$job" = 202
run="$(jq '.run_ids[0]' "$WORK/body")"
scenario="$(get_json "/api/runs/$run" | jq -c .scenario)"
check "its plant's m1 is 2 kg" test "$(jq .plant.parameters.m1 <<<"$scenario")" = 2
check "its controllers are told m1 = 3 kg" test "$(jq .nominal.parameters.m1 <<<"$scenario")" = 3
check "the rest of the plant is the preset's" test "$(jq .plant.parameters.m <<<"$scenario")" = 3

# An unknown parameter name: refused where it is, with the plant's parameters, nothing stored.
before="$(curl -fsS "$BASE/api/studies" | jq '.studies | length')"
study_of '[{"pointer": "/plant/parameters/mass", "values": [1.0, 2.0]}]' >"$WORK/bad.json"
post_json /api/studies "$WORK/bad.json" >/dev/null
check "an unknown parameter is 422" test "$(cat "$WORK/status")" = 422
check "422 at /parameters/0/pointer" test "$(jq -c '[.errors[].pointer]' "$WORK/body")" \
  = '["/parameters/0/pointer"]'
check "it names the pointer and lists the plant's parameters" jq -e '.errors[0].message |
  contains("/plant/parameters/mass") and contains("tractor-trailer") and
  contains("m, Ic, d, R, L, cx, cy, cphi, ct, a, L1, c1, m1, I1")' "$WORK/body" >/dev/null
check "nothing was stored" test "$(curl -fsS "$BASE/api/studies" | jq '.studies | length')" = "$before"

check_recorded_answers
stop_server TERM
finish
