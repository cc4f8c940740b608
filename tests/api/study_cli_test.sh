#!/usr/bin/env bash
# `nonholo study` and `nonholo import`: the summary and CSV of a study; N shards that together
# hold exactly the rows of the unsharded study; Ctrl-C and a resume that ends with the rows of an
# uninterrupted run; import into a server's database that changes nothing when repeated and
# refuses another document; the server then serves the imported study.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cd "$WORK"
presets=(--presets "$TOP/data/presets")

# A Monte Carlo of 30 plants (mass and inertia +-30 %) on a 0.3 s paper scenario.
jq '.simulation.duration = 0.3' "$TOP/data/presets/paper-cdc2022.json" >base.json
jq -n --slurpfile base base.json '{name: "cli-mc", base: $base[0],
  design: {type: "monte_carlo", samples: 30, seed: 11},
  parameters: [
    {pointer: "/plant/m", relative_to: "/plant/m", distribution: {type: "uniform", min: 0.7, max: 1.3}},
    {pointer: "/plant/Ic", relative_to: "/plant/Ic", distribution: {type: "uniform", min: 0.7, max: 1.3}}]}' \
  >mc.json

code=0
"$NONHOLO" study mc.json --out whole.db --csv whole.csv --threads 2 >summary.txt 2>err.txt || code=$?
check "study exits 0" test "$code" = 0
cat summary.txt
check "the summary has a row per controller" grep -q 'Fierro-Lewis double-stage' summary.txt
check "the summary has the failure rates" grep -q 'failed \[95 % CI\]' summary.txt
check "the summary has the paired win rates" grep -q 'beats Fierro-Lewis double-stage' summary.txt
check "the summary has the Table I norms" grep -q 'tau.table_norm' summary.txt
check "stderr says how many samples ran" grep -q '30 samples run in' err.txt
check "the CSV has a header and 60 rows" test "$(wc -l <whole.csv)" = 61
check "the CSV header names the parameters" grep -q '^sample,controller,label,status,reason,t_reached,/plant/m,/plant/Ic,e_q.table_norm' whole.csv
check "the database holds 60 rows" test "$(sqlite3 whole.db 'SELECT COUNT(*) FROM study_samples')" = 60
check "the summary fits 80 columns" test "$(awk '{ if (length($0) > m) m = length($0) } END { print m }' summary.txt)" -le 80
check "the summary shows the settling time" grep -q 'e_q.settling_time' summary.txt
# A study whose base is a preset, run from another directory without --presets: found beside
# the executable's folder; an unknown preset says where it was looked for.
mkdir -p elsewhere/studies
jq -n '{name: "preset-base", base: {preset: "paper-cdc2022"},
  parameters: [{pointer: "/simulation/duration", values: [0.1, 0.2]}]}' >elsewhere/studies/tiny.json
code=0
(cd elsewhere && "$NONHOLO" study studies/tiny.json >tiny.out 2>tiny.err) || code=$?
check "a preset base runs from another directory without --presets" test "$code" = 0
jq '.base.preset = "no-such-preset"' elsewhere/studies/tiny.json >elsewhere/studies/bad.json
code=0
(cd elsewhere && "$NONHOLO" study studies/bad.json >bad.out 2>bad.err) || code=$?
check "an unknown preset fails (exit 2)" test "$code" = 2
check "an unknown preset says where it looked" \
  grep -q "^nonholo study: /base/preset: no scenario preset named 'no-such-preset'; looked in data/presets, .*studies/../presets\|^nonholo study: /base/preset: no scenario preset named 'no-such-preset'; looked in data/presets, .*elsewhere/presets" elsewhere/bad.err
# A described-plant scenario and a study over one of its parameters, run from another directory:
# the plant model is found in data/plants beside the executable's folder, and beside the file's
# folder when it has one; an unknown model says where it was looked for.
mkdir -p elsewhere/presets elsewhere/plants
jq '.simulation.duration = 0.05' "$TOP/data/presets/tractor-trailer.json" >elsewhere/presets/trailer.json
code=0
(cd elsewhere && "$NONHOLO" simulate presets/trailer.json >trailer.out 2>trailer.err) || code=$?
check "a described plant's scenario runs from another directory" test "$code" = 0
check "and prints its Table I" grep -q 'Fierro-Lewis double-stage' elsewhere/trailer.out
jq -n --slurpfile base elsewhere/presets/trailer.json '{name: "trailer-mass", base: $base[0],
  parameters: [{pointer: "/plant/parameters/m1", values: [0.5, 1.0]}]}' >elsewhere/studies/trailer.json
