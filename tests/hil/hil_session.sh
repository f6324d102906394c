#!/usr/bin/env bash
# One host-in-the-loop session on a real SocketCAN bus: candump logs the bus, the host simulator
# runs as the rig's CANopen devices (`vforce-sim devices`), and the firmware (`vforce-fw`) drives
# them, each its own process; optionally one of them is killed mid-run. Runs where vcan0 exists:
# in the QEMU guest (toolchain/vm/run-in-vm.sh) or on a host that has one.
#
# Usage: hil_session.sh BIN_DIR OUT_DIR MODE [devices options...] [-- fw options...]
#   BIN_DIR   the host build's root (holds host_sim/vforce-sim, host_sim/vforce-config and
#             firmware/boards/linux/vforce-fw)
#   OUT_DIR   results: bus.log (candump -L), devices/ (timeseries.csv, summary.json, image_path.csv),
#             config/ (the firmware's task.bin and weights.bin, by vforce-config), fw.csv (the
#             firmware's ticks), fw.out (its output), session.txt (exit codes, times)
#   MODE      lockstep | realtime
# Environment: VFORCE_SCENARIO (default paper-robust), VFORCE_KILL ("fw@S", "devices@S" or
# "driveN@S": SIGKILL that process S wall seconds after the firmware's start-up; driveN needs the
# devices option --drive-process N), VFORCE_IF (default vcan0), VFORCE_FW (the firmware binary,
# default BIN_DIR's; e.g. a cross build's) with VFORCE_FW_RUNNER (its emulator, e.g.
# qemu-aarch64-static with QEMU_LD_PREFIX set): QEMU's user mode cannot set CAN socket options,
# so vforce-can-socket opens the bus for it and hands it over as descriptor 3 (--can-socket 3).
set -uo pipefail

bin=$1 out=$2 mode=$3
shift 3
devices_args=()
while (($#)) && [[ $1 != -- ]]; do devices_args+=("$1"); shift; done
(($#)) && shift
fw_args=("$@")
scenario=${VFORCE_SCENARIO:-paper-robust}
can_if=${VFORCE_IF:-vcan0}
kill_spec=${VFORCE_KILL:-}
fw=("$bin/firmware/boards/linux/vforce-fw" --can "$can_if")
if [[ -n ${VFORCE_FW_RUNNER:-} ]]; then
  fw=("$bin/tests/hil/vforce-can-socket" "$can_if" 3 "$VFORCE_FW_RUNNER" "${VFORCE_FW:-${fw[0]}}" --can-socket 3)
elif [[ -n ${VFORCE_FW:-} ]]; then
  fw[0]=$VFORCE_FW
fi
mkdir -p "$out/devices"
work=$(mktemp -d /tmp/vforce-hil.XXXXXX)

# The firmware's configuration, as on a board: written by the host tool, read by vforce-fw.
if ! "$bin/host_sim/vforce-config" --scenario "$scenario" --out "$work/config" >"$work/config.out" 2>&1; then
  cat "$work/config.out" >&2
  exit 1
fi

now() { date +%s.%N; }
# Every process on one CPU: vcan hands a frame to its receivers on the CPU that sent it, so frames
# sent on two CPUs may reach candump in another order than the firmware saw them. (The guest's
# TCG runs its vCPUs on one host thread anyway.)
pin=()
command -v taskset >/dev/null && pin=(taskset -c 0)
receivers() { local n; n=$(grep -Ecs "^ +$can_if .* raw$" /proc/net/can/rcvlist_all) || true; echo "${n:-0}"; }

# candump: -d reports drops in the log (tshark then refuses it: a drop cannot pass unseen); a 4 MiB
# socket buffer so that the emulated machine does not drop; the log goes to the guest's own /tmp
# first (writing it over 9p while the run goes on lost frames).
before=$(receivers)
"${pin[@]}" candump -d -r 4194304 -L "$can_if" >"$work/bus.log" &
candump_pid=$!
for _ in $(seq 200); do (($(receivers) > before)) && break; sleep 0.02; done

"${pin[@]}" "$bin/host_sim/vforce-sim" devices --can "$can_if" --scenario "$scenario" --out "$work/devices" --mode "$mode" \
  --quiet "${devices_args[@]}" >"$work/devices.out" 2>&1 &
devices_pid=$!
for _ in $(seq 500); do [[ -s $work/devices/image_path.csv ]] && break; sleep 0.02; done

fw_start=$(now)
"${pin[@]}" "${fw[@]}" --task "$work/config/task.bin" --weights "$work/config/weights.bin" \
  --mode "$mode" --log "$work/fw.csv" "${fw_args[@]}" >"$work/fw.out" 2>&1 &
fw_pid=$!

killed_at=""
victim=""
if [[ -n $kill_spec ]]; then
  victim=${kill_spec%@*} after=${kill_spec#*@}
  # S counts from the end of the firmware's start-up (its set-up, e.g. the weight fit, takes
  # seconds in a sanitizer build on the emulated machine).
  for _ in $(seq 1200); do
    grep -q "every node configured and started" "$work/fw.out" 2>/dev/null && break
    kill -0 "$fw_pid" 2>/dev/null || break
    sleep 0.1
  done
  sleep "$after"
  killed_at=$(now)
  case $victim in
    fw) kill -KILL "$fw_pid" ;;
    devices) kill -KILL "$devices_pid" ;;
    drive[12])  # a drive in its own process (devices option --drive-process N)
      pid=$(sed -n "s/^drive ${victim#drive} process: pid \([0-9]*\)\$/\1/p" "$work/devices.out")
      if [[ -n $pid ]]; then kill -KILL "$pid"; else echo "hil_session: no drive ${victim#drive} process" >&2; fi ;;
    *) echo "hil_session: VFORCE_KILL must be fw@S, devices@S or driveN@S" >&2 ;;
  esac
fi
wait "$fw_pid"; fw_rc=$?
fw_end=$(now)
# After the firmware: the devices end on their duration or idle timeout; a killed firmware leaves
# them running (real time), so give them the time to react, then stop them.
if [[ ${victim:-} == fw ]]; then sleep 1; fi
for _ in $(seq 20); do kill -0 "$devices_pid" 2>/dev/null || break; sleep 0.05; done
kill -TERM "$devices_pid" 2>/dev/null
wait "$devices_pid"; devices_rc=$?
sleep 0.2
kill -TERM "$candump_pid" 2>/dev/null
wait "$candump_pid" 2>/dev/null

cp -r "$work/devices/." "$out/devices/"
mkdir -p "$out/config" && cp "$work/config/." -r "$out/config/"
cp "$work/bus.log" "$work/fw.out" "$work/devices.out" "$out/"
[[ -f $work/fw.csv ]] && cp "$work/fw.csv" "$out/"
{
  echo "fw_rc $fw_rc"
  echo "devices_rc $devices_rc"
  echo "fw_start $fw_start"
  echo "fw_end $fw_end"
  echo "killed_at ${killed_at:-none}"
} >"$out/session.txt"
cat "$out/session.txt"
rm -rf "$work"
exit 0
