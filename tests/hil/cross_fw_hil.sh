#!/usr/bin/env bash
# The cross-built firmware in the loop: a cross build's vforce-fw, run under QEMU user mode inside
# the VM with vcan0, drives the host build's simulated devices through paper-robust in lockstep
# (tests/hil/hil_session.sh, as the native HIL row). Then it must be the native firmware's run:
# the same frames on the bus (the candump logs without their wall-clock times and the master's
# heartbeats; from the first SYNC on in the same order), the same torques bit for bit (the firmware's tick logs, numbers in
# shortest round-trip text, without the ticks' wall-clock times), the same plant (the devices'
# time series).
#
# Usage: cross_fw_hil.sh HOST_BUILD OUT_DIR FW QEMU LD_PREFIX
#   HOST_BUILD  the host build (vforce-sim, vforce-config, its native vforce-fw; its own HIL row's
#               session in hil/lockstep/ is the reference when it is newer than its vforce-fw,
#               else the native session is run here first)
#   OUT_DIR     results: native/ (if run here) and cross/ (each as hil_session.sh leaves it)
#   FW          the cross-built vforce-fw;  QEMU  its user-mode emulator;  LD_PREFIX  its sysroot
set -uo pipefail
host=$1 out=$2 fw=$3 qemu=$4 ld_prefix=$5
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
fail() { echo "cross_fw_hil: $*" >&2; exit 1; }

for tool in "$host/host_sim/vforce-sim" "$host/host_sim/vforce-config" "$host/firmware/boards/linux/vforce-fw" \
            "$host/tests/hil/vforce-can-socket"; do
  [[ -x $tool ]] || fail "missing $tool: build the release preset first (cmake --preset release && cmake --build --preset release)"
done
[[ -x $fw ]] || fail "missing $fw"
bash "$root/toolchain/vm/build-image.sh" "$root/build/vm" >/dev/null || fail "the VM image could not be built"

# The session of the native HIL row (tests/hil/test_hil_vcan.cpp), with its options.
fw_args=(--boot-timeout-s 30 --sdo-timeout-s 5 --lockstep-timeout-s 3)
session() {  # NAME [--env NAME=VALUE ...]
  local name=$1 dir=$out/$1
  shift
  rm -rf "$dir" && mkdir -p "$dir"
  bash "$root/toolchain/vm/run-in-vm.sh" --native-if-possible --timeout 1200 --out "$dir" "$@" -- \
    bash "$here/hil_session.sh" "$host" "$dir" lockstep --duration-s 10.003 -- "${fw_args[@]}" >"$dir/vm.txt" 2>&1 ||
    { cat "$dir/vm.txt" >&2; fail "$name: the VM run failed"; }
  grep -qx 'fw_rc 0' "$dir/session.txt" || { cat "$dir/fw.out" >&2; fail "$name: vforce-fw did not end normally"; }
  grep -qx 'devices_rc 0' "$dir/session.txt" || fail "$name: the devices did not end normally"
}

reference=$host/hil/lockstep
if [[ -f $reference/fw.csv && $reference/fw.csv -nt $host/firmware/boards/linux/vforce-fw ]] &&
   grep -qx 'fw_rc 0' "$reference/session.txt" 2>/dev/null; then
  echo "reference: the host build's HIL row ($reference)"
else
  session native
  reference=$out/native
  echo "reference: the native firmware's session run here ($reference)"
fi
session cross --env "VFORCE_FW=$fw" --env "VFORCE_FW_RUNNER=$qemu" --env "QEMU_LD_PREFIX=$ld_prefix"

# candump -L lines are "(seconds) interface id#data": the frames are everything after the time,
# but the master's heartbeats (0x77F). vforce-fw's start-up (boot-up, SDO) runs on the wall clock,
# so how many heartbeats fall into it, and in which order the nodes' SDO exchanges interleave,
# differs from run to run, native ones too: up to the first SYNC the frames must be the same ones
# in any order, from it on (lockstep) the same in the same order.
frames() { cut -d' ' -f2- "$1" | grep -v '^[^ ]* 77F#'; }
startup() { frames "$1" | awk '/ 080#/ {exit} {print}' | sort; }
cycles() { frames "$1" | awk '/ 080#/ {on = 1} on {print}'; }
status=0
if cmp -s <(startup "$reference/bus.log") <(startup "$out/cross/bus.log") &&
   cmp -s <(cycles "$reference/bus.log") <(cycles "$out/cross/bus.log"); then
  echo "bus: $(startup "$out/cross/bus.log" | wc -l) start-up frames the same, $(cycles "$out/cross/bus.log" | wc -l)" \
    "frames from the first SYNC on identical in content and order (the master's heartbeats left out)"
else
  echo "bus: the frames differ from the native run's; first difference (start-up sorted, then the cycles):" >&2
  diff <(startup "$reference/bus.log"; cycles "$reference/bus.log") <(startup "$out/cross/bus.log"; cycles "$out/cross/bus.log") |
    head -5 >&2
  status=1
fi
# The tick log without its first column, the tick's wall-clock time in lockstep.
ticks() { cut -d, -f2- "$1"; }
if cmp -s <(ticks "$reference/fw.csv") <(ticks "$out/cross/fw.csv"); then
  echo "firmware log: $(($(wc -l <"$out/cross/fw.csv") - 1)) ticks, torques identical bit for bit"
else
  echo "firmware log: differs from the native run's in $(paste -d'|' <(ticks "$reference/fw.csv") <(ticks "$out/cross/fw.csv") |
    awk -F'|' '$1 != $2' | wc -l) ticks" >&2
  status=1
fi
if cmp -s "$reference/devices/timeseries.csv" "$out/cross/devices/timeseries.csv"; then
  echo "devices' time series: identical"
else
  echo "devices' time series: differs from the native run's" >&2
  status=1
fi
wall() { awk '/^fw_start/ {s = $2} /^fw_end/ {e = $2} END {printf "%.1f", e - s}' "$1/session.txt"; }
echo "firmware wall time in the VM: native $(wall "$reference") s, cross under $(basename "$qemu") $(wall "$out/cross") s"
for run in "$reference" "$out/cross"; do
  name=native; [[ $run == "$out/cross" ]] && name=cross
  echo "$name: $(grep -ho 'started in [0-9.]* ms' "$run/fw.out"), $(grep -ho 'peak resident [0-9]* kB' "$run/fw.out")," \
    "$(grep -h 'timing \[us\]' "$run/fw.out" | sed 's/^ *//')"
done
exit $status
