#!/usr/bin/env bash
# /api/scenario-fields with curl against a real `nonholo serve`: the facts of every numeric field
# (value, default, unit, the values allowed, the range offered) for the robot and for described
# plants (each parameter with its nominal and declared range; /reference/initial/NAME and the
# initial conditions in the coordinates' units), of a preset, of a plant description and of a
# posted scenario; the validation refuses, at the same pointer and naming the same range, every
# value just outside the allowed range served; bad requests name what is wrong; nothing is
# stored; every answer conforms to the OpenAPI document.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/f.db" --quiet
trailer="$TOP/data/plants/tractor-trailer.json"
field() { jq -c --arg p "$2" '.[] | select(.pointer == $p)' <<<"$1"; }

# A plant description: its parameters at the description's values, with nominal and range.
plant="$(get_json '/api/scenario-fields?plant=tractor-trailer')"
check "?plant= answers 200" test "$(jq .http_code "$WORK/write")" = 200
check "?plant= lists every parameter, true then nominal" \
  test "$(jq -c '[.[].pointer]' <<<"$plant")" = "$(jq -c '[.parameters[].name | "/plant/parameters/" + .] +
    [.parameters[].name | "/nominal/parameters/" + .]' "$trailer")"
check "m1: value, nominal, default, unit, doc and the declared min" jq -e '
  .value == 1.5 and .nominal == 1.5 and .default == 1.5 and .unit == "kg" and
  .description == "trailer mass" and .allowed == {min: 0, min_open: false, max: null,
  max_open: false, nonzero: false, text: ">= 0"} and .min == 0.75 and .max == 3' \
  <<<"$(field "$plant" /plant/parameters/m1)" >/dev/null
check "nominal R is the description's nominal" jq -e '.value == 0.15 and .default == 0.15' \
  <<<"$(field "$plant" /nominal/parameters/R)" >/dev/null
check "true R has its nominal beside it" jq -e '.value == 0.13 and .nominal == 0.15' \
  <<<"$(field "$plant" /plant/parameters/R)" >/dev/null
check "a parameter without a declared range allows any finite value" jq -e '
  .allowed.min == null and .allowed.max == null and .allowed.text == "finite"' \
  <<<"$(field "$plant" /plant/parameters/c1)" >/dev/null

# A described plant's preset: the parameters, then the rest in the coordinates' units.
preset="$(get_json '/api/scenario-fields?preset=tractor-trailer')"
check "the preset lists the parameters first" \
  test "$(jq -r '.[0].pointer' <<<"$preset")" = /plant/parameters/m
check "q_d(0) of the trailer's yaw, in rad" jq -e '.unit == "rad" and .value < 0' \
  <<<"$(field "$preset" /reference/initial/th1)" >/dev/null
check "q(0) and q'(0) of th1 in its unit" test \
  "$(jq -c '[.[] | select(.pointer == "/initial/q/3" or .pointer == "/initial/qdot/3") | .unit]' \
  <<<"$preset")" = '["rad","rad/s"]'
check "no robot field of a described plant" \
  test "$(jq '[.[] | select(.pointer == "/plant/m" or .pointer == "/nominal/R")] | length' <<<"$preset")" = 0

# A posted scenario: its own nominal values.
jq '.nominal = {parameters: {m1: 2.0}}' "$TOP/data/presets/tractor-trailer.json" >"$WORK/mine.json"
posted="$(post_json /api/scenario-fields "$WORK/mine.json")"
check "POST answers 200" test "$(cat "$WORK/status")" = 200
check "the posted nominal beside the true value" jq -e '.value == 1.5 and .nominal == 2 and .default == 1.5' \
  <<<"$(field "$posted" /plant/parameters/m1)" >/dev/null
check "the posted nominal" jq -e '.value == 2 and .default == 1.5' \
  <<<"$(field "$posted" /nominal/parameters/m1)" >/dev/null

