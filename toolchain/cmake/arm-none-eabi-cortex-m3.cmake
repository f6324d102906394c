# Cross toolchain: bare-metal Cortex-M3, which has no FPU (STM32F1/F2 class; QEMU's mps2-an385
# machine, firmware/boards/mps2_an385/), preset m3. The rest, shared with the other Cortex-M
# cores: arm-none-eabi-cortex-m.cmake.
#
# The core: Thumb-2 (Armv7-M), soft-float: float and double arithmetic are libgcc's routines
# (__aeabi_fadd, __aeabi_dmul, …) and sqrt is newlib's; newlib and libstdc++ from the
# thumb/v7-m/nofp multilib (arm-none-eabi-gcc -print-multi-lib).
set(VFORCE_CORTEX_M_CPU_FLAGS "-mcpu=cortex-m3 -mfloat-abi=soft -mthumb")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-cortex-m.cmake)
