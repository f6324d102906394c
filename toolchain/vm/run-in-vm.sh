#!/usr/bin/env bash
# Runs one host command against a real SocketCAN vcan0, under Debian's kernel in QEMU (TCG).
#
# Usage: toolchain/vm/run-in-vm.sh [options] -- COMMAND [ARGS...]
#   --timeout S          kill the VM after S seconds (default 300): a hung guest fails, CI goes on
#   --out DIR            results folder, writable from the command at the same absolute path
#                        (created if missing; default: a temporary folder, removed afterwards).
#                        Its path is also in $VFORCE_VM_OUT.
#   --env NAME=VALUE     export NAME to the command (repeatable); the command gets a clean
#                        environment otherwise (PATH, HOME=/tmp, TERM=dumb, VFORCE_VM=1,
#                        VFORCE_VM_OUT)
#   --image-dir DIR      where the image is built and cached (default: <repo>/build/vm)
#   --native-if-possible when this host already has a vcan0, run COMMAND here, without the VM
#   --verbose            print the guest's console (init messages, timing) to stderr
#
# Why a VM: the kernel of the machines we build and test on has no CAN at all, and there is no
# /dev/kvm. The guest boots Debian's kernel with an initramfs (toolchain/vm/build-image.sh) that
# brings up vcan0 (MTU 72: CAN FD capable), mounts the host's / read-only over virtio-9p at
# /host, binds its own /proc /sys /dev and a tmpfs /tmp into it, and runs COMMAND with
# `chroot /host`: any host binary (built against the host's libraries) runs unchanged, on the
# guest's kernel. The host's / is read-only in there, except the --out folder, mounted writable at
# its own path, and /tmp: the host's /tmp under a tmpfs overlay (host files visible, writes stay in
# the guest and vanish with it).
#
# Output: the command's stdout and stderr come out on this script's stdout and stderr (through
# the guest's serial ports ttyS1 and ttyS2, as they are written). stdin is /dev/null.
# Exit status: the command's own; 124 when the timeout struck; 125 when the VM itself failed
# (image, QEMU, guest set-up); the message says which.
set -euo pipefail

me='run-in-vm'
die() { echo "$me: error: $*" >&2; exit 125; }
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}" >&2; exit "${1:-125}"; }

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
timeout_s=300
out=""
image_dir="$repo/build/vm"
native_if_possible=0
verbose=0
envs=()
while (($#)); do
  case $1 in
    --timeout) [[ ${2:-} =~ ^[0-9]+$ && $2 -gt 0 ]] || die "--timeout needs a whole number of seconds > 0"
      timeout_s=$2; shift 2 ;;
    --out) [[ -n ${2:-} ]] || die "--out needs a folder"; out=$2; shift 2 ;;
    --env) [[ ${2:-} =~ ^[A-Za-z_][A-Za-z0-9_]*= ]] || die "--env needs NAME=VALUE, got '${2:-}'"
      envs+=("$2"); shift 2 ;;
    --image-dir) [[ -n ${2:-} ]] || die "--image-dir needs a folder"; image_dir=$2; shift 2 ;;
    --native-if-possible) native_if_possible=1; shift ;;
    --verbose) verbose=1; shift ;;
    -h|--help) usage 0 ;;
    --) shift; break ;;
    *) echo "$me: unknown option '$1' (the command goes after --)" >&2; usage ;;
  esac
