#!/usr/bin/env bash
# Bad study documents and bad parameters of the study routes against a real `nonholo serve`:
# each gets its 4xx problem (application/problem+json) naming the right JSON pointer into the
# study document (with the sample and the field for a bad expanded sample), nothing is stored
# (the study list is unchanged), and the server keeps serving.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/bad.db" --max-study-samples 1000 --quiet
paper="$TOP/data/presets/paper-cdc2022.json"
cases=0

# A valid study: a 2-point grid over the true mass, on the paper preset.
cat >"$WORK/valid.json" <<'EOF'
{"name": "probe", "base": {"preset": "paper-cdc2022"}, "design": {"type": "grid"},
 "parameters": [{"pointer": "/plant/m", "values": [2.5, 3.5]}]}
EOF

# problem STATUS NAME [curl options...] URL-PATH: the answer must be STATUS with a problem body,
# and when $pointer is set, an error at that JSON pointer.
pointer=""
problem() {
  local want="$1" name="$2"
  shift 2
  local path="${*: -1}"
  local args=("${@:1:$(($# - 1))}")
  cases=$((cases + 1))
  local got type
  got="$(curl -sS -o "$WORK/p.json" -D "$WORK/p.headers" -w '%{http_code}' "${args[@]}" \
    "$BASE$path" || true)"
  type="$(tr -d '\r' <"$WORK/p.headers" | sed -n 's/^Content-Type: //Ip' | tail -1)"
  check "$name: status $got, want $want" test "$got" = "$want"
  check "$name: problem+json" test "$type" = "application/problem+json"
  check "$name: a problem${pointer:+ with an error at $pointer}" is_problem "$want"
}

# is_problem STATUS: $WORK/p.json is a problem of STATUS (with an error at $pointer when set);
# prints its errors when not.
is_problem() {
  jq -e --argjson s "$1" --arg p "$pointer" \
    '(.type | startswith("urn:nonholo:problem:")) and .status == $s and (.detail | length > 0)
     and ($p == "" or ([.errors[]?.pointer] | index($p) != null))' "$WORK/p.json" >/dev/null ||
    { jq -c '.errors // .detail' "$WORK/p.json" >&2; false; }
}

# bad_doc STATUS POINTER NAME JQ-FILTER: the valid study changed by the filter is refused with
# an error at POINTER.
bad_doc() {
  jq --slurpfile paper "$paper" "$4" "$WORK/valid.json" >"$WORK/doc.json"
  pointer="$2"
  problem "$1" "$3" -X POST -H 'Content-Type: application/json' \
    --data-binary @"$WORK/doc.json" /api/studies
  pointer=""
}

# bad_body STATUS NAME BODY: a literal body, POSTed as JSON.
bad_body() {
  printf '%s' "$3" >"$WORK/doc.json"
  problem "$1" "$2" -X POST -H 'Content-Type: application/json' --data-binary @"$WORK/doc.json" \
    /api/studies
}

# A study to probe the parameters with.
post_json '/api/studies?wait=true' "$WORK/valid.json" >"$WORK/probe.json"
check "the probe study ran" test "$(cat "$WORK/status")" = 200
id="$(jq .id "$WORK/probe.json")"
curl -fsS "$BASE/api/studies" | jq -c '[.studies[] | {id, status}]' >"$WORK/before.json"

