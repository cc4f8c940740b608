#!/usr/bin/env bash
# A corpus of bad requests against a real `nonholo serve`: each must get its documented 4xx
# with an application/problem+json body (type, title, status, detail), nothing may be stored,
# and the server must still answer /api/health afterwards.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/bad.db" --max-duration 600 --max-queue 1000
preset="$TOP/data/presets/paper-cdc2022.json"
cases=0

# bad STATUS NAME [curl options...] URL-PATH: the request must answer STATUS with a problem.
# Every answer is recorded and checked against the OpenAPI document at the end.
bad() {
  local want="$1" name="$2"
  shift 2
  local path="${*: -1}"
  local args=("${@:1:$(($# - 1))}")
  cases=$((cases + 1))
  local got type
  got="$(recorded_curl "${args[@]}" "$BASE$path")"
  type="$(tr -d '\r' <"$WORK/headers" | sed -n 's/^Content-Type: //Ip' | tail -1)"
  check "$name: status $got, want $want" test "$got" = "$want"
  check "$name: problem+json" test "$type" = "application/problem+json"
  check "$name: problem fields" jq -e --argjson s "$want" \
    '(.type | startswith("urn:nonholo:problem:")) and (.title | length > 0) and .status == $s and (.detail | length > 0)' \
    "$WORK/body" >/dev/null
}

# bad_doc STATUS NAME JQ-FILTER: the paper preset changed by the filter, POSTed.
bad_doc() {
  jq "$3" "$preset" >"$WORK/doc.json"
  bad "$1" "$2" -X POST -H 'Content-Type: application/json' --data-binary @"$WORK/doc.json" /api/runs
}

# bad_body STATUS NAME BODY: a literal body, POSTed as JSON.
bad_body() {
  printf '%s' "$3" >"$WORK/doc.json"
  bad "$1" "$2" -X POST -H 'Content-Type: application/json' --data-binary @"$WORK/doc.json" /api/runs
}