done
(($#)) || { echo "$me: no command given" >&2; usage; }

# --- results folder -----------------------------------------------------------------------------
remove_out=0
if [[ -z $out ]]; then
  out=$(mktemp -d "${TMPDIR:-/tmp}/vforce-vm-out.XXXXXX")
  remove_out=1
else
  mkdir -p "$out" || die "cannot create --out $out"
fi
out=$(cd "$out" && pwd -P)
# It is mounted over /host$out in the guest: it must not be the root or a guest-side mount point.
case $out in
  /|/proc|/proc/*|/sys|/sys/*|/dev|/dev/*|/tmp) die "--out $out cannot be shared into the guest" ;;
esac
cwd=$(pwd -P)

# --- native path: this host has SocketCAN itself ------------------------------------------------
if ((native_if_possible)) && ip link show vcan0 >/dev/null 2>&1; then
  ((verbose)) && echo "$me: vcan0 exists on this host: running natively" >&2
  status=0
  env VFORCE_VM=0 VFORCE_VM_OUT="$out" "${envs[@]}" timeout -k 5 "$timeout_s" "$@" </dev/null || status=$?
  ((remove_out)) && rm -rf "$out"
  ((status != 124)) || echo "$me: error: the command timed out after $timeout_s s (native run)" >&2
  exit "$status"
fi

# --- the VM ---------------------------------------------------------------------------------------
qemu=$(command -v qemu-system-x86_64) || die "qemu-system-x86_64 not found: install the Debian package qemu-system-x86"
bios=/usr/share/qemu/qboot.rom
[[ -r $bios ]] || die "$bios not found: install the Debian package qemu-system-data"
image=$(bash "$repo/toolchain/vm/build-image.sh" "$image_dir" | tail -n 1) || die "building the VM image failed (see above)"
[[ -r $image/kernel && -r $image/initrd.cpio.gz ]] || die "build-image.sh gave no usable image ('$image')"

run=$(mktemp -d "${TMPDIR:-/tmp}/vforce-vm-run.XXXXXX")
ctl="$run/ctl"
mkdir "$ctl"
qemu_pid="" readers=()
# shellcheck disable=SC2317  # (called by the EXIT trap)
cleanup() {
  local pid
  [[ -z $qemu_pid ]] || { kill -KILL "$qemu_pid"; wait "$qemu_pid"; } 2>/dev/null || true
  for pid in "${readers[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$run"
  ((remove_out == 0)) || rm -rf "$out"
}
trap cleanup EXIT
trap 'echo "$me: interrupted" >&2; exit 130' INT TERM HUP

# Single-quote for the guest's sh: ' becomes '\''.
sq() { local s=${1//\'/\'\\\'\'}; printf "'%s'" "$s"; }
{
  echo "VM_OUT=$(sq "$out")"
} >"$ctl/config"
{
  echo "export VFORCE_VM=1 VFORCE_VM_OUT=$(sq "$out")"
  for assignment in "${envs[@]}"; do echo "export $(sq "$assignment")"; done
  echo "cd $(sq "$cwd") 2>/dev/null || { echo $(sq "$me: cannot enter the working folder $cwd in the guest") >&2; exit 125; }"
  printf 'exec'
  for word in "$@"; do printf ' %s' "$(sq "$word")"; done
  printf '\n'
} >"$ctl/run.sh"

# The command's stdout and stderr leave the guest through serial ports into FIFOs; a reader copies
# each to ours as it arrives.
mkfifo "$run/stdout" "$run/stderr"
: >"$run/console.log"  # (exists even if QEMU never starts)
cat "$run/stdout" &
readers+=($!)
cat "$run/stderr" >&2 &
readers+=($!)

start=$(date +%s.%N)
# Flags (chosen after trials on this kind of 2-core machine without KVM):
#  -machine pc + qboot: the quickest firmware; microvm hung in TSC calibration in half the boots.
#  -accel tcg,thread=single: multi-threaded TCG on a 2-core host costs more in cross-vCPU wake-ups.
#  tsc=reliable keeps the TSC clocksource; cryptomgr.notests skips the crypto self-tests.
#  panic=-1 + -no-reboot: a guest that panics (e.g. init died) ends QEMU instead of hanging.
#  hostroot: the host's / read-only; multidevs=remap keeps inode numbers unique across host mounts.
# shellcheck disable=SC2054  # (the commas are QEMU's)
qemu_args=(
  -machine pc -accel tcg,thread=single -cpu max -smp 2 -m 1024
  -nodefaults -display none -no-reboot -bios "$bios"
  -kernel "$image/kernel" -initrd "$image/initrd.cpio.gz"
  -append 'console=ttyS0 quiet loglevel=1 cryptomgr.notests tsc=reliable panic=-1'
  -serial "file:$run/console.log" -serial "file:$run/stdout" -serial "file:$run/stderr"
  -fsdev local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap
  -device virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot
  -fsdev "local,id=ctl,path=$ctl,security_model=none"
  -device virtio-9p-pci,fsdev=ctl,mount_tag=ctl
  -fsdev "local,id=out,path=$out,security_model=none"
  -device virtio-9p-pci,fsdev=out,mount_tag=out
)
# QEMU's option parser splits -fsdev values at commas: a comma in a path would break them.
[[ $ctl != *,* && $out != *,* ]] || die "paths with a comma cannot be shared by QEMU: $out, $ctl"

# In the background + wait, so that a TERM from ctest runs the trap (which kills QEMU) at once;
# --pdeathsig: should this script be killed outright (SIGKILL), QEMU does not outlive it.
setpriv --pdeathsig KILL -- "$qemu" "${qemu_args[@]}" </dev/null >"$run/qemu.log" 2>&1 &
qemu_pid=$!
timed_out=0
now_ms() { local t=${EPOCHREALTIME/[.,]/}; echo $((t / 1000)); }
deadline=$(($(now_ms) + timeout_s * 1000))
while kill -0 "$qemu_pid" 2>/dev/null; do
  if (($(now_ms) >= deadline)); then
    timed_out=1
    kill -KILL "$qemu_pid" 2>/dev/null || true
    break
  fi
  sleep 0.1
done
qemu_status=0
{ wait "$qemu_pid"; } 2>/dev/null || qemu_status=$?  # (no "Killed" job notice)
qemu_pid=""
elapsed=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.2f", e - s }')

# The readers end when QEMU closes the FIFOs. If QEMU died before opening one, its reader still
# waits in open(): a non-blocking open for writing releases it (and fails harmlessly when the
# reader is already gone).
for fifo in "$run/stdout" "$run/stderr"; do
  dd if=/dev/null of="$fifo" oflag=nonblock conv=notrunc status=none 2>/dev/null || true
done
for pid in "${readers[@]}"; do wait "$pid" 2>/dev/null || true; done
readers=()

show_console() {
  echo "$me: --- guest console ---" >&2
  tr -d '\r' <"$run/console.log" >&2 || true
  if [[ -s $run/qemu.log ]]; then echo "$me: --- qemu ---" >&2; cat "$run/qemu.log" >&2; fi
  echo "$me: ---" >&2
}
((verbose)) && { show_console; echo "$me: VM ran for $elapsed s" >&2; }

if ((timed_out)); then
  ((verbose)) || show_console
  echo "$me: error: timed out after $timeout_s s (the guest or the command hung); QEMU killed" >&2
  exit 124
fi
status=$(LC_ALL=C grep -ao 'VFORCE_VM_EXIT=[0-9]*' "$run/console.log" | tail -n 1 | cut -d= -f2 || true)
if [[ -z $status && -s $ctl/exit ]]; then
  status=$(tr -dc '0-9' <"$ctl/exit")  # the marker was lost, the file on the share was not
fi
if [[ -z $status ]]; then
  ((verbose)) || show_console
  die "the guest did not report an exit status (QEMU exited with $qemu_status after $elapsed s)"
fi
if ((status == 125)) && LC_ALL=C grep -aq '^vforce-vm: error: ' "$run/console.log"; then
  ((verbose)) || show_console  # the guest's set-up failed: show why
fi
exit "$status"
