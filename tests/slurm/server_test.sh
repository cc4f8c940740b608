#!/usr/bin/env bash
# slurm.server: `nonholo serve --executor slurm` on a real single-node Slurm cluster. A posted
# study runs as an array job and completes with exactly the rows of the same study run locally,
# each shard shown completed; a shard whose task is cancelled mid-way leaves the study
# incomplete naming that shard (the rows it stored counted), and POST /resume resubmits only it
# and completes the study with exactly the local rows; deleting the study removes its directory
# of scripts and shard databases.
source "$(dirname "$0")/lib.sh"
start_test_cluster
cd "$WORK"

"$NONHOLO" serve --port 0 --db "$WORK/server.db" --web "$TOP/web" --presets "$TOP/data/presets" \
  --study-presets "$TOP/data/studies" --quiet --executor slurm --slurm-dir "$WORK/slurm" \
  --slurm-shards 4 >serve.out 2>serve.err &
SERVER_PID=$!
trap 'kill "$SERVER_PID" 2>/dev/null; wait "$SERVER_PID" 2>/dev/null; slurm_test_cleanup' EXIT
BASE=""
for _ in $(seq 200); do
  BASE="$(sed -n 's|.*serving \(http://[^ ]*\)/ .*|\1|p' serve.out)"
  [ -n "$BASE" ] && curl -fsS "$BASE/api/health" >/dev/null 2>&1 && break
  sleep 0.05
done
[ -n "$BASE" ] || fail "the server did not start: $(cat serve.out serve.err)"

# wait_study ID STATE: polls the study until it is STATE (120 s at most).
wait_study() {
  for _ in $(seq 600); do
    status=$(curl -fsS "$BASE/api/studies/$1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')
    [ "$status" = "$2" ] && return 0
    case "$status" in succeeded | failed | cancelled | incomplete | interrupted)
      fail "study $1 ended $status, not $2: $(curl -fsS "$BASE/api/studies/$1" | head -c 600)" ;;
    esac
    sleep 0.2
  done
  fail "study $1 is still $status after 120 s"
}

# check_shards ID EXPECTED: the shard states of the study, e.g. "completed failed completed completed".
check_shards() {
  got=$(curl -fsS "$BASE/api/studies/$1" | python3 -c 'import json,sys; print(" ".join(s["state"] for s in json.load(sys.stdin)["shards"]))')
  [ "$got" = "$2" ] || fail "study $1: shards $got, not $2"
}

# 1. A posted study on Slurm = the same study run locally.
study_document 40 >small.json
"$NONHOLO" study small.json --presets "$TOP/data/presets" --out local-small.db --threads 2 >/dev/null
curl -fsS -X POST -H 'Content-Type: application/json' --data @small.json "$BASE/api/studies" >post.json
id=$(python3 -c 'import json,sys; print(json.load(open("post.json"))["id"])')
[ "$(python3 -c 'import json; print(json.load(open("post.json"))["executor"])')" = slurm ] ||
  fail "the posted study does not run on Slurm: $(cat post.json)"
[ -s "slurm/study-$id/jobs" ] || fail "no array job submitted for study $id"
wait_study "$id" succeeded
check_shards "$id" "completed completed completed completed"
sqlite3 server.db "SELECT study_id FROM study_samples GROUP BY study_id" | grep -qx "$id"
sqlite3 server.db ".backup server-copy.db"
sqlite3 server-copy.db "DELETE FROM study_samples WHERE study_id <> $id"
same_rows local-small.db server-copy.db "a study posted to the Slurm executor = the local study"

# 2. Cancel one array task mid-way: incomplete naming shard 1; resume completes it.
study_document 800 >big.json
"$NONHOLO" study big.json --presets "$TOP/data/presets" --out local-big.db --threads 2 >/dev/null &
LOCAL_PID=$!
curl -fsS -X POST -H 'Content-Type: application/json' --data @big.json "$BASE/api/studies" >post2.json
id2=$(python3 -c 'import json; print(json.load(open("post2.json"))["id"])')
array=$(cut -d'|' -f1 "slurm/study-$id2/jobs")
for _ in $(seq 600); do
  done1=$(sqlite3 "slurm/study-$id2/shard-1.db" "SELECT samples_done FROM studies" 2>/dev/null || echo 0)
  [ "${done1:-0}" -gt 0 ] && break
  sleep 0.1
done
[ "${done1:-0}" -gt 0 ] && [ "$done1" -lt 200 ] || fail "shard 1 was not caught mid-way ($done1)"
scancel "${array}_1"
wait_study "$id2" incomplete
check_shards "$id2" "completed failed completed completed"
# The rows shard 1 stored before it was cancelled count with the three whole shards'.
partial=$(sqlite3 "slurm/study-$id2/shard-1.db" "SELECT samples_done FROM studies")
curl -fsS "$BASE/api/studies/$id2" | python3 -c '
import json, sys
s = json.load(sys.stdin)
partial = int(sys.argv[1])
assert s["error"]["reason"] == "shards_failed" and s["error"]["message"].startswith("shard 1 of 4 failed"), s["error"]
assert 0 < partial < 200 and s["samples_done"] == 600 + partial, (s["samples_done"], partial)' "$partial" ||
  fail "the incomplete study does not name shard 1 or does not count its $partial stored samples"
echo "ok: the cancelled shard leaves the study incomplete, naming shard 1 ($((600 + partial)) of 800 samples: shard 1's $partial stored ones count)"
code=$(curl -sS -o resume.json -w '%{http_code}' -X POST "$BASE/api/studies/$id2/resume")
[ "$code" = 202 ] || fail "resume answered $code: $(cat resume.json)"
[ "$(wc -l <"slurm/study-$id2/jobs")" = 2 ] && grep -q '|1|' <(tail -n 1 "slurm/study-$id2/jobs") ||
  fail "resume did not resubmit only shard 1: $(cat "slurm/study-$id2/jobs")"
wait_study "$id2" succeeded
check_shards "$id2" "completed completed completed completed"
code=$(curl -sS -o again.json -w '%{http_code}' -X POST "$BASE/api/studies/$id2/resume")
[ "$code" = 409 ] || fail "resuming a succeeded study answered $code"
wait "$LOCAL_PID"
sqlite3 server.db ".backup server-copy2.db"
sqlite3 server-copy2.db "DELETE FROM study_samples WHERE study_id <> $id2"
same_rows local-big.db server-copy2.db "the resumed Slurm study = the local study"
code=$(curl -sS -o deleted.json -w '%{http_code}' -X DELETE "$BASE/api/studies/$id2")
[ "$code" = 204 ] || fail "deleting the study answered $code: $(cat deleted.json)"
[ ! -e "slurm/study-$id2" ] || fail "the deleted study's shard databases stay: $(ls "slurm/study-$id2")"
[ -d "slurm/study-$id" ] || fail "deleting study $id2 removed study $id's directory"
echo "ok: a deleted study's directory of scripts and shard databases is removed, and only it"
echo "PASSED"