# Malformed JSON.
bad_body 400 "empty body" ''
bad_body 400 "truncated JSON" '{"base": {"preset": "paper-cdc2022"'
bad_body 400 "duplicate keys" '{"name": "a", "name": "b"}'
bad_body 400 "number out of range" '{"base": {"preset": "paper-cdc2022"}, "parameters": [{"pointer": "/plant/m", "values": [1e999]}]}'
bad_body 400 "nested 40 deep" "$(printf '%.0s[' {1..40})$(printf '%.0s]' {1..40})"
bad_body 422 "an array, not a study" '[1]'
bad_body 422 "empty object" '{}'
# The document.
bad_doc 422 /colour "unknown top-level field" '.colour = "red"'
bad_doc 422 /base "no base" 'del(.base)'
bad_doc 422 /base "base is a number" '.base = 3'
bad_doc 422 /base/preset "unknown preset" '.base.preset = "nope"'
bad_doc 422 /base/plant "a field beside the preset" '.base.plant = {"type": "wmr"}'
bad_doc 422 /base/plant/m "an invalid base scenario" '.base = ($paper[0] | .plant.m = -1)'
bad_doc 422 /base/controllers "a base without controllers" '.base = ($paper[0] | .controllers = [])'
bad_doc 422 /base/simulation/duration "a base over the duration limit" '.base = ($paper[0] | .simulation.duration = 601)'
# The design.
bad_doc 422 /design/type "unknown design" '.design.type = "bayesian"'
bad_doc 422 /design/samples "samples in a grid" '.design.samples = 5'
bad_doc 422 /design/samples "a random design without samples" '.design = {"type": "monte_carlo"} | .parameters[0] = {"pointer": "/plant/m", "distribution": {"type": "uniform", "min": 2, "max": 4}}'
bad_doc 422 /design/samples "zero samples" '.design = {"type": "sobol", "samples": 0} | .parameters[0] = {"pointer": "/plant/m", "distribution": {"type": "uniform", "min": 2, "max": 4}}'
bad_doc 422 /design/samples "fractional samples" '.design = {"type": "sobol", "samples": 2.5}'
bad_doc 422 /design/seed "negative seed" '.design = {"type": "sobol", "samples": 4, "seed": -1}'
bad_doc 422 /design/seed "seed is a string" '.design = {"type": "sobol", "samples": 4, "seed": "x"}'
bad_doc 422 /design/samples "more samples than the server allows" '.design = {"type": "monte_carlo", "samples": 2000} | .parameters[0] = {"pointer": "/plant/m", "distribution": {"type": "uniform", "min": 2, "max": 4}}'
bad_doc 422 /parameters "a grid over the sample limit" '.parameters = [{"pointer": "/plant/m", "linspace": [2, 4, 40]}, {"pointer": "/plant/Ic", "linspace": [4, 7, 40]}]'
# The parameters.
bad_doc 422 /parameters "no parameters" '.parameters = []'
bad_doc 422 /parameters "parameters is an object" '.parameters = {}'
bad_doc 422 /parameters "33 parameters" '.parameters = [range(33) | {"pointer": "/plant/m", "values": [3]}]'
bad_doc 422 /parameters/0 "a parameter that is not an object" '.parameters = [1]'
bad_doc 422 /parameters/0/pointer "no pointer" '.parameters[0] |= del(.pointer)'
bad_doc 422 /parameters/0/pointer "a pointer to an object" '.parameters[0].pointer = "/plant"'
bad_doc 422 /parameters/0/pointer "a pointer to a string" '.parameters[0].pointer = "/plant/type"'
bad_doc 422 /parameters/0/pointer "a pointer past a vector" '.parameters[0].pointer = "/plant/friction/7"'
bad_doc 422 /parameters/0/pointer "a pointer without a leading slash" '.parameters[0].pointer = "plant/m"'
bad_doc 422 /parameters/1/pointer "a field varied twice" '.parameters[1] = .parameters[0]'
bad_doc 422 /parameters/0/relative_to "relative_to pointing nowhere" '.parameters[0].relative_to = "/plant/weight"'
bad_doc 422 /parameters/0/relative_to "relative_to a later parameter" '.parameters[0].relative_to = "/plant/Ic" | .parameters[1] = {"pointer": "/plant/Ic", "values": [5]}'
bad_doc 422 /parameters/0/values "no numbers" '.parameters[0] |= del(.values)'
bad_doc 422 /parameters/0/linspace "values and linspace" '.parameters[0].linspace = [1, 2, 3]'
bad_doc 422 /parameters/0/values "empty values" '.parameters[0].values = []'
bad_doc 422 /parameters/0/values/1 "a value that is a string" '.parameters[0].values = [3, "x"]'
bad_doc 422 /parameters/0/linspace "linspace of two numbers" '.parameters[0] = {"pointer": "/plant/m", "linspace": [2, 4]}'
bad_doc 422 /parameters/0/linspace/2 "linspace count zero" '.parameters[0] = {"pointer": "/plant/m", "linspace": [2, 4, 0]}'
bad_doc 422 /parameters/0/logspace/0 "logspace from zero" '.parameters[0] = {"pointer": "/plant/m", "logspace": [0, 4, 3]}'
bad_doc 422 /parameters/0/logspace/0 "NumPy-style logspace exponents" '.parameters[0] = {"pointer": "/plant/m", "logspace": [-1, 1, 3]}'
check "NumPy-style logspace: both readings and the geomspace to write" \
  jq -e '.errors[0].message | test("not NumPy.s logspace from 10\\^first to 10\\^last; for 10\\^-1 to 10\\^1 write geomspace \\[0.1, 10, 3\\]")' "$WORK/p.json" >/dev/null
