#!/usr/bin/env bash
# Runs a libFuzzer target: first every input of its checked-in corpus (tests/fuzz/corpus/NAME,
# the regression inputs), then new inputs for SECONDS (default 15) or RUNS executions (default
# 10 million), whichever ends first. New interesting inputs go to corpus/NAME next to the
# binary, never into the tree, so a later run resumes from them; a crash is saved as
# artifacts/NAME-crash-<sha1> there. Prints executions, coverage and speed at the end.
#   usage: run_fuzzer.sh path/to/NAME_fuzz [SECONDS [RUNS [libFuzzer options...]]]
set -euo pipefail
fuzzer="$(realpath "${1:?usage: $0 path/to/NAME_fuzz [SECONDS [RUNS [options...]]]}")"
seconds="${2:-15}"
runs="${3:-10000000}"
shift $(($# < 3 ? $# : 3))
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
name="$(basename "$fuzzer" _fuzz)"
out="$(dirname "$fuzzer")"
mkdir -p "$out/corpus/$name" "$out/artifacts"
options=(-max_total_time="$seconds" -runs="$runs" -timeout=10 -rss_limit_mb=2048
  -print_final_stats=1 -artifact_prefix="$out/artifacts/$name-")
# Per target: NAME.dict (tokens for the mutator) and NAME.options (more flags, one a line).
[ -f "$here/$name.dict" ] && options+=(-dict="$here/$name.dict")
[ -f "$here/$name.options" ] && mapfile -t -O "${#options[@]}" options < <(grep -v '^#' "$here/$name.options")
log="$out/$name.log"
code=0
"$fuzzer" "${options[@]}" "$@" "$out/corpus/$name" "$here/corpus/$name" >"$log" 2>&1 || code=$?
grep -v '^#[0-9]*	\(NEW\|REDUCE\|pulse\)' "$log" || true
if [ "$code" -ne 0 ]; then
  # Always 1: libFuzzer's own crash status (77) is what CTest takes for "skipped".
  echo "fuzz $name: FAILED (exit $code); the input is under $out/artifacts/" >&2
  exit 1
fi
done_line="$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1)"
stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
echo "fuzz $name: $(stat number_of_executed_units) executions in $(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log") s" \
  "($(stat average_exec_per_sec) exec/s), peak RSS $(stat peak_rss_mb) MB;" \
  "$(grep -oE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+/[0-9]+[a-zA-Z]*' <<<"$done_line")"