# Malformed JSON and structure.
bad_body 400 "empty body" ''
bad_body 400 "truncated JSON" '{"plant": {"type": "wmr"'
bad_body 400 "trailing garbage" '{} x'
bad_body 400 "single quotes" "{'plant': 1}"
bad_body 400 "NaN literal" '{"plant": {"type": "wmr", "m": NaN}}'
bad_body 400 "number out of range" '{"plant": {"type": "wmr", "m": 1e999}}'
bad_body 400 "nested 40 deep" "$(printf '%.0s[' {1..40})$(printf '%.0s]' {1..40})"
bad_body 400 "duplicate keys" '{"name": "a", "name": "b"}'
bad_body 422 "array instead of object" '[1, 2, 3]'
bad_body 422 "string document" '"scenario"'
bad_body 422 "empty object (required fields)" '{}'
# Wrong types, unknown fields and names, ranges.
bad_doc 422 "mass is a string" '.plant.m = "heavy"'
bad_doc 422 "negative mass" '.plant.m = -3'
bad_doc 422 "zero wheel radius" '.plant.R = 0'
bad_doc 422 "unknown top-level field" '.colour = "red"'
bad_doc 422 "unknown plant field" '.plant.mass = 3'
bad_doc 422 "unknown plant type" '.plant.type = "drone"'
bad_doc 422 "unknown reference type" '.reference.type = "spiral"'
bad_doc 422 "reference field of another type" '.reference.wavelength = 3'
bad_doc 422 "unknown controller type" '.controllers[0].type = "pid"'
bad_doc 422 "unknown knowledge" '.controllers[1].knowledge = "psychic"'
bad_doc 422 "no controllers" '.controllers = []'
bad_doc 422 "controllers not a list" '.controllers = {}'
bad_doc 422 "gain vector too short" '.controllers[0].K = [1]'
bad_doc 422 "Tbar of one" '.controllers[0].Tbar = 1'
bad_doc 422 "initial q wrong size" '.initial.q = [1, 2]'
bad_doc 422 "negative duration" '.simulation.duration = -1'
bad_doc 422 "unknown integrator" '.simulation.integrator = "euler"'
bad_doc 422 "zero tolerance" '.simulation.rtol = 0'
bad_doc 422 "disturbance enabled is a number" '.disturbance.enabled = 1'
# Too much work.
bad_doc 422 "duration over the limit" '.simulation.duration = 601'
bad_doc 422 "too many samples" '.simulation.duration = 600 | .simulation.record_rate = 10000 | .simulation.metrics_rate = 10000'
# Transport: media type, coding, length, size.
bad 415 "text/plain body" -X POST -H 'Content-Type: text/plain' --data-binary @"$preset" /api/runs
bad 415 "form body" -X POST --data-binary @"$preset" /api/runs
bad 415 "gzip body" -X POST -H 'Content-Type: application/json' -H 'Content-Encoding: gzip' --data-binary @"$preset" /api/runs
bad 413 "chunked body" -X POST -H 'Content-Type: application/json' -H 'Transfer-Encoding: chunked' --data-binary @"$preset" /api/runs
head -c 1048577 /dev/zero | tr '\0' ' ' >"$WORK/big.json"
bad 413 "body over 1 MiB" -X POST -H 'Content-Type: application/json' --data-binary @"$WORK/big.json" /api/runs
bad 413 "body over 1 MiB without Expect" -X POST -H 'Expect:' -H 'Content-Type: application/json' --data-binary @"$WORK/big.json" /api/runs
bad 411 "no Content-Length" -X POST -H 'Content-Type: application/json' /api/runs
bad 400 "bad Idempotency-Key" -X POST -H 'Content-Type: application/json' -H 'Idempotency-Key: a b' --data-binary @"$preset" /api/runs
bad 400 "bad wait flag" -X POST -H 'Content-Type: application/json' --data-binary @"$preset" '/api/runs?wait=maybe'
# Routes, methods and resources.
bad 404 "unknown API route" /api/nothing
bad 404 "unknown run" /api/runs/424242
bad 404 "non-numeric run id" /api/runs/abc
bad 404 "unknown job" /api/jobs/424242
bad 404 "unknown run series" /api/runs/424242/series
bad 404 "cancel unknown run" -X POST /api/runs/424242/cancel
bad 404 "delete unknown run" -X DELETE /api/runs/424242
bad 404 "unknown preset" /api/presets/nope
bad 404 "unknown static file" /js/nope.js
bad 404 "traversal" --path-as-is /../../etc/passwd
bad 404 "encoded traversal" --path-as-is /%2e%2e/%2e%2e/etc/passwd
bad 404 "node_modules" /node_modules/uplot/package.json
bad 405 "PUT runs" -X PUT -H 'Content-Type: application/json' --data-binary '{}' /api/runs
bad 405 "DELETE health" -X DELETE /api/health
bad 405 "PATCH run" -X PATCH -H 'Content-Type: application/json' --data-binary '{}' /api/runs/1
bad 405 "GET cancel" /api/runs/1/cancel
bad 405 "OPTIONS runs (no CORS)" -X OPTIONS /api/runs
bad 405 "POST to a static file" -X POST -H 'Content-Type: text/plain' --data-binary 'x' /index.html
# Query parameters.
bad 400 "limit zero" '/api/runs?limit=0'
bad 400 "limit over the maximum" '/api/runs?limit=100000'
bad 400 "bad cursor" '/api/runs?cursor=%%%'
bad 400 "unknown status" '/api/runs?status=done'
bad 400 "unknown controller" '/api/runs?controller=pid'
bad 400 "compare without runs" '/api/compare'
bad 400 "compare bad id" '/api/compare?runs=1,two'
bad 404 "compare unknown run" '/api/compare?runs=424242'
bad 400 "compare bad all" '/api/compare?runs=1&all=perhaps'
# Security.
bad 403 "DNS rebinding Host" -H 'Host: attacker.example' /api/health

# A run to probe the series parameters and conflicts with.
post_json '/api/runs?wait=true' <(jq '.simulation.duration = 0.5' "$preset") >"$WORK/job.json"
run="$(jq '.run_ids[0]' "$WORK/job.json")"
bad 400 "unknown channel" "/api/runs/$run/series?channels=bogus"
bad 400 "t1 before t0" "/api/runs/$run/series?t0=2&t1=1"
bad 400 "non-finite t0" "/api/runs/$run/series?t0=inf"
bad 400 "max_points one" "/api/runs/$run/series?max_points=1"
bad 400 "max_points huge" "/api/runs/$run/series?max_points=99999999"
bad 400 "unknown format" "/api/runs/$run/series?format=xlsx"
bad 409 "cancel a finished run" -X POST "/api/runs/$run/cancel"
jq '.simulation.duration = 1' "$preset" >"$WORK/k1.json"
jq '.simulation.duration = 2' "$preset" >"$WORK/k2.json"
post_json '/api/runs' "$WORK/k1.json" -H 'Idempotency-Key: corpus-key' >/dev/null
bad 422 "Idempotency-Key with another body" -X POST -H 'Content-Type: application/json' -H 'Idempotency-Key: corpus-key' --data-binary @"$WORK/k2.json" /api/runs

# Every answer conforms to the OpenAPI document (Ajv; Prism's proxy would refuse these requests).
check_recorded_answers

echo "$cases bad requests"
check "at least 40 bad requests" test "$cases" -ge 40
total="$(curl -fsS "$BASE/api/health" | jq .runs.total)"
check "nothing bad was stored (only the 2 probe jobs: 4 runs)" test "$total" = 4
check "the server still answers /api/health" curl -fsS -o /dev/null "$BASE/api/health"
stop_server TERM
finish
