#!/usr/bin/env bash
# The OpenAPI document against a real `nonholo serve`: it names the address it is served from;
# its Scenario schema agrees with the server's codec and validation on every preset, resolved
# document and generated case (scenario_schema.mjs, Ajv); the answer check finds answers that
# break a document; and the client types openapi-typescript generates from it compile with tsc
# and are exact (client_types.ts).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# At the engine's own limits, so that the schema is compared with the codec rather than with
# this server's configured limits (reported with the same pointers).
start_server "$WORK/o.db" --max-duration 3600 --max-samples 1e9 --max-metric-samples 1e8 \
  --max-rhs-evals 1e18 --max-wall-time 1e7
modules="$TOP/tests/api/node_modules"
curl -fsS "$BASE/api/openapi.json" >"$WORK/openapi.json"
check "servers names the address served" test "$(jq -r '.servers[0].url' "$WORK/openapi.json")" = "$BASE"

if [ ! -d "$modules/ajv" ] || [ ! -x "$modules/.bin/openapi-typescript" ]; then
  check "the npm packages of tests/api are installed (server/install_deps.sh)" false
  finish
fi

check "the Scenario schema agrees with the server's codec" \
  node "$TOP/tests/api/scenario_schema.mjs" "$WORK/openapi.json" "$NONHOLO" "$BASE" "$TOP/data/presets"

# The answer check passes a conforming answer and fails it against documents it breaks.
status="$(recorded_curl -X POST -H 'Content-Type: text/plain' -d x "$BASE/api/runs")"
check "text/plain POST answers 415" test "$status" = 415
check "the 415 answer conforms" node "$TOP/tests/api/check_answers.mjs" "$WORK/openapi.json" "$WORK/answers.jsonl"
jq 'del(.paths."/api/runs".post.responses."415")' "$WORK/openapi.json" >"$WORK/no415.json"
jq '.components.schemas.Problem | (.properties.instance = {"type": "string"}) | .required += ["instance"]' \
  "$WORK/openapi.json" >"$WORK/problem.json"
jq --slurpfile p "$WORK/problem.json" '.components.schemas.Problem = $p[0]' "$WORK/openapi.json" \
  >"$WORK/instance.json"
for broken in no415 instance; do
  node "$TOP/tests/api/check_answers.mjs" "$WORK/$broken.json" "$WORK/answers.jsonl" >"$WORK/$broken.out" || true
  check "the answer check finds the violation of the $broken document" grep -q '^violation: ' "$WORK/$broken.out"
done

# Generated client types: non-trivial and usable from a strict TypeScript client.
mkdir -p "$WORK/client"
# Fields with a default stay optional: the server fills them in.
"$modules/.bin/openapi-typescript" "$WORK/openapi.json" --default-non-nullable false \
  -o "$WORK/client/openapi.ts" >"$WORK/generate.log" 2>&1 ||
  cat "$WORK/generate.log" >&2
check "openapi-typescript generates the types" test -s "$WORK/client/openapi.ts"
check "the generated Scenario type lists the controllers' gains" \
  grep -q 'eps0?: number' "$WORK/client/openapi.ts"
cp "$TOP/tests/api/client_types.ts" "$WORK/client/"
compiled=true
"$modules/.bin/tsc" --strict --noEmit --target es2022 --module es2022 --moduleResolution bundler \
  "$WORK/client/client_types.ts" >"$WORK/tsc.log" 2>&1 || compiled=false
$compiled || cat "$WORK/tsc.log" >&2
check "a strict TypeScript client compiles against the generated types" $compiled
echo "generated client types: $(wc -l <"$WORK/client/openapi.ts") lines"

check "nothing was stored" test "$(curl -fsS "$BASE/api/health" | jq .runs.total)" = 0
stop_server TERM
finish
