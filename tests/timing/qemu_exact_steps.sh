#!/usr/bin/env bash
# The exact instructions per control step of a replay image: qemu-system-arm with the counting
# plugin (qemu_insn_count.cpp), told the addresses of the image's vforce_step_begin/end markers.
# Passes when every step after the first has the same count, within the budget.
# Usage: qemu_exact_steps.sh QEMU NM IMAGE PLUGIN BUDGET
set -euo pipefail
qemu=$1 nm=$2 image=$3 plugin=$4 budget=$5
address() { "$nm" "$image" | awk -v s="$1" '$3 == s { print "0x" $1 }'; }
begin=$(address vforce_step_begin) end=$(address vforce_step_end)
[[ -n $begin && -n $end ]] || { echo "FAIL: no vforce_step_begin/end in $image"; exit 1; }
log=$(mktemp)
trap 'rm -f "$log"' EXIT
"$qemu" -machine mps2-an500 -cpu cortex-m7 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
  -plugin "$plugin,begin=$begin,end=$end,budget=$budget" -d plugin -D "$log" -kernel "$image" >/dev/null 2>&1 || {
  echo "FAIL: the image failed (run its own test for why)"; cat "$log"; exit 1; }
cat "$log"
grep -q "constant, within budget" "$log"
