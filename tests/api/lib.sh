# Helpers for the curl API tests (sourced, not run): start and stop a real `nonholo serve` on a
# free loopback port with a temporary database, and count checks.
#   NONHOLO   the nonholo executable (first argument of each test script)
#   WORK      a temporary directory removed on exit
set -euo pipefail
NONHOLO="$(realpath "${1:?usage: $0 path/to/nonholo}")"
TOP="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/nonholo-api.XXXXXX")"
SERVER_PID=""
PRISM_PID=""
BASE=""
PASSED=0
FAILED=0

cleanup() {
  if [ -n "$PRISM_PID" ] && kill -0 "$PRISM_PID" 2>/dev/null; then kill "$PRISM_PID"; fi
  if [ -n "$SERVER_PID" ] && kill -0 "$SERVER_PID" 2>/dev/null; then kill -9 "$SERVER_PID"; fi
  rm -rf "$WORK"
}
trap cleanup EXIT
# A command outside `check` that fails ends the script (set -e): say which one.
trap 'echo "FAILED: ${BASH_SOURCE[0]##*/} line $LINENO: $BASH_COMMAND (exit $?)" >&2' ERR

# start_server DB [serve options...]: starts the server, sets SERVER_PID and BASE (its URL).
start_server() {
  local db="$1"
  shift
  : >"$WORK/serve.out"
  "$NONHOLO" serve --port 0 --db "$db" --web "$TOP/web" --presets "$TOP/data/presets" \
    --study-presets "$TOP/data/studies" --plants "$TOP/data/plants" "$@" \
    >"$WORK/serve.out" 2>>"$WORK/serve.err" &
  SERVER_PID=$!
  for _ in $(seq 1 200); do
    BASE="$(sed -n 's|.*serving \(http://[^ ]*\)/ .*|\1|p' "$WORK/serve.out")"
    if [ -n "$BASE" ] && curl -fsS "$BASE/api/health" >/dev/null 2>&1; then return 0; fi
    kill -0 "$SERVER_PID" 2>/dev/null || break
    sleep 0.05
  done
  echo "server did not start:" >&2
  cat "$WORK/serve.out" "$WORK/serve.err" >&2
  exit 1
}

# start_prism OPENAPI: puts Stoplight Prism's validating proxy in front of the server (--errors:
# a request or answer that breaks the document OPENAPI becomes a 500 answer and an error line in
# $WORK/prism.log). BASE becomes the proxy's URL. Needs the npm packages of tests/api.
start_prism() {
  local port
  port="$(node -e 'const s = require("net").createServer().listen(0, "127.0.0.1", () => {
    console.log(s.address().port); s.close(); })')"
  "$TOP/tests/api/node_modules/.bin/prism" proxy "$1" "$BASE" --errors --host 127.0.0.1 \
    --port "$port" >"$WORK/prism.log" 2>&1 &
  PRISM_PID=$!
  for _ in $(seq 1 1200); do
    if grep -q 'Prism is listening' "$WORK/prism.log"; then
      BASE="http://127.0.0.1:$port"
      return 0
    fi
    kill -0 "$PRISM_PID" 2>/dev/null || break
    sleep 0.05
  done
  echo "prism did not start:" >&2
  cat "$WORK/prism.log" >&2
  exit 1
}

# prism_violations: prints the requests and answers Prism found breaking the document.
prism_violations() {
  grep -E '✖|⚠|[Vv]iolation' "$WORK/prism.log" || true
}

# stop_server [SIGNAL]: stops the server (default SIGTERM) and waits for it.
stop_server() {
  kill "-${1:-TERM}" "$SERVER_PID"
  wait "$SERVER_PID" 2>/dev/null || true
  SERVER_PID=""
}

# check NAME COMMAND...: runs the command, counts it as passed or failed.
check() {
  local name="$1"
  shift
  if "$@"; then
    PASSED=$((PASSED + 1))
  else
    FAILED=$((FAILED + 1))
    echo "FAILED: $name" >&2
  fi
}

