#!/usr/bin/env bash
# A user's study session with curl against a real `nonholo serve`: pick a preset and its fields,
# submit a mismatch grid, follow its progress, read its statistics (grid, |T| = Tbar boundary,
# paired win rates), page through the worst samples, download the CSV, plot a scatter,
# re-simulate a sample into a compare view, see a run go through while a long study runs,
# cancel that study, delete one.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server "$WORK/w.db" --workers 2 --quiet
sql() { sqlite3 -batch -noheader "$WORK/w.db" "$1"; }

# The study presets and the fields a study can vary.
presets="$(curl -fsS "$BASE/api/study-presets")"
check "eight study presets" test "$(jq '.presets | length' <<<"$presets")" = 8
check "the mismatch grid is one" jq -e '[.presets[].name] | index("mismatch-grid")' <<<"$presets" >/dev/null
curl -fsS "$BASE/api/study-presets/mismatch-grid" >"$WORK/grid.json"
check "a preset is a study document" jq -e '.parameters[0].relative_to == "/plant/R"' "$WORK/grid.json" >/dev/null
fields="$(curl -fsS "$BASE/api/scenario-fields?preset=paper-cdc2022")"
check "the fields name /nominal/R with its unit" \
  jq -e '.[] | select(.pointer == "/nominal/R") | .unit == "m" and .value == 0.15' <<<"$fields" >/dev/null

# The mismatch grid, 5 x 5 on a 0.5 s paper scenario.
jq '.name = "grid 5x5" | .parameters[].linspace[2] = 5 | .base = {"preset": "paper-cdc2022"}' \
  "$WORK/grid.json" >"$WORK/study.json"
jq -s '.[0] as $s | .[1] as $p | $s | .base = ($p | .simulation.duration = 0.5)' \
  "$WORK/study.json" "$TOP/data/presets/paper-cdc2022.json" >"$WORK/study5.json"
summary="$(post_json /api/studies "$WORK/study5.json")"
check "POST /api/studies answers 202" test "$(cat "$WORK/status")" = 202
id="$(jq .id <<<"$summary")"
location="$(tr -d '\r' <"$WORK/headers" | sed -n 's/^Location: //Ip')"
check "Location names the study" test "$location" = "/api/studies/$id"
check "the summary has 25 samples" jq -e '.samples == 25 and .design == "grid"' <<<"$summary" >/dev/null
last=0
monotonic=true
for _ in $(seq 1 3000); do
  state="$(curl -fsS "$BASE/api/studies/$id")"
  done_now="$(jq .samples_done <<<"$state")"
  [ "$done_now" -ge "$last" ] || monotonic=false
  last="$done_now"
  [ "$(jq -r .status <<<"$state")" = succeeded ] && break
  sleep 0.05
done
check "the study succeeded" jq -e '.status == "succeeded" and .samples_done == 25 and .progress == 1' <<<"$state" >/dev/null
check "its progress never went back" $monotonic
check "its list shows it" jq -e --argjson id "$id" '[.studies[].id] | index($id) != null' \
  <<<"$(curl -fsS "$BASE/api/studies?status=succeeded")" >/dev/null
st="$(jq .statistics <<<"$state")"
check "statistics of 25 samples per controller" jq -e '.samples == 25 and (.controllers | map(.n) == [25, 25])' <<<"$st" >/dev/null
check "a 5 x 5 grid of the Table I norms" jq -e '.grid.cells["e_q.table_norm"][0] | length == 5 and (.[0] | length == 5)' <<<"$st" >/dev/null
check "with the |T| = Tbar boundary" jq -e '.grid.tbar_boundary | length > 0' <<<"$st" >/dev/null
check "Assumption 2 held somewhere, not everywhere" \
  jq -e '.controllers[0].assumption2_fraction > 0 and .controllers[0].assumption2_fraction < 1' <<<"$st" >/dev/null
check "paired win rates with intervals" \
  jq -e '.paired[0].metrics["e_q.table_norm"] | .n == 25 and .lo <= .win_rate and .win_rate <= .hi' <<<"$st" >/dev/null
check "an ECDF per metric" jq -e '.controllers[1].metrics["tau.table_norm"].ecdf.x | length == 25' <<<"$st" >/dev/null
check "the page is well under 1 MB" test "$(curl -fsS "$BASE/api/studies/$id" | wc -c)" -lt 1000000

# The worst samples first, a page at a time.
cursor=""
: >"$WORK/worst"
for _ in $(seq 1 20); do
  page="$(curl -fsS "$BASE/api/studies/$id/samples?sort=-tau.table_norm&limit=7${cursor:+&cursor=$cursor}")"
  jq '.samples[].metrics["tau.table_norm"]' <<<"$page" >>"$WORK/worst"
  cursor="$(jq -r '.next_cursor // empty' <<<"$page")"
  [ -z "$cursor" ] && break
