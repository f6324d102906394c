#!/usr/bin/env bash
# The host's instructions per control step, exactly: vforce-replay-steps under callgrind, counting
# only inside vforce_timed_tick_<scalar>() and dumping the count after every call (one file per
# tick). Passes when every step after the first has the same count.
# Usage: callgrind_steps.sh VALGRIND REPLAY_STEPS_EXE float|double WORK_DIR
set -euo pipefail
valgrind=$1 exe=$2 scalar=$3 work=$4
fn="vforce_timed_tick_${scalar}"
rm -rf "$work" && mkdir -p "$work"
"$valgrind" --tool=callgrind --callgrind-out-file="$work/cg.out" --collect-atstart=no \
  --toggle-collect="$fn" --dump-after="$fn" "$exe" "$scalar" >"$work/run.txt" 2>"$work/valgrind.txt" || {
  cat "$work/run.txt" "$work/valgrind.txt"; echo "FAIL: the replay under callgrind failed"; exit 1; }
cat "$work/run.txt"
# cg.out.N holds the N-th tick's instructions (its "totals:" line).
counts=$(cd "$work" && find . -name 'cg.out.*' -print0 | xargs -0 awk '/^totals:/ {
  n = FILENAME; sub(/.*\./, "", n); print n, $2 }' | sort -n | awk '{print $2}')
rm -rf "$work"
summary=$(awk 'NR == 1 { first = $1; next }
  { if (min == "" || $1 < min) min = $1; if ($1 > max) max = $1; count[$1]++ }
  END { printf "%d %s %s %s", NR, first, min, max; for (c in count) printf " %sx%d", c, count[c] }' <<<"$counts")
read -r steps first min max histogram <<<"$summary"
echo "host callgrind ${scalar}: ${steps} steps, first ${first} instructions, later steps min ${min} max ${max}"
if [[ "$min" != "$max" ]]; then
  echo "FAIL: the instructions per step differ after the first (count x steps): ${histogram}"; exit 1
fi
echo "host callgrind ${scalar}: every step after the first: ${min} instructions"