# The robot: the table's facts.
robot="$(get_json '/api/scenario-fields?preset=paper-cdc2022')"
check "duration: (0, 3600], default 4 s" jq -e '.unit == "s" and .default == 4 and
  .allowed == {min: 0, min_open: true, max: 3600, max_open: false, nonzero: false, text: "in (0, 3600]"}' \
  <<<"$(field "$robot" /simulation/duration)" >/dev/null
check "the circle's rate: != 0" jq -e '.allowed.nonzero and .allowed.text == "!= 0"' \
  <<<"$(field "$robot" /reference/rate)" >/dev/null
check "max_rhs_evals: a count in [1, 1e+18]" jq -e '.integer and .allowed.text == "in [1, 1e+18]"' \
  <<<"$(field "$robot" /simulation/max_rhs_evals)" >/dev/null

# Every value just outside a served range is refused at that pointer, naming that range: the
# ends themselves when open, a little beyond when closed, 0 when 0 is refused.
outside() {
  jq -c 'def abs: if . < 0 then -. else . end;
    def beyond(sign): . + sign * 1e-6 * ([1, abs] | max);
    .[] | .pointer as $p | .allowed as $a |
    ([if $a.min == null then empty elif $a.min_open then $a.min else ($a.min | beyond(-1)) end,
      if $a.max == null then empty elif $a.max_open then $a.max else ($a.max | beyond(1)) end,
      if $a.nonzero then 0 else empty end][] | {pointer: $p, value: ., text: $a.text})' <<<"$1"
}
refusals() {
  local base="$1" fields="$2" wrong=0 tried=0
  while read -r probe; do
    local pointer value text
    pointer="$(jq -r .pointer <<<"$probe")"
    value="$(jq .value <<<"$probe")"
    text="$(jq -r .text <<<"$probe")"
    jq --arg p "$pointer" --argjson v "$value" 'setpath($p | ltrimstr("/") | split("/") |
      map(if test("^[0-9]+$") then tonumber else . end); $v)' "$base" >"$WORK/probe.json"
    post_json /api/scenario-fields "$WORK/probe.json" >/dev/null
    tried=$((tried + 1))
    if ! [ "$(cat "$WORK/status")" = 422 ] || ! jq -e --arg p "$pointer" --arg t "must be $text" \
      'any(.errors[]; .pointer == $p and (.message | startswith($t)))' "$WORK/body" >/dev/null; then
      echo "  $pointer = $value: not refused as 'must be $text': $(cat "$WORK/body")" >&2
      wrong=$((wrong + 1))
    fi
  done < <(outside "$fields")
  echo "  $tried values just outside tried" >&2
  [ "$wrong" = 0 ] && [ "$tried" -gt 10 ]
}
curl -fsS "$BASE/api/presets/paper-cdc2022?resolved=true" >"$WORK/paper.json"
check "the robot's values just outside each served range are refused naming it" \
  refusals "$WORK/paper.json" "$robot"
curl -fsS "$BASE/api/presets/tractor-trailer?resolved=true" >"$WORK/trailer.json"
check "the trailer's values just outside each served range are refused naming it" \
  refusals "$WORK/trailer.json" "$(jq -c '[.[] | select(.pointer | startswith("/plant/") or startswith("/nominal/"))]' <<<"$preset")"

# Bad requests.
check "an unknown plant is 404" test "$(recorded_curl "$BASE/api/scenario-fields?plant=no-such-plant")" = 404
check "404 names it and the available ones" jq -e '.detail | contains("no-such-plant") and
  contains("tractor-trailer")' "$WORK/body" >/dev/null
check "an empty plant is 400" test "$(recorded_curl "$BASE/api/scenario-fields?plant=")" = 400
check "preset and plant together are 400" \
  test "$(recorded_curl "$BASE/api/scenario-fields?preset=paper-cdc2022&plant=wmr")" = 400
check "400 names the parameter" jq -e '.errors[0].pointer == "plant" or (.detail | contains("plant"))' \
  "$WORK/body" >/dev/null
check "neither is 400" test "$(recorded_curl "$BASE/api/scenario-fields")" = 400

check_recorded_answers
check "nothing was stored" test "$(curl -fsS "$BASE/api/health" | jq .runs.total)" = 0
stop_server TERM
finish
