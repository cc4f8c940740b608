# Helpers for the Slurm tests (sourced, not run): a real single-node Slurm cluster under a
# temporary directory (cluster.sh), stopped on exit by the PIDs it recorded; row comparison of
# study databases.
#   NONHOLO   the nonholo executable (first argument of each test script)
#   WORK      a temporary directory removed on exit
# Without Slurm installed the test exits 77, which CTest reports as skipped.
set -euo pipefail
NONHOLO="$(realpath "${1:?usage: $0 path/to/nonholo}")"
TOP="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/nonholo-slurm.XXXXXX")"
# shellcheck source=cluster.sh
source "$TOP/tests/slurm/cluster.sh"

slurm_test_cleanup() {
  slurm_cluster_stop "$WORK/cluster"
  rm -rf "$WORK"
}
trap slurm_test_cleanup EXIT
trap 'echo "FAILED: ${BASH_SOURCE[0]##*/} line $LINENO: $BASH_COMMAND (exit $?)" >&2' ERR

fail() {
  echo "FAILED: $*" >&2
  exit 1
}

# Brings the cluster up, or exits 77 (skipped) when Slurm is not installed here.
start_test_cluster() {
  local rc=0
  slurm_cluster_start "$WORK/cluster" || rc=$?
  if [ "$rc" = 2 ]; then
    echo "SKIPPED: Slurm (slurmctld, slurmd, slurm-client, munge) is not installed;" \
      "server/install_deps.sh installs it"
    exit 77
  fi
  [ "$rc" = 0 ] || fail "the test cluster did not come up (logs in $WORK/cluster/log)"
}

# study_rows DB: every sample row of the database's one study, ordered, each column exact
# (REAL to 17 significant digits, the parameter BLOB in hex); the wall time is left out.
study_rows() {
  local db=$1 columns
  columns=$(sqlite3 "$db" "SELECT group_concat(CASE WHEN type = 'REAL'
      THEN printf('printf(''%%!.17g'', %s)', name) WHEN type = 'BLOB' THEN 'hex(' || name || ')'
      ELSE name END, ', ') FROM pragma_table_info('study_samples')
      WHERE name NOT IN ('study_id', 'wall_time')")
  sqlite3 "$db" "SELECT $columns FROM study_samples ORDER BY sample, controller"
}

# same_rows A.db B.db WHAT: fails unless both databases hold the same rows (and some).
same_rows() {
  study_rows "$1" >"$WORK/rows-a"
  study_rows "$2" >"$WORK/rows-b"
  [ -s "$WORK/rows-a" ] || fail "$3: $1 holds no rows"
  if ! cmp -s "$WORK/rows-a" "$WORK/rows-b"; then
    diff "$WORK/rows-a" "$WORK/rows-b" | head -n 5 >&2
    fail "$3: the rows of $1 and $2 differ"
  fi
  echo "ok: $3 ($(wc -l <"$WORK/rows-a") rows identical)"
}

# study_document N: a Monte Carlo study of N samples over the plant of the 4 s paper scenario.
study_document() {
  python3 - "$TOP/data/studies/plant-monte-carlo.json" "$1" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["name"] = "slurm-test-" + sys.argv[2]
d["design"]["samples"] = int(sys.argv[2])
print(json.dumps(d))
PY
}
