#!/usr/bin/env bash
# Every test: the release build, then the debug build under AddressSanitizer and
# UndefinedBehaviorSanitizer; then the cross targets: firmware/ and hal/ with their tests for
# aarch64 and armhf under QEMU user mode (label cross), and the bare-metal Cortex-M7 (m7: the
# mps2-an500 board's self-test and the replay images under qemu-system-arm, labels unit and
# timing) and Cortex-M3 (m3: the same on the mps2-an385, soft-float); last the fuzz targets (label
# fuzz). Extra arguments go to every ctest (e.g. -L unit); a cross target or the fuzz stage that
# has no test they select is not an error.
set -euo pipefail
cd "$(dirname "$0")/.."
bash toolchain/deps.sh test
for preset in release debug; do
  echo "== ${preset}: configure, build, test"
  cmake --preset "$preset" -DVFORCE_BUILD_TESTS=ON >/dev/null
  cmake --build --preset "$preset"
  ctest --preset "$preset" -j "$(nproc)" "$@"
done
cross_args=("$@")
((${#cross_args[@]} == 0)) || cross_args+=(--no-tests=ignore)
# aarch64 and armhf under QEMU user mode; then the bare-metal boards m7 and m3 under
# qemu-system-arm, whose images embed the paper-robust run recorded by the release build's
# vforce-record (built above).
for preset in aarch64 armhf m7 m3; do
  echo "== ${preset}: configure, build, test under QEMU"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset"
  ctest --preset "$preset" -j "$(nproc)" "${cross_args[@]}"
done
# The fuzz targets (clang-14's libFuzzer, ASan, UBSan), each a few seconds over its seeds, label
# fuzz (longer campaigns: toolchain/fuzz.sh).
echo "== fuzz: configure, build, fuzz each input path briefly"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
ctest --preset fuzz -L fuzz -j "$(nproc)" "${cross_args[@]}"