bad_doc 422 /parameters/0/geomspace/1 "geomspace to a negative end" '.parameters[0] = {"pointer": "/plant/m", "geomspace": [2, -4, 3]}'
bad_doc 422 /parameters/0/linspace/2 "a read error and a validation error together" '.colour = "red" | .parameters[0] = {"pointer": "/plant/m", "linspace": [2, 4, 5000]}'
check "both errors at once" jq -e '[.errors[].pointer] == ["/colour", "/parameters/0/linspace/2"]' "$WORK/p.json" >/dev/null
bad_doc 422 /parameters/0/step "unknown parameter field" '.parameters[0].step = 1'
bad_doc 422 /parameters/0/distribution "a distribution in a grid" '.parameters[0] = {"pointer": "/plant/m", "distribution": {"type": "uniform", "min": 2, "max": 4}}'
# Distributions.
random='.design = {"type": "monte_carlo", "samples": 8} | .parameters[0] = {"pointer": "/plant/m"}'
bad_doc 422 /parameters/0/distribution/type "unknown distribution" "$random"' | .parameters[0].distribution = {"type": "gamma", "min": 1, "max": 2}'
bad_doc 422 /parameters/0/distribution/min "min >= max" "$random"' | .parameters[0].distribution = {"type": "uniform", "min": 4, "max": 2}'
bad_doc 422 /parameters/0/distribution/min "a normal without bounds" "$random"' | .parameters[0].distribution = {"type": "normal", "mean": 3, "sd": 0.3}'
bad_doc 422 /parameters/0/distribution/sd "a normal with sd 0" "$random"' | .parameters[0].distribution = {"type": "normal", "mean": 3, "sd": 0, "min": 2, "max": 4}'
bad_doc 422 /parameters/0/distribution/min "loguniform from zero" "$random"' | .parameters[0].distribution = {"type": "loguniform", "min": 0, "max": 4}'
bad_doc 422 /parameters/0/distribution/sd "a field of another distribution" "$random"' | .parameters[0].distribution = {"type": "uniform", "min": 2, "max": 4, "sd": 1}'
bad_doc 422 /parameters/0/distribution/min "a bound that makes an invalid scenario" "$random"' | .parameters[0].distribution = {"type": "uniform", "min": -1, "max": 4}'
# Samples that make invalid scenarios, or ask for too much.
bad_doc 422 /parameters/0/values/1 "a list entry that makes an invalid scenario" '.parameters[0].values = [3, 0]'
bad_doc 422 /parameters/1 "a grid point that makes an invalid scenario" '.parameters = [{"pointer": "/simulation/record_rate", "values": [1000, 2000]}, {"pointer": "/simulation/metrics_rate", "values": [10000, 3000]}]'
check "the bad grid point names sample 3 and its field" \
  jq -e '.errors[0].sample == 3 and .errors[0].field == "/simulation/metrics_rate"' "$WORK/p.json" >/dev/null
