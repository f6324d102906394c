# Cross toolchain: bare-metal Cortex-M7 with the double-precision FPU (STM32H7 class; QEMU's
# mps2-an500 machine, firmware/boards/mps2_an500/), preset m7. The rest, shared with the other
# Cortex-M cores: arm-none-eabi-cortex-m.cmake.
#
# The core: Thumb-2, FPv5 with 16 double registers (float and double in hardware), hard-float ABI.
set(VFORCE_CORTEX_M_CPU_FLAGS "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-cortex-m.cmake)
