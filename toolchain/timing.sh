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
cmake --build --preset release --target vforce-record vforce-replay-steps vforce-replay-steps-paper \
  vforce_qemu_insn_count >/dev/null
cmake --preset m7 >/dev/null
cmake --build --preset m7 >/dev/null

status=0
m7=$(ctest --preset m7 -V -R '^vforce-mps2-replay-(paper-)?(float|double)(\.size|\.exact)?$' 2>&1) || status=1
host=$(ctest --preset release -V -R '^host_callgrind_steps_' 2>&1) || status=1
# The output lines of test $1 (a regex) in ctest -V's output $2.
lines_of() {
  local number
  number=$(sed -nE "s/^ *Start +([0-9]+): $1\$/\1/p" <<<"$2" | head -n1)
  [[ -n $number ]] && sed -nE "s/^${number}: //p" <<<"$2"
}
pick() { grep -E "^($1)" || true; }

echo "== Cortex-M7 (QEMU mps2-an500, -icount shift=0: SysTick counts one tick per 40 instructions;"
echo "   exact_step_insns: the counting plugin), paper-robust unless marked"
for scalar in float double; do
  echo "-- ${scalar}"
  lines_of "vforce-mps2-replay-${scalar}" "$m7" | pick "replay paper-robust|step_insns first|step_stack_bytes|torque_checksum"
  lines_of "vforce-mps2-replay-${scalar}[.]exact" "$m7" | pick "exact_step_insns"
  lines_of "vforce-mps2-replay-${scalar}[.]size" "$m7" | pick "size "
  echo "   paper (the printed R):"
  lines_of "vforce-mps2-replay-paper-${scalar}[.]exact" "$m7" | pick "exact_step_insns"
done
echo "== host (x86-64, valgrind --tool=callgrind, per call of the step)"
for scalar in float double; do
  lines_of "host_callgrind_steps_${scalar}" "$host" | pick "host callgrind .*every step|FAIL"
  echo "   paper (the printed R):"
  lines_of "host_callgrind_steps_${scalar}_paper" "$host" | pick "host callgrind .*every step|FAIL"
done
exit "$status"
