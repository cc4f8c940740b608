#!/usr/bin/env bash
# Memory and latency on a run at the default row limit (199.9 s recorded at 10 kHz: 1,999,001
# rows of 25 columns), against a real `nonholo serve` restarted on the database that holds it:
#   1. GET ?format=csv streams: the first byte comes at once, and two downloads at the same time
#      add no memory (the server's anonymous RSS, sampled from /proc while they run, stays within
#      a few MB of what it was before them).
#   2. 12 concurrent clients asking random windows and channel groups at max_points=2000: the
#      server's peak RSS (VmHWM, exact) stays under 300 MB.
# Memory is asserted; times are printed, and asserted only with bounds that a loaded 2-core
# machine cannot miss (first CSV byte < 2 s; every windowed answer < 10 s).
# BIG_RUN_REQUESTS (default 25) sets the requests per client.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
db="$WORK/big.db"
requests="${BIG_RUN_REQUESTS:-25}"

# status_kb FIELD: a field of the server's /proc status, in kB (VmRSS, VmHWM, RssAnon, ...).
status_kb() { awk -v f="$1:" '$1 == f { print $2 }' "/proc/$SERVER_PID/status"; }

# sample_until OUT FILE...: until every FILE exists, writes the server's largest RssAnon (kB)
# seen to OUT.
sample_until() {
  local out="$1" peak=0 now f missing=1
  shift
  while [ "$missing" = 1 ]; do
    missing=0
    for f in "$@"; do [ -e "$f" ] || missing=1; done
    now="$(status_kb RssAnon)"
    [ "${now:-0}" -gt "$peak" ] && peak="$now"
    sleep 0.02
  done
  echo "$peak" >"$out"
}

# percentile P FILE: the P-th percentile (nearest rank) of the numbers in FILE.
percentile() { sort -g "$2" | awk -v p="$1" '{ v[NR] = $1 } END { i = int((p * NR + 99) / 100); print v[i < 1 ? 1 : i] }'; }

# --- the big run ---------------------------------------------------------------------------
start_server "$db" --workers 1 --quiet
jq '.name = "big" | .controllers = [.controllers[1]] | .simulation.duration = 199.9 |
    .simulation.record_rate = 10000 | .simulation.metrics_rate = 10000' \
  "$TOP/data/presets/paper-cdc2022.json" >"$WORK/big.json"
job="$(post_json '/api/runs?wait=true' "$WORK/big.json")"
check "the big run succeeded" test "$(jq -r '.runs[0].status' <<<"$job")" = succeeded
run="$(jq '.run_ids[0]' <<<"$job")"
rows="$(curl -fsS "$BASE/api/runs/$run" | jq .series.rows)"
check "the big run has 1,999,001 rows" test "$rows" = 1999001
stop_server TERM
# A fresh process: what it holds afterwards comes from serving, not from simulating.
start_server "$db" --workers 1 --quiet
echo "server at rest: VmRSS $(status_kb VmRSS) kB, RssAnon $(status_kb RssAnon) kB"

# --- 1. streaming CSV ------------------------------------------------------------------------
csv="$BASE/api/runs/$run/series?format=csv"
rest_anon="$(status_kb RssAnon)"
clients=()
for i in 1 2; do
  (curl -sS --max-time 300 -o "$WORK/csv$i" -w '%{http_code} %{time_starttransfer} %{time_total}\n' \
    "$csv" >"$WORK/csv$i.timing" || true; touch "$WORK/csv$i.done") &
  clients+=("$!")
done
sample_until "$WORK/csv.peak" "$WORK/csv1.done" "$WORK/csv2.done"
wait "${clients[@]}"
read -r code1 first1 total1 <"$WORK/csv1.timing"
read -r code2 first2 total2 <"$WORK/csv2.timing"
csv_peak="$(cat "$WORK/csv.peak")"
echo "two CSV downloads at once: first byte ${first1} s and ${first2} s, total ${total1} s and" \
  "${total2} s, $(stat -c %s "$WORK/csv1") bytes each; server RssAnon ${rest_anon} kB at rest," \
  "at most ${csv_peak} kB during them; VmHWM $(status_kb VmHWM) kB"
check "both CSV downloads answered 200" test "$code1 $code2" = "200 200"
check "the CSV has a header and every row" test "$(wc -l <"$WORK/csv1")" = $((rows + 1))
check "both downloads are the same bytes" cmp -s "$WORK/csv1" "$WORK/csv2"
check "the CSV's last row is t = 199.9" test "$(tail -1 "$WORK/csv1" | cut -d, -f1)" = 199.9
check "streaming two CSVs adds less than 16 MB of anonymous memory" \
  test $((csv_peak - rest_anon)) -lt 16384
check "the first CSV byte comes within 2 s" \
  awk -v a="$first1" -v b="$first2" 'BEGIN { exit !(a < 2 && b < 2) }'
rm -f "$WORK/csv1" "$WORK/csv2"

# --- 2. 12 concurrent windowed clients --------------------------------------------------------
groups=(q q_d e_q u u_d e_u tau tau_d xi_norm constraint v_c)
RANDOM=8  # the same windows and groups on every run
for client in $(seq 1 12); do
  : >"$WORK/urls$client"
  for _ in $(seq 1 "$requests"); do
    t0=$((RANDOM % 1999))
    t1=$((t0 + 1 + RANDOM % (2000 - t0)))
    channels="${groups[RANDOM % ${#groups[@]}]},${groups[RANDOM % ${#groups[@]}]}"
    printf 'url = "%s/api/runs/%s/series?channels=%s&t0=%s&t1=%s&max_points=2000"\n' \
      "$BASE" "$run" "$channels" "$(awk -v t="$t0" 'BEGIN { print t / 10 }')" \
      "$(awk -v t="$t1" 'BEGIN { print t / 10 }')" >>"$WORK/urls$client"
    printf 'output = "/dev/null"\n' >>"$WORK/urls$client"
  done
done
clients=()
start="$(date +%s.%N)"
for client in $(seq 1 12); do
  curl -sS --max-time 120 -K "$WORK/urls$client" -w '%{http_code} %{time_total}\n' \
    >"$WORK/times$client" &
  clients+=("$!")
done
wait "${clients[@]}"
elapsed="$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }')"
cat "$WORK"/times* >"$WORK/times"
awk '{ print $2 }' "$WORK/times" >"$WORK/latency"
peak="$(status_kb VmHWM)"
echo "12 clients x $requests windowed requests (max_points=2000) in ${elapsed} s:" \
  "p50 $(percentile 50 "$WORK/latency") s, p95 $(percentile 95 "$WORK/latency") s," \
  "max $(percentile 100 "$WORK/latency") s; server VmHWM ${peak} kB, VmRSS $(status_kb VmRSS) kB"
check "every windowed request answered 200" \
  test "$(grep -c '^200 ' "$WORK/times")" = $((12 * requests))
check "the server's peak RSS stays under 300 MB" test "$peak" -lt 307200
check "every windowed answer within 10 s" \
  awk '$2 >= 10 { bad = 1 } END { exit bad }' "$WORK/times"
stop_server TERM
finish