code=0
(cd elsewhere && "$NONHOLO" study studies/trailer.json --threads 1 >trailer-study.out 2>&1) || code=$?
check "a study over a described plant's parameter runs from another directory" test "$code" = 0
jq '.name = "my-trailer"' "$TOP/data/plants/tractor-trailer.json" >elsewhere/plants/my-trailer.json
jq '.plant.model = "my-trailer"' elsewhere/presets/trailer.json >elsewhere/presets/mine.json
code=0
(cd elsewhere && "$NONHOLO" simulate presets/mine.json >mine.out 2>mine.err) || code=$?
check "a plant beside the scenario's folder is found" test "$code" = 0
jq '.plant.model = "no-such-plant"' elsewhere/presets/trailer.json >elsewhere/presets/bad.json
code=0
(cd elsewhere && "$NONHOLO" simulate presets/bad.json >bad-plant.out 2>bad-plant.err) || code=$?
check "an unknown plant model fails (exit 2)" test "$code" = 2
check "an unknown plant model says where it looked" \
  grep -q "^/plant/model: unknown plant model 'no-such-plant'; looked in data/plants, .*elsewhere/presets/plants, .*elsewhere/plants, .*/data/plants; available: mobile-manipulator, my-trailer, tractor-trailer, wmr" elsewhere/bad-plant.err
# Usage errors print the error and where the help is, as git does, not the whole help.
code=0
"$NONHOLO" study mc.json --bogus >usage.out 2>usage.err || code=$?
check "a usage error exits 2" test "$code" = 2
check "a usage error names the option" grep -q "unknown option '--bogus'" usage.err
check "a usage error points to --help" grep -qx "see 'nonholo study --help'" usage.err
check "a usage error does not print the help" bash -c "! grep -q '^usage:' usage.err"
code=0
"$NONHOLO" frobnicate 2>usage.err || code=$?
check "an unknown command points to nonholo --help" grep -qx "see 'nonholo --help'" usage.err
study_rows whole.db >whole.rows

# Running it again resumes a finished study: nothing runs, the rows stay.
"$NONHOLO" study mc.json --out whole.db >/dev/null 2>again.txt
check "a finished study runs nothing again" grep -q '^0 samples run' again.txt
check "and its rows are unchanged" cmp -s whole.rows <(study_rows whole.db)

# Three shards hold exactly the rows of the whole study.
for k in 0 1 2; do
  "$NONHOLO" study mc.json --shard "$k/3" --out "shard$k.db" --threads 1 >/dev/null
  check "shard $k/3 holds its samples" \
    test "$(sqlite3 "shard$k.db" "SELECT COUNT(*) FROM study_samples WHERE sample % 3 != $k")" = 0
done
for k in 0 1 2; do study_rows "shard$k.db"; done | sort >shards.rows
check "the shards' rows are the whole study's rows" cmp -s shards.rows <(sort whole.rows)
check "each shard has a third of the rows" test "$(sqlite3 shard1.db 'SELECT COUNT(*) FROM study_samples')" = 20

# Ctrl-C, then the same command resumes; the rows equal those of the uninterrupted run.
jq '.name = "cli-long" | .design.samples = 400 | .base.simulation.duration = 1' mc.json >long.json
"$NONHOLO" study long.json --out long.db --threads 2 >/dev/null 2>long.err &
pid=$!
for _ in $(seq 1 600); do
  n="$(sqlite3 long.db 'SELECT COUNT(*) FROM study_samples' 2>/dev/null || echo 0)"
  [ "${n:-0}" -ge 20 ] && break
  sleep 0.05
