#!/usr/bin/env bash
# The timing figures in one command: for float and double on the Cortex-M7 (the mps2-an500 replay
# images under qemu-system-arm, -icount) the instructions per control step (first, min, max,
# mean), the size (text, data, bss) and the stack the step used; and the host's callgrind
# instructions per step. Builds what it needs first (the release preset's replay tools, the m7
# preset's images). Exit status: that of the tests it runs (their budgets).
set -euo pipefail
cd "$(dirname "$0")/.."
bash toolchain/deps.sh test
echo "== building (release: vforce-record, vforce-replay-steps; m7: the board's images)"
cmake --preset release -DVFORCE_BUILD_TESTS=ON >/dev/null
cmake --build --preset release --target vforce-record vforce-replay-steps >/dev/null
cmake --preset m7 >/dev/null
cmake --build --preset m7 >/dev/null

status=0
m7=$(ctest --preset m7 -V -R '^vforce-mps2-replay-(float|double)(\.size)?$' 2>&1) || status=1
host=$(ctest --preset release -V -R '^host_callgrind_steps_' 2>&1) || status=1
figures() { sed -nE "s/^[0-9]+: (${1}.*)$/\1/p" <<<"$2"; }

echo "== Cortex-M7 (QEMU mps2-an500, -icount shift=0: SysTick counts one tick per 40 instructions)"
for scalar in float double; do
  block=$(awk -v s="$scalar" '/^[0-9]+: replay paper-robust /{on = ($4 == s":")} on' <<<"$m7")
  echo "-- ${scalar}"
  figures "replay paper-robust" "$block"
  figures "step_insns first" "$block"
  figures "step_stack_bytes" "$block"
  figures "torque_checksum" "$block"
  figures "size ${scalar}:" "$m7"
done
echo "== host (x86-64, valgrind --tool=callgrind, per call of the step)"
figures "host callgrind .*every step" "$host"
figures "host callgrind .*FAIL|FAIL" "$host"
exit "$status"
