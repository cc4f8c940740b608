#!/usr/bin/env bash
# A user's session with curl against a real `nonholo serve`: submit the paper preset and wait,
# check the stored Table I norms against `nonholo simulate --json`, poll a running job,
# compare, download CSV, delete; and lint GET /api/openapi.json with @redocly/cli. Every request
# goes through Stoplight Prism's proxy, which checks each request and answer against the OpenAPI
# document the server serves: zero violations.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/w.db"
preset="$TOP/data/presets/paper-cdc2022.json"
server="$BASE"
curl -fsS "$BASE/api/openapi.json" >"$WORK/served-openapi.json"
if [ -x "$TOP/tests/api/node_modules/.bin/prism" ]; then
  start_prism "$WORK/served-openapi.json"
  echo "requests go through Prism at $BASE to $server"
else
  check "@stoplight/prism-cli is installed (server/install_deps.sh)" false
fi

# Submit the paper preset and wait for both runs.
job="$(post_json '/api/runs?wait=true' "$preset")"
check "POST ?wait=true answers 200" test "$(cat "$WORK/status")" = 200
check "one run per controller" test "$(jq '.run_ids | length' <<<"$job")" = 2
check "every run succeeded" test "$(jq '[.runs[].status] | unique' -c <<<"$job")" = '["succeeded"]'
single="$(jq '.run_ids[0]' <<<"$job")"
double="$(jq '.run_ids[1]' <<<"$job")"
check "compare link" test "$(jq -r .compare <<<"$job")" = "/compare?runs=$single,$double"

# The stored single-stage Table I norms equal what `nonholo simulate --json` prints.
"$NONHOLO" simulate "$preset" --json >"$WORK/simulate.json"
stored="$(curl -fsS "$BASE/api/runs/$single" | jq -c '.metrics.table1')"
printed="$(jq -c '.runs[] | select(.controller == "single_stage") | .metrics.table1' "$WORK/simulate.json")"
echo "Table I single-stage: stored $stored, simulate --json $printed"
check "stored Table I norms equal simulate --json" test "$stored" = "$printed"
check "Table I position norm near the paper's 209.17" \
  jq -e '.e_q > 200 and .e_q < 220' <<<"$stored" >/dev/null

# Poll a running job until it ends: progress only grows. 100 s with metrics at 100 kHz, so that
# the job runs for a good part of a second whatever the engine's speed, and the poll sees it
# running.
jq '.name = "long-poll" | .simulation.duration = 100 | .simulation.metrics_rate = 100000' \
  "$preset" >"$WORK/long.json"
accepted="$(post_json '/api/runs' "$WORK/long.json")"
check "POST answers 202" test "$(cat "$WORK/status")" = 202
job_id="$(jq .id <<<"$accepted")"
location="$(tr -d '\r' <"$WORK/headers" | sed -n 's/^Location: //Ip')"
check "Location names the job" test "$location" = "/api/jobs/$job_id"
last=0
monotonic=true
seen_running=false
for _ in $(seq 1 600); do
  state="$(curl -fsS "$BASE/api/jobs/$job_id")"
  status="$(jq -r .status <<<"$state")"
  progress="$(jq '.runs[0].progress' <<<"$state")"
  [ "$(jq -r '.runs[0].status' <<<"$state")" = running ] && seen_running=true
  if ! jq -e --argjson a "$last" --argjson b "$progress" -n '$b >= $a' >/dev/null; then monotonic=false; fi
  last="$progress"
  [ "$status" = finished ] && break
  sleep 0.05
done
check "the polled job finished" test "$status" = finished
check "the poll saw it running" $seen_running
check "progress never went back" $monotonic
long_run="$(jq '.run_ids[0]' <<<"$accepted")"

# Compare: metrics side by side and the parameters that differ.
compare="$(curl -fsS "$BASE/api/compare?runs=$single,$long_run")"
check "compare lists both runs" test "$(jq '.runs | length' <<<"$compare")" = 2
check "compare shows the differing duration" \
  jq -e '[.parameters[] | select(.pointer == "/simulation/duration")][0].values == [4, 100]' <<<"$compare" >/dev/null
check "compare hides equal parameters" jq -e '[.parameters[] | select(.differs | not)] | length == 0' <<<"$compare" >/dev/null

# CSV at full resolution: a header and one row per recorded sample.
curl -fsS "$BASE/api/runs/$single/series?format=csv" >"$WORK/run.csv"
rows="$(curl -fsS "$BASE/api/runs/$single" | jq .series.rows)"
check "CSV has a header and $rows rows" test "$(wc -l <"$WORK/run.csv")" = "$((rows + 1))"
check "CSV header starts with t" grep -q '^t,q.x,q.y,q.phi' <(head -1 "$WORK/run.csv")

# Decimated JSON series for a chart.
series="$(curl -fsS "$BASE/api/runs/$long_run/series?channels=e_q,tau&max_points=2000")"
check "decimated series fits max_points" jq -e '.rows <= 2000 and .decimated and (.data | length) == 6' <<<"$series" >/dev/null

# Delete: the run and its data are gone.
check "DELETE answers 204" test "$(curl -sS -o /dev/null -w '%{http_code}' -X DELETE "$BASE/api/runs/$double")" = 204
check "deleted run is 404" test "$(curl -sS -o /dev/null -w '%{http_code}' "$BASE/api/runs/$double")" = 404

# The OpenAPI document is valid.
curl -fsS "$BASE/api/openapi.json" >"$WORK/openapi.json"
redocly="$TOP/tests/api/node_modules/.bin/redocly"
if [ -x "$redocly" ]; then
  lint_ok=true
  "$redocly" lint --format=stylish "$WORK/openapi.json" >"$WORK/lint.txt" 2>&1 || lint_ok=false
  $lint_ok || cat "$WORK/lint.txt" >&2
  check "openapi.json passes redocly lint" $lint_ok
  check "redocly lint has no warning either" \
    bash -c "! grep -E '^ +[0-9]+:[0-9]+ +warning' '$WORK/lint.txt'"
else
  check "@redocly/cli is installed (server/install_deps.sh)" false
fi

if [ -n "$PRISM_PID" ]; then
  violations="$(prism_violations)"
  [ -z "$violations" ] || echo "$violations" >&2
  echo "Prism checked $(grep -c 'Request received' "$WORK/prism.log") requests and their answers"
  check "no request or answer broke the OpenAPI document (Prism)" test -z "$violations"
fi
stop_server TERM
finish
