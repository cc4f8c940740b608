#!/usr/bin/env bash
# Whole-process times (not part of the test run): `nonholo simulate FILE --json` of the
# single-stage paper run against the hand-fused RK4 yardstick process (paper_kernel) of the same
# closed loop at h = 1e-4, for the 20 s and the 4 s horizon. Prints the median and the range of
# REPEATS runs of each, and their ratio.
#   bash tests/bench/simulate_bench.sh build [REPEATS]
set -euo pipefail
build="$(realpath "${1:?usage: $0 BUILD_DIR [REPEATS]}")"
repeats="${2:-11}"
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# median_ms CMD...: runs CMD REPEATS times (output discarded), prints "median min max" in ms. The
# clock is bash's own $EPOCHREALTIME, so that no timing process is forked around the command.
median_ms() {
  local times=()
  for _ in $(seq 1 "$repeats"); do
    local start end
    start=${EPOCHREALTIME/[.,]/}
    "$@" >/dev/null
    end=${EPOCHREALTIME/[.,]/}
    times+=($((end - start)))
  done
  printf '%s\n' "${times[@]}" | sort -n |
    awk '{t[NR] = $1} END {printf "%.1f %.1f %.1f\n", t[int((NR + 1) / 2)] / 1000, t[1] / 1000, t[NR] / 1000}'
}

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $repeats runs each"
for duration in 20 4; do
  jq --argjson d "$duration" '.simulation.duration = $d | .controllers = [.controllers[0]]' \
    "$top/data/presets/paper-cdc2022.json" >"$work/single.json"
  read -r sim_med sim_min sim_max < <(median_ms "$build/nonholo" simulate "$work/single.json" --json)
  read -r ker_med ker_min ker_max < <(median_ms "$build/tests/bench/paper_kernel" "$duration" 1e-4)
  ratio=$(awk -v a="$sim_med" -v b="$ker_med" 'BEGIN {printf "%.2f", a / b}')
  echo "${duration} s single-stage run: nonholo simulate --json ${sim_med} ms" \
    "[${sim_min}, ${sim_max}]; hand-fused RK4 h = 1e-4 ${ker_med} ms [${ker_min}, ${ker_max}];" \
    "ratio ${ratio}"
done
