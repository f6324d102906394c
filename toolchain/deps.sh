#!/usr/bin/env bash
# Installs the Debian packages a job needs, and only those that are missing (idempotent: prints
# nothing and touches nothing when all are there). Usage: toolchain/deps.sh main|test
set -euo pipefail

main_packages=(g++ cmake ninja-build libeigen3-dev libyaml-cpp-dev gnuplot-nox
  jq)  # jq: the README's quoted commands read compare.json with it
test_packages=("${main_packages[@]}" libgtest-dev libgmock-dev liborocos-kdl-dev libbenchmark-dev
  qemu-system-x86 qemu-system-data busybox-static can-utils cpio kmod xz-utils
  tshark  # tshark: the independent CANopen decoder of the HIL candump logs (tests/hil/candump_check.cpp)
  valgrind  # callgrind: the host's instructions per control step (tests/timing/)
  libgmp-dev  # GMP's exact rationals: the reference of fixed::Q's arithmetic (tests/firmware/test_q.cpp)
  clang-14 libclang-rt-14-dev  # libFuzzer and the sanitizers' runtimes: the preset fuzz (tests/fuzz/)
  systemd iproute2  # systemd-analyze verify of vforce-fw's unit, and the ip its ExecStartPre= runs
  # The cross targets (presets aarch64, armhf, m7): the cross compilers, newlib and libstdc++ for
  # the bare-metal Cortex-M7, QEMU user mode (runs the Linux targets' tests under ctest) and the
  # system emulator for the Cortex-M boards. googletest: the sources the cross builds compile.
  g++-aarch64-linux-gnu g++-arm-linux-gnueabihf gcc-arm-none-eabi libnewlib-arm-none-eabi
  libstdc++-arm-none-eabi-newlib qemu-user-static qemu-system-arm googletest)

case "${1:-}" in
  main) wanted=("${main_packages[@]}") ;;
  test) wanted=("${test_packages[@]}") ;;
  *) echo "usage: $0 main|test" >&2; exit 2 ;;
esac

missing=()
for package in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$package" 2>/dev/null || true)
  [[ $status == installed ]] || missing+=("$package")
done
((${#missing[@]} == 0)) && exit 0

echo "deps: installing ${missing[*]}" >&2
as_root=()
if ((EUID != 0)); then
  command -v sudo >/dev/null || { echo "deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  as_root=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