# finish: prints the closing line and exits non-zero on any failure.
finish() {
  echo "$PASSED passed, $FAILED failed"
  [ "$FAILED" -eq 0 ]
}

# record_answer WRITE-OUT HEADERS BODY: appends one exchange (curl's -w '%{json}' output, its -D
# headers and its body, as files) to $WORK/answers.jsonl as {method, url, status, headers,
# body}, for check_recorded_answers.
record_answer() {
  jq -c -n --slurpfile w "$1" --rawfile headers "$2" --rawfile body "$3" \
    '{method: $w[0].method, url: $w[0].url_effective, status: $w[0].http_code, $headers, $body}' \
    >>"$WORK/answers.jsonl"
}

# recorded_curl [curl options...] URL: runs curl with the body to $WORK/body and the headers to
# $WORK/headers, records the exchange and prints the status.
recorded_curl() {
  curl -sS -o "$WORK/body" -D "$WORK/headers" -w '%{json}' "$@" >"$WORK/write" || true
  record_answer "$WORK/write" "$WORK/headers" "$WORK/body"
  jq -r .http_code "$WORK/write"
}

# get_json PATH: GETs PATH (recorded) and prints the body; fails like curl -f on a status >= 400.
get_json() {
  local status
  status="$(recorded_curl "$BASE$1")"
  cat "$WORK/body"
  [ "$status" -ge 200 ] && [ "$status" -lt 400 ]
}

# post_json PATH FILE [curl options...]: POSTs a JSON file (recorded) and prints the body; the
# status goes to $WORK/status, the headers are in $WORK/headers.
post_json() {
  local path="$1" file="$2"
  shift 2
  recorded_curl -X POST -H 'Content-Type: application/json' --data-binary "@$file" "$@" \
    "$BASE$path" >"$WORK/status"
  cat "$WORK/body"
}

# check_recorded_answers: every recorded exchange conforms to the OpenAPI document the server
# serves: status documented for its operation, media type, body and headers (Ajv, through
# check_answers.mjs; for requests that Prism's proxy would refuse, or answers across restarts).
check_recorded_answers() {
  curl -fsS "$BASE/api/openapi.json" >"$WORK/openapi.json"
  if [ -d "$TOP/tests/api/node_modules/ajv" ]; then
    check "every answer conforms to the OpenAPI document" \
      node "$TOP/tests/api/check_answers.mjs" "$WORK/openapi.json" "$WORK/answers.jsonl"
  else
    check "ajv is installed (server/install_deps.sh)" false
  fi
}

# study_rows DB [STUDY_ID]: the sample rows of a study (the only one when no id is given), one
# line per sample and controller in (sample, controller) order, every column but the study id
# and the wall time, numbers with 17 significant digits: equal lines mean equal rows.
study_rows() {
  local db="$1" where=""
  [ -n "${2:-}" ] && where="WHERE study_id = $2"
  local columns
  columns="$(sqlite3 -batch -noheader "$db" "SELECT group_concat(CASE WHEN type = 'REAL' THEN
    'printf(''%!.17g'', ' || name || ')' ELSE 'quote(' || name || ')' END, ' || '','' || ')
    FROM pragma_table_info('study_samples') WHERE name NOT IN ('study_id', 'wall_time')")"
  sqlite3 -batch -noheader "$db" "SELECT $columns FROM study_samples $where ORDER BY sample, controller"
}

# wait_done ID: polls until study ID has ended (at most 5 minutes); prints its status.
wait_done() {
  local status=""
  for _ in $(seq 1 3000); do
    status="$(curl -fsS "$BASE/api/studies/$1" | jq -r .status)"
    case "$status" in queued | running) sleep 0.1 ;; *) break ;; esac
  done
  echo "$status"
}

# wait_rows DB ID N: polls until study ID of database DB has at least N samples stored.
wait_rows() {
  for _ in $(seq 1 3000); do
    [ "$(sqlite3 -batch -noheader "$1" "SELECT samples_done FROM studies WHERE id = $2")" -ge "$3" ] && return 0
    sleep 0.02
  done
  return 1
}
