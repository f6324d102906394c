#!/usr/bin/env bash
# The timing figures in one command: for every scalar on the Cortex-M7 (the mps2-an500 replay
# images, float and double in its FPU) and the Cortex-M3 (the mps2-an385 ones, soft-float) under
# qemu-system-arm (-icount) the instructions per control step (first, min, max, mean), the size
# (text, data, bss) and the stack the step used; and the host's callgrind instructions per step.
# Builds what it needs first (the release preset's replay tools, the m7 and m3 presets' images).
# Exit status: that of the tests it runs (their budgets).
# Usage: toolchain/timing.sh [--json FILE]
#   --json FILE: also writes every target × scalar figure to FILE, e.g. {"m7_float":
#   {"instructions_min": …, "instructions_max": …, "stack_bytes": …, "text_bytes": …,
#   "data_bytes": …, "bss_bytes": …}, …, "host_float": {"instructions_min": …,
#   "instructions_max": …}, …}; instructions of the steps after the first (the plugin's exact
#   counts on the boards, callgrind's on the host), null for a figure a failed test left out.
set -euo pipefail
json_file=""
while (($# > 0)); do
  case $1 in
    --json) (($# >= 2)) || { echo "usage: $0 [--json FILE]" >&2; exit 2; }; json_file=$2; shift 2 ;;
    *) echo "usage: $0 [--json FILE]" >&2; exit 2 ;;
  esac
done
cd "$(dirname "$0")/.."
bash toolchain/deps.sh test
echo "== building (release: vforce-record, vforce-replay-steps; m7, m3: the boards' images)"
cmake --preset release -DVFORCE_BUILD_TESTS=ON >/dev/null
cmake --build --preset release --target vforce-record vforce-replay-steps vforce-replay-steps-paper \
  vforce_qemu_insn_count >/dev/null
# The boards: their presets, their images' name prefixes, their headings.
presets=(m7 m3)
declare -A prefix=([m7]=vforce-mps2 [m3]=vforce-mps2-an385)
declare -A heading=(
  [m7]="Cortex-M7 (QEMU mps2-an500, -icount shift=0: SysTick counts one tick per 40 instructions;
   exact_step_insns: the counting plugin), paper-robust unless marked"
  [m3]="Cortex-M3 (QEMU mps2-an385, no FPU: float and double in libgcc's soft-float routines; counted as
   on the M7; exact_step_insns_library: the plugin's count inside the toolchain's libraries), paper-robust")
for preset in "${presets[@]}"; do
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" >/dev/null
done

status=0
declare -A output scalars
for preset in "${presets[@]}"; do
  tests="^${prefix[$preset]}-replay-(paper-)?[a-z]+(\.size|\.exact)?\$"
  output[$preset]=$(ctest --preset "$preset" -V -R "$tests" 2>&1) || status=1
  # The replay images' scalars, in the order the board defines them.
  scalars[$preset]=$(ctest --preset "$preset" -N -R "$tests" |
    sed -nE "s/^ *Test +#[0-9]+: ${prefix[$preset]}-replay-([a-z]+)\$/\1/p")
done
host=$(ctest --preset release -V -R '^host_callgrind_steps_' 2>&1) || status=1
host_scalars=$(ctest --preset release -N -R '^host_callgrind_steps_' |
  sed -nE 's/^ *Test +#[0-9]+: host_callgrind_steps_([a-z]+)$/\1/p')
# The output lines of test $1 (a regex) in ctest -V's output $2 (none if it did not run).
lines_of() {
  local number
  number=$(sed -nE "s/^ *Start +([0-9]+): $1\$/\1/p" <<<"$2" | head -n1)
  [[ -z $number ]] || sed -nE "s/^${number}: //p" <<<"$2"
}
pick() { grep -E "^($1)" || true; }
# The number after word $1 in the text on standard input, or null.
figure() { grep -oE "(^| )$1 [0-9]+" | head -n1 | grep -oE '[0-9]+$' || echo null; }

json='{}'
add_json() {  # add_json KEY NAME=VALUE...
  local key=$1 object='{}' pair
  shift
  for pair in "$@"; do
    object=$(jq -c --arg name "${pair%%=*}" --argjson value "${pair#*=}" '. + {($name): $value}' <<<"$object")
  done
  json=$(jq -c --arg key "$key" --argjson value "$object" '. + {($key): $value}' <<<"$json")
}

for preset in "${presets[@]}"; do
  out=${output[$preset]} image=${prefix[$preset]}
  echo "== ${heading[$preset]}"
  for scalar in ${scalars[$preset]}; do
    echo "-- ${scalar}"
    replay=$(lines_of "${image}-replay-${scalar}" "$out")
    exact=$(lines_of "${image}-replay-${scalar}[.]exact" "$out")
    size=$(lines_of "${image}-replay-${scalar}[.]size" "$out")
    pick "replay paper-robust|step_insns first|step_stack_bytes|torque_checksum" <<<"$replay"
    pick "exact_step_insns" <<<"$exact"
    pick "size " <<<"$size"
    paper=$(lines_of "${image}-replay-paper-${scalar}[.]exact" "$out" | pick "exact_step_insns")
    if [[ -n $paper ]]; then
      echo "   paper (the printed R):"
      echo "$paper"
    fi
    counts=$(pick "exact_step_insns steps" <<<"$exact")
    add_json "${preset}_${scalar}" \
      "instructions_min=$(figure min <<<"$counts")" "instructions_max=$(figure max <<<"$counts")" \
      "stack_bytes=$(pick step_stack_bytes <<<"$replay" | figure step_stack_bytes)" \
      "text_bytes=$(pick "size " <<<"$size" | figure text)" \
      "data_bytes=$(pick "size " <<<"$size" | figure data)" \
      "bss_bytes=$(pick "size " <<<"$size" | figure bss)"
  done
done
echo "== host (x86-64, valgrind --tool=callgrind, per call of the step)"
for scalar in $host_scalars; do
  lines=$(lines_of "host_callgrind_steps_${scalar}" "$host")
  pick "host callgrind .*every step|FAIL" <<<"$lines"
  echo "   paper (the printed R):"
  lines_of "host_callgrind_steps_${scalar}_paper" "$host" | pick "host callgrind .*every step|FAIL"
  counts=$(pick "host callgrind .*later steps" <<<"$lines")
  add_json "host_${scalar}" \
    "instructions_min=$(figure min <<<"$counts")" "instructions_max=$(figure max <<<"$counts")"
done
if [[ -n $json_file ]]; then
  jq . <<<"$json" >"$json_file"
  echo "== figures written to $json_file"
fi
exit "$status"