bad_doc 422 /parameters/0 "a random draw that makes an invalid scenario" '.base = ($paper[0] | .simulation.integrator = "rk4") | .design = {"type": "monte_carlo", "samples": 200, "seed": 1} | .parameters = [{"pointer": "/simulation/dt", "distribution": {"type": "uniform", "min": 0.5, "max": 2}}, {"pointer": "/simulation/duration", "distribution": {"type": "uniform", "min": 0.5, "max": 8}}]'
check "the bad draw names its sample" jq -e '.errors[0].sample | type == "number"' "$WORK/p.json" >/dev/null
bad_doc 422 /parameters/0 "a sample over the duration limit" '.parameters[0] = {"pointer": "/simulation/duration", "values": [1, 601]}'
check "the sample over the limit is sample 1" jq -e '.type == "urn:nonholo:problem:limit-exceeded" and .errors[0].sample == 1' "$WORK/p.json" >/dev/null
# Transport.
problem 415 "text/plain study" -X POST -H 'Content-Type: text/plain' --data-binary @"$WORK/valid.json" /api/studies
check "the 415 speaks of a study document" jq -e '.detail == "send the study document as Content-Type: application/json"' "$WORK/p.json" >/dev/null
problem 400 "bad wait flag" -X POST -H 'Content-Type: application/json' --data-binary @"$WORK/valid.json" '/api/studies?wait=maybe'
problem 400 "a body on re-simulate" -X POST -H 'Content-Type: application/json' --data-binary '{}' "/api/studies/$id/samples/0/runs"
# Parameters and resources.
problem 400 "list limit zero" '/api/studies?limit=0'
problem 400 "list unknown status" '/api/studies?status=done'
problem 400 "list bad cursor" '/api/studies?cursor=%25%25'
problem 404 "unknown study" /api/studies/424242
problem 404 "samples of an unknown study" /api/studies/424242/samples
problem 400 "unknown sort" "/api/studies/$id/samples?sort=speed"
problem 400 "unknown controller" "/api/studies/$id/samples?controller=9"
problem 400 "unknown row status" "/api/studies/$id/samples?status=maybe"
problem 400 "unknown format" "/api/studies/$id/samples?format=xlsx"
problem 400 "samples limit over the maximum" "/api/studies/$id/samples?limit=100000"
problem 400 "bad samples cursor" "/api/studies/$id/samples?cursor=nope"
problem 400 "scatter without y" "/api/studies/$id/scatter?x=/plant/m"
problem 400 "scatter of an unvaried field" "/api/studies/$id/scatter?x=/plant/Ic&y=e_q.table_norm"
problem 400 "scatter of an unknown metric" "/api/studies/$id/scatter?x=/plant/m&y=speed"
problem 400 "unknown grid metric" "/api/studies/$id?grid_metrics=speed"
problem 404 "re-simulate a sample out of range" -X POST "/api/studies/$id/samples/2/runs"
problem 404 "cancel an unknown study" -X POST /api/studies/424242/cancel
problem 409 "cancel a finished study" -X POST "/api/studies/$id/cancel"
problem 404 "delete an unknown study" -X DELETE /api/studies/424242
problem 405 "PUT a study" -X PUT -H 'Content-Type: application/json' --data-binary '{}' "/api/studies/$id"
problem 404 "unknown study preset" /api/study-presets/nope
problem 400 "scenario fields without a preset" /api/scenario-fields
problem 404 "scenario fields of an unknown preset" '/api/scenario-fields?preset=nope'
jq '.plant.m = -1' "$paper" >"$WORK/badscenario.json"
problem 422 "scenario fields of an invalid scenario" -X POST -H 'Content-Type: application/json' --data-binary @"$WORK/badscenario.json" /api/scenario-fields

echo "$cases bad requests"
check "at least 30 bad requests" test "$cases" -ge 30
curl -fsS "$BASE/api/studies" | jq -c '[.studies[] | {id, status}]' >"$WORK/after.json"
check "nothing bad was stored (the study list is unchanged)" cmp -s "$WORK/before.json" "$WORK/after.json"
check "the database holds only the probe study" \
  test "$(sqlite3 -batch -noheader "$WORK/bad.db" 'SELECT COUNT(*) FROM studies')" = 1
post_json '/api/studies?wait=true' "$WORK/valid.json" >/dev/null
check "a valid study is still accepted" test "$(cat "$WORK/status")" = 200
stop_server TERM
finish
