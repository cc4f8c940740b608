#!/usr/bin/env bash
# Plant descriptions with curl against a real `nonholo serve` and with `nonholo plant`: list the
# built-ins, read one, check the tractor-trailer (the full report of SPEC 9.3) and broken copies
# of it (each problem at its JSON pointer, a parse error at its column, a failed check with its
# point); nothing is stored; every answer conforms to the OpenAPI document.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/p.db" --quiet
trailer="$TOP/data/plants/tractor-trailer.json"

# The built-ins.
list="$(get_json /api/plants)"
check "GET /api/plants answers 200" test "$(cat "$WORK/write" | jq .http_code)" = 200
check "the three built-ins" test "$(jq -c '[.plants[].name] | sort' <<<"$list")" \
  = '["mobile-manipulator","tractor-trailer","wmr"]'
check "none unreadable" test "$(jq '.unreadable | length' <<<"$list")" = 0
check "the trailer's sizes" jq -e '.plants[] | select(.name == "tractor-trailer") |
  .n == 4 and .m == 2 and .r == 2' <<<"$list" >/dev/null
check "the trailer's coordinates with units" test "$(jq -c '.plants[] |
  select(.name == "tractor-trailer") | .coordinates' <<<"$list")" = \
  "$(jq -c .coordinates "$trailer")"
check "the trailer's m1 with value, nominal, unit and doc" jq -e '.plants[] |
  select(.name == "tractor-trailer") | .parameters[] | select(.name == "m1") |
  .value == 1.5 and .nominal == 1.5 and .unit == "kg" and (.doc | length > 0)' <<<"$list" >/dev/null
check "nominal R is what the controllers are told" jq -e '.plants[] |
  select(.name == "tractor-trailer") | .parameters[] | select(.name == "R") |
  .value == 0.13 and .nominal == 0.15' <<<"$list" >/dev/null
check "the trailer axle is a point" jq -e '.plants[] | select(.name == "tractor-trailer") |
  .pose and (.points | index("trailer axle"))' <<<"$list" >/dev/null

one="$(get_json /api/plants/tractor-trailer)"
check "GET /api/plants/tractor-trailer gives the description" \
  test "$(jq -c '[.name, .null_space, .points]' <<<"$one")" = "$(jq -c '[.name, .null_space, .points]' "$trailer")"
check "an unknown plant is 404" test "$(recorded_curl "$BASE/api/plants/no-such-plant")" = 404
check "404 names it" jq -e '.detail | contains("no-such-plant")' "$WORK/body" >/dev/null

# The check report of a good description.
report="$(post_json /api/plants/check "$trailer")"
check "POST /api/plants/check answers 200" test "$(cat "$WORK/status")" = 200
check "the report's sizes" test "$(jq -c .sizes <<<"$report")" = '{"m":2,"n":4,"r":2}'
check "q(0) and 64 sample points" test "$(jq .points <<<"$report")" = 65
check "the trailer's nine checks in order" test "$(jq -c '[.checks[].name]' <<<"$report")" = \
  '["finite","M symmetric","M positive definite","A S = 0","S full column rank","Bbar of rank r (Assumption 1)","Property 3'"'"'","T quadratic in q'"'"'","pose moves as a unicycle"]'
check "every check passed within its tolerance" jq -e 'all(.checks[]; .passed and
  (if .bound == "max" then .worst <= .tolerance else .worst >= .tolerance end))' <<<"$report" >/dev/null
check "each check says where its worst value was" jq -e 'all(.checks[]; (.at.q | length) == 4 and
  (.at.q_dot | length) == 4 and .at.point >= 0 and .at.point <= 64)' <<<"$report" >/dev/null
check "a residual at most 1e-9 where one is bounded so" jq -e '.checks[] |
  select(.name == "A S = 0") | .worst <= 1e-9 and .condition == "|A S| <= 1e-9 |A| |S|"' <<<"$report" >/dev/null
check "Mbar's eigenvalue range and condition number" jq -e '.mbar | .eigenvalue_min > 0 and
  .eigenvalue_max >= .eigenvalue_min and .condition >= 1 and
  .condition <= .eigenvalue_max / .eigenvalue_min * (1 + 1e-12)' <<<"$report" >/dev/null
check "the tape's size and cost per right-hand side" jq -e '.tape | .instructions > 0 and
  .rhs_autodiff_instructions > 0 and .rhs_double_instructions > 0 and .rhs_seconds > 0' \
  <<<"$report" >/dev/null

