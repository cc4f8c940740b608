#!/usr/bin/env bash
# slurm.cli: `nonholo study --slurm` on a real single-node Slurm cluster. A study over 4 shards
# (array job + merge job) has exactly the rows of the same study run unsharded here; a shard
# whose array task is cancelled mid-way leaves the study incomplete naming that shard, and
# --resume resubmits only that shard and completes it with exactly the unsharded rows.
source "$(dirname "$0")/lib.sh"
cd "$WORK"

# 0. The Kubernetes Indexed Job (it cannot run here): its structure.
study_document 40 >small.json
"$NONHOLO" study small.json --presets "$TOP/data/presets" --k8s-manifest --shards 4 \
  --image registry.example/nonholo:1 --dir "$WORK/k8s" >k8s.yaml 2>k8s.err
python3 - k8s.yaml "$WORK/k8s" <<'PY' || fail "the Kubernetes manifest: $(cat k8s.yaml)"
import sys, yaml
shards, merge = list(yaml.safe_load_all(open(sys.argv[1])))
spec = shards["spec"]
assert shards["kind"] == "Job" and spec["completionMode"] == "Indexed", spec
assert spec["completions"] == 4 and spec["parallelism"] == 4 and spec["backoffLimitPerIndex"] >= 0
c = spec["template"]["spec"]["containers"][0]
assert c["image"] == "registry.example/nonholo:1"
assert '--shard "$JOB_COMPLETION_INDEX/4"' in c["command"][2] and sys.argv[2] in c["command"][2]
assert "nonholo import" in merge["spec"]["template"]["spec"]["containers"][0]["command"][2]
PY
[ -s k8s/study.json ] || fail "--k8s-manifest did not write the study document"
echo "ok: the Kubernetes manifest is an Indexed Job of 4 completions and a merge Job"

start_test_cluster

# 1. Four shards against the local unsharded study.
"$NONHOLO" study small.json --presets "$TOP/data/presets" --out local-small.db --threads 2 >/dev/null
"$NONHOLO" study small.json --presets "$TOP/data/presets" --slurm --shards 4 --dir "$WORK/small" --print-sbatch >print.out
grep -q -- '--array=0-3' print.out || fail "--print-sbatch shows no --array=0-3"
grep -q -- 'afterok' print.out || fail "--print-sbatch shows no afterok dependency"
[ ! -e small/jobs ] || fail "--print-sbatch submitted something"
"$NONHOLO" study small.json --presets "$TOP/data/presets" --slurm --shards 4 --dir "$WORK/small" --wait >small.out 2>small.err ||
  { cat small.out small.err >&2; fail "the 4-shard study did not complete"; }
grep -q 'submitted shards 0,1,2,3 of 4 as array job [0-9]*, the merge as job [0-9]*' small.out ||
  fail "no job ids printed: $(cat small.out)"
for k in 0 1 2 3; do [ -s "small/shard-$k.db" ] || fail "no database of shard $k"; done
same_rows local-small.db small/study.db "4 shards over Slurm = the unsharded study"
[ "$(sqlite3 small/study.db "SELECT state, samples_done FROM studies")" = "succeeded|40" ] ||
  fail "the merged study is not succeeded with 40 samples"
"$NONHOLO" study small.json --presets "$TOP/data/presets" --slurm --shards 4 --dir "$WORK/small" --status >status.out
grep -q 'complete, 40 samples' status.out || fail "--status: $(cat status.out)"

# 2. Cancel one array task mid-way, then resume.
study_document 800 >big.json
"$NONHOLO" study big.json --presets "$TOP/data/presets" --slurm --shards 4 --dir "$WORK/big" >big.out
array=$(sed -n 's/.* as array job \([0-9]*\),.*/\1/p' big.out)
[ -n "$array" ] || fail "no array job id: $(cat big.out)"
# Shard 1 runs in the first wave (the node has fewer CPUs than tasks): wait until it stored some
# of its samples (a batch is committed at least every second), then cancel its task.
for _ in $(seq 300); do
  done1=$(sqlite3 big/shard-1.db "SELECT samples_done FROM studies" 2>/dev/null || echo 0)
  [ "${done1:-0}" -gt 0 ] && break
  sleep 0.1
done
[ "${done1:-0}" -gt 0 ] && [ "$done1" -lt 200 ] || fail "shard 1 was not caught mid-way ($done1)"
scancel "${array}_1"
"$NONHOLO" study big.json --presets "$TOP/data/presets" --slurm --shards 4 --dir "$WORK/big" --status --wait >killed.out 2>&1 && {
  cat killed.out >&2
  fail "--wait reported success with shard 1 cancelled"
}
grep -q '^shard 1/4: failed' killed.out || fail "shard 1 not failed: $(cat killed.out)"
grep -q 'incomplete.*failed shards: 1 ' killed.out || fail "study not incomplete: $(cat killed.out)"
for k in 0 2 3; do grep -q "^shard $k/4: completed 200 of 200" killed.out || fail "shard $k: $(cat killed.out)"; done
[ ! -e big/study.db ] || fail "the merge job ran although shard 1 failed"
echo "ok: the cancelled shard leaves the study incomplete, naming shard 1"
"$NONHOLO" study big.json --presets "$TOP/data/presets" --slurm --shards 4 --dir "$WORK/big" --resume --wait >resume.out 2>&1 ||
  { cat resume.out >&2; fail "--resume did not complete the study"; }
grep -q 'submitted shards 1 of 4 as array job' resume.out || fail "resume resubmitted: $(cat resume.out)"
"$NONHOLO" study big.json --presets "$TOP/data/presets" --out local-big.db --threads 2 >/dev/null
same_rows local-big.db big/study.db "resumed study = the unsharded study"
[ "$(sqlite3 big/study.db "SELECT state, samples_done FROM studies")" = "succeeded|800" ] ||
  fail "the resumed study is not succeeded with 800 samples"
echo "PASSED"
