# QEMU's mps2-an385 board: the Cortex-M3, which has no FPU (preset m3, toolchain file
# toolchain/cmake/arm-none-eabi-cortex-m3.cmake): float and double are soft-float, libgcc's
# routines. What is shared with the other MPS2 boards, and the images and tests this makes:
# firmware/boards/mps2/CMakeLists.txt.
#
# Budgets (firmware/README.md, "Fixed cost and the M7 and M3 boards"): regression bounds, each the
# largest figure measured on this board (QEMU 7.2, GCC 12.2, paper-robust; double's in each case)
# with about 10 % headroom; float has more under the same bound.
# - Instructions a control step: 608,202 measured (double's largest step; float's 403,626) + 10 %.
#   This is no real-time budget: about nine tenths of the step are libgcc's soft-float routines,
#   and 608,202 instructions take 5 ms on a 120 MHz Cortex-M3 even at one instruction per cycle,
#   five control periods.
# - The step's stack: 2,180 bytes measured (float's 1,144) + 10 %, over the M7's 2,048: double
#   values live in core register pairs here, and more of them spill.
# - Flash: 66,644 bytes measured (float's 57,248) + 10 %, over the M7's 64 KiB: the soft-float
#   routines and newlib's sqrt.
# - RAM: 59,304 bytes measured (float's 30,344): the M7's 64 KiB still leave 10 %.
# paper-robust only: the CI time (the M7 counts paper as well).
vforce_mps2_board(
  MACHINE mps2-an385
  CPU cortex-m3
  PREFIX vforce-mps2-an385
  SCENARIOS paper-robust
  SOFT_FLOAT_SCALARS float double
  STEP_INSTRUCTION_BUDGET 670000
  STEP_STACK_BUDGET_BYTES 2400
  FLASH_BUDGET_BYTES 73728
  RAM_BUDGET_BYTES 65536
  # Fixed point (Q23.40 in int64): measured 380,105 instructions and 2,720 B of stack a step
  # (paper-robust) and 82,388 B of flash, about 10 % above.
  SCALAR_BUDGETS fixed 420000 3072 90112)