# broken NAME STATUS POINTER JQ-FILTER [COLUMN]: the trailer changed by the filter, checked: the
# status, and the first error at POINTER (and COLUMN).
broken() {
  jq "$4" "$trailer" >"$WORK/broken.json"
  post_json /api/plants/check "$WORK/broken.json" >/dev/null
  check "$1: status $(cat "$WORK/status"), want $2" test "$(cat "$WORK/status")" = "$2"
  check "$1: invalid-plant" jq -e '.type == "urn:nonholo:problem:invalid-plant"' "$WORK/body" >/dev/null
  check "$1: at $3" test "$(jq -r '.errors[0].pointer' "$WORK/body")" = "$3"
  if [ -n "${5:-}" ]; then
    check "$1: at column $5" test "$(jq '.errors[0].column' "$WORK/body")" = "$5"
  fi
}
broken "a parse error" 422 /null_space/3/0 '.null_space[3][0] = "sin(th0 - th1) */ L1"' 17
broken "an unknown name" 422 /points/0/x '.points[0].x = "x - a*cos(th0) - L2*cos(th1)"' 18
broken "an unknown function" 422 /kinetic_energy '.kinetic_energy = "0.5*m*sq(x_dot)"' 7
broken "a domain's expression" 422 /domain/0/expression '.domain[0].expression = "abs(th0 - th1"'
broken "a missing row of S" 422 /null_space 'del(.null_space[3])'
broken "an unknown field" 422 /inertial '.inertial = []'
broken "a parameter below its min" 422 /parameters/0/value '.parameters[0].value = -1'
broken "a coordinate named after a function" 422 /coordinates/3/name '.coordinates[3].name = "sin"'
broken "a negative kinetic energy" 422 /kinetic_energy '.kinetic_energy = "-(" + .kinetic_energy + ")"'
check "a failed check names itself and the point" jq -e '.errors[0].message |
  contains("M positive definite fails") and contains("at x = 0, y = 0, th0 = 0, th1 = 0; x_dot = ")' \
  "$WORK/body" >/dev/null
broken "S off the constraints' null space" 422 /null_space '.null_space[3][0] = "2*sin(th0 - th1)/L1"'
check "A S = 0 fails at a point" jq -e '.errors[0].message | contains("A S = 0 fails") and
  test("at x = [^;]*; x_dot = .*, th1_dot = ")' "$WORK/body" >/dev/null
jq '.null_space[3][0] = "sin(th0 - th1 */ L1" | .points[0].y = "q"' "$trailer" >"$WORK/two.json"
post_json /api/plants/check "$WORK/two.json" >/dev/null
check "every broken expression at once" test "$(jq -c '[.errors[].pointer]' "$WORK/body")" \
  = '["/null_space/3/0","/points/0/y"]'
printf '%s' '{"name": "x",' >"$WORK/bad.json"
post_json /api/plants/check "$WORK/bad.json" >/dev/null
check "not JSON is 400" test "$(cat "$WORK/status")" = 400
jq --arg pad "$(head -c 70000 /dev/zero | tr '\0' ' ')" '.description = $pad' "$trailer" >"$WORK/big.json"
post_json /api/plants/check "$WORK/big.json" >/dev/null
check "a description over 64 KB is 422" test "$(cat "$WORK/status")" = 422
check "over 64 KB names the bound" jq -e '.errors[0].message | contains("65536")' "$WORK/body" >/dev/null
check "text/plain is 415" test "$(recorded_curl -X POST -H 'Content-Type: text/plain' \
  --data-binary @"$trailer" "$BASE/api/plants/check")" = 415
check "the 415 speaks of a plant description" \
  jq -e '.detail == "send the plant description as Content-Type: application/json"' "$WORK/body" >/dev/null

check_recorded_answers
check "nothing was stored" test "$(curl -fsS "$BASE/api/health" | jq .runs.total)" = 0
stop_server TERM

# The CLI gives the same.
(cd "$TOP" && "$NONHOLO" plant list) >"$WORK/list.txt"
check "nonholo plant list names the trailer" grep -q '^tractor-trailer  (n = 4, m = 2, r = 2)' "$WORK/list.txt"
check "nonholo plant list gives th1's unit" grep -q 'th1 \[rad\]' "$WORK/list.txt"
"$NONHOLO" plant check "$trailer" >"$WORK/check.txt"
check "nonholo plant check prints the sizes" grep -q 'n = 4 coordinates, r = 2 velocities and inputs, m = 2 constraints' "$WORK/check.txt"
check "nonholo plant check prints every check" test "$(grep -c '^    .* at point [0-9]' "$WORK/check.txt")" = 9
check "nonholo plant check prints Mbar's range" grep -q '^  Mbar: eigenvalues in \[' "$WORK/check.txt"
check "nonholo plant check prints the tape's cost" grep -q '^  tape: [0-9]* instructions; one right-hand side' "$WORK/check.txt"
"$NONHOLO" plant check "$trailer" --json >"$WORK/check.json"
check "nonholo plant check --json is the API's report (but the measured time)" \
  test "$(jq -c 'del(.tape.rhs_seconds)' "$WORK/check.json")" = "$(jq -c 'del(.tape.rhs_seconds)' <<<"$report")"
status=0
"$NONHOLO" plant check "$WORK/two.json" 2>"$WORK/errors.txt" || status=$?
check "a broken description exits 1" test "$status" = 1
check "each error at its pointer" test "$(cut -d: -f2 "$WORK/errors.txt" | tr -d ' ' | tr '\n' ' ')" \
  = "/null_space/3/0 /points/0/y "
check "the parse error's column" grep -q 'column' "$WORK/errors.txt"
check "--help names the plant files" sh -c "'$NONHOLO' plant --help | grep -q data/plants/tractor-trailer.json"
finish