done
kill -INT "$pid"
code=0
wait "$pid" || code=$?
check "Ctrl-C stops the study (exit 1)" test "$code" = 1
check "Ctrl-C says how to resume" grep -q 'run the same command again to resume' long.err
check "Ctrl-C says interrupted, not queued" grep -q 'interrupted (Ctrl-C) with [0-9]* of [0-9]* samples stored' long.err
check "Ctrl-C does not say queued" bash -c "! grep -q 'is queued' long.err"
stopped="$(sqlite3 long.db 'SELECT samples_done FROM studies')"
check "some samples were stored before Ctrl-C ($stopped)" test "$stopped" -ge 10
check "not all of them" test "$stopped" -lt 400
check "whole samples only" test "$(sqlite3 long.db 'SELECT COUNT(*) FROM study_samples')" = "$((stopped * 2))"
check "the stopped study is queued" test "$(sqlite3 long.db 'SELECT state FROM studies')" = queued
"$NONHOLO" study long.json --out long.db --threads 2 >/dev/null 2>long2.err
check "the resume runs only the missing samples" grep -q "^$((400 - stopped)) samples run" long2.err
"$NONHOLO" study long.json --out long-whole.db --threads 2 >/dev/null
check "resumed rows equal the uninterrupted run's" cmp -s <(study_rows long.db) <(study_rows long-whole.db)

# Refused: another study into a study's database, and bad shards.
code=0
"$NONHOLO" study long.json --out whole.db >/dev/null 2>refused.txt || code=$?
check "another study into a study database is refused" test "$code" = 2
check "with a reason" grep -q 'holds another study' refused.txt
for shard in 3/3 -1/2 1/0 x/2 2; do
  code=0
  "$NONHOLO" study mc.json --shard "$shard" >/dev/null 2>&1 || code=$?
  check "--shard $shard is refused" test "$code" = 2
done
echo '{"base": {"preset": "paper-cdc2022"}, "parameters": [{"pointer": "/plant", "values": [1]}]}' >bad.json
code=0
"$NONHOLO" study bad.json "${presets[@]}" >/dev/null 2>bad.txt || code=$?
check "an invalid study is refused with its pointer" test "$code" = 2
check "the pointer is printed" grep -q '^nonholo study: /parameters/0/pointer: ' bad.txt

# Import the shards into a database; again, nothing changes; another document is refused.
"$NONHOLO" import shard0.db shard1.db shard2.db --db server.db >import.txt
cat import.txt
check "import creates the study" grep -q 'created study 1' import.txt
check "the imported study is complete" grep -q '30 of 30 samples, succeeded' import.txt
check "the imported rows are the whole study's" cmp -s whole.rows <(study_rows server.db 1)
sqlite3 server.db .dump >dump1.sql
"$NONHOLO" import shard0.db shard1.db shard2.db --db server.db >import2.txt
check "importing again adds no row" test "$(grep -c ': 0 new rows' import2.txt)" = 3
sqlite3 server.db .dump >dump2.sql
check "importing again changes nothing" cmp -s dump1.sql dump2.sql
code=0
"$NONHOLO" import shard0.db long.db --db server.db >/dev/null 2>other.txt || code=$?
check "shards of two documents are refused" test "$code" = 2
check "naming the other document" grep -q 'holds another study than shard0.db' other.txt
code=0
"$NONHOLO" import long.db --db server.db --study 1 >/dev/null 2>other.txt || code=$?
check "a document into another study is refused" test "$code" = 2
sqlite3 server.db .dump >dump3.sql
check "a refused import changes nothing" cmp -s dump1.sql dump3.sql

# A partial import is incomplete until the last shard comes.
"$NONHOLO" import shard0.db --db partial.db >/dev/null
check "one shard of three is incomplete" \
  test "$(sqlite3 partial.db 'SELECT state || " " || samples_done FROM studies')" = "incomplete 10"
"$NONHOLO" import shard2.db shard1.db --db partial.db >/dev/null
check "the last shards complete it" \
  test "$(sqlite3 partial.db 'SELECT state || " " || samples_done FROM studies')" = "succeeded 30"

# The server serves the imported study with its statistics.
start_server "$WORK/server.db" --quiet
study="$(curl -fsS "$BASE/api/studies/1")"
check "the server shows the imported study" jq -e '.status == "succeeded" and .samples_done == 30' <<<"$study" >/dev/null
check "with its statistics" jq -e '.statistics.controllers[0].n == 30' <<<"$study" >/dev/null
stop_server TERM
finish