done
check "the pages hold every row" test "$(wc -l <"$WORK/worst")" = 50
check "worst first" cmp -s "$WORK/worst" <(sort -gr "$WORK/worst")
only="$(curl -fsS "$BASE/api/studies/$id/samples?controller=0&status=succeeded&limit=500")"
check "filtered by controller and status" \
  jq -e '(.samples | length == 25) and all(.samples[]; .controller == 0 and .status == "succeeded")' <<<"$only" >/dev/null

# CSV: a header, one line per sample and controller.
curl -fsS -D "$WORK/csv.headers" -o "$WORK/rows.csv" "$BASE/api/studies/$id/samples?format=csv"
check "CSV is text/csv" grep -qi '^Content-Type: text/csv' "$WORK/csv.headers"
check "CSV has a header and 50 rows" test "$(wc -l <"$WORK/rows.csv")" = 51
check "CSV header" grep -q '^sample,controller,label,status,reason,t_reached,/nominal/R,/nominal/L,e_q.table_norm,' "$WORK/rows.csv"
check "CSV columns: 2 parameters, 22 metrics" test "$(head -1 "$WORK/rows.csv" | tr ',' '\n' | wc -l)" = 34

# Scatter of a metric against a parameter.
scatter="$(curl -fsS "$BASE/api/studies/$id/scatter?x=/nominal/R&y=e_q.table_norm")"
check "scatter per controller" jq -e '.controllers | length == 2 and (.[0].x | length == 25)' <<<"$scatter" >/dev/null

# Re-simulate the worst sample: a job whose compare view has the full series.
worst="$(curl -fsS "$BASE/api/studies/$id/samples?sort=-e_q.table_norm&limit=1" | jq '.samples[0]')"
k="$(jq .sample <<<"$worst")"
job="$(curl -fsS -X POST -w '\n%{http_code}' "$BASE/api/studies/$id/samples/$k/runs")"
check "re-simulate answers 202" test "$(tail -1 <<<"$job")" = 202
job="$(head -n -1 <<<"$job")"
runs="$(jq -r '.run_ids | join(",")' <<<"$job")"
check "a job of two runs" test "$(jq '.run_ids | length' <<<"$job")" = 2
for _ in $(seq 1 600); do
  [ "$(curl -fsS "$BASE/api/jobs/$(jq .id <<<"$job")" | jq -r .status)" = finished ] && break
  sleep 0.05
done
compare="$(curl -fsS "$BASE/api/compare?runs=$runs")"
check "its compare view" jq -e '.runs | length == 2 and all(.[]; .status == "succeeded")' <<<"$compare" >/dev/null
run="$(jq -r '.runs[] | select(.controller_index == '"$(jq .controller <<<"$worst")"') | .id' <<<"$compare")"
check "the run has its full series" test "$(curl -fsS "$BASE/api/runs/$run" | jq .series.rows)" = 501
check "the run's norm is the sample's" test "$(curl -fsS "$BASE/api/runs/$run" | jq .metrics.e_q.table_norm)" = \
  "$(jq '.metrics["e_q.table_norm"]' <<<"$worst")"

# A run submitted during a long study goes through; then the study is cancelled.
jq '.name = "long" | .parameters[].linspace[2] = 40' "$WORK/study.json" >"$WORK/long.json"
long="$(post_json /api/studies "$WORK/long.json" | jq .id)"
for _ in $(seq 1 600); do
  [ "$(sql "SELECT samples_done FROM studies WHERE id = $long")" -ge 1 ] && break
  sleep 0.05
done
jq '.simulation.duration = 0.2' "$TOP/data/presets/paper-cdc2022.json" >"$WORK/short.json"
post_json '/api/runs?wait=true' "$WORK/short.json" >"$WORK/short.out"
check "the run went through during the study" test "$(cat "$WORK/status")" = 200
check "while the study still runs" test "$(curl -fsS "$BASE/api/studies/$long" | jq -r .status)" = running
cancel="$(curl -fsS -X POST "$BASE/api/studies/$long/cancel")"
check "cancel stops it" jq -e '.status == "cancelled" and .samples_done < 1600' <<<"$cancel" >/dev/null
stopped="$(jq .samples_done <<<"$cancel")"
sleep 1
check "nothing is stored after cancel" test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $long")" = "$((stopped * 2))"

# Delete: the study and its rows go; the re-simulated runs stay.
check "DELETE answers 204" test "$(curl -sS -o /dev/null -w '%{http_code}' -X DELETE "$BASE/api/studies/$id")" = 204
check "then 404" test "$(curl -sS -o /dev/null -w '%{http_code}' "$BASE/api/studies/$id")" = 404
check "its rows are gone" test "$(sql "SELECT COUNT(*) FROM study_samples WHERE study_id = $id")" = 0
check "the re-simulated runs stay" test "$(curl -sS -o /dev/null -w '%{http_code}' "$BASE/api/runs/$run")" = 200
stop_server TERM
finish
