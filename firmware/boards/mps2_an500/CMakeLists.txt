# QEMU's mps2-an500 board: the Cortex-M7 with FPv5-D16 (float and double in hardware), as on an
# STM32H7 (toolchain/cmake/arm-none-eabi-cortex-m7.cmake, preset m7). What is shared with the
# other MPS2 boards, and the images and tests this makes: firmware/boards/mps2/CMakeLists.txt.
#
# Budgets (firmware/README.md, "Fixed cost and the M7 and M3 boards"), an STM32H7's:
# - 20,000 instructions a control step are 42 µs on a 480 MHz STM32H7 even at one instruction per
#   cycle: 4 % of the 1 ms period; the step's stack 2,048 bytes;
# - its smallest flash sector is 128 KiB and its DTCM RAM 128 KiB: the firmware must fit half of
#   each.
# paper (the printed R acting every step) too, for the counts.
vforce_mps2_board(
  MACHINE mps2-an500
  CPU cortex-m7
  PREFIX vforce-mps2
  SCENARIOS paper-robust paper
  STEP_INSTRUCTION_BUDGET 20000
  STEP_STACK_BUDGET_BYTES 2048
  FLASH_BUDGET_BYTES 65536
  RAM_BUDGET_BYTES 65536
  # Fixed point (Q23.40 in int64) on a 32-bit core: measured 383,413 instructions and 2,736 B of
  # stack a step (paper-robust; paper 390,051) and 79,976 B of flash, about 10 % above.
  SCALAR_BUDGETS fixed 430000 3072 90112)

# The comparison can fail: the same float image with fused multiply-adds (GCC's default on Arm,
# where the FPU has VFMA) must report torques that differ from the host's.
vforce_mps2_replay_image(vforce-mps2-replay-float-fused SCALAR float SCENARIO paper-robust)
target_compile_options(vforce-mps2-replay-float-fused PRIVATE -ffp-contract=fast)
vforce_mps2_add_test(NAME vforce-mps2-replay-float-fused IMAGE vforce-mps2-replay-float-fused
  LABELS timing)
set_tests_properties(vforce-mps2-replay-float-fused PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL torques differ from the host's")
