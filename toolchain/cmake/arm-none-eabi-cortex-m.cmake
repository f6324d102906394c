# Cross toolchain for a bare-metal Cortex-M core, included by the core's own file
# (arm-none-eabi-cortex-m7.cmake, arm-none-eabi-cortex-m3.cmake), which sets
# VFORCE_CORTEX_M_CPU_FLAGS first: Arm's GNU toolchain with newlib (gcc-arm-none-eabi,
# libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib). Packages: toolchain/deps.sh test.
#
# No operating system and no start-up code here: the compiler checks build static libraries, and
# an executable image needs a board's vector table, reset handler and linker script
# (firmware/boards/mps2/; see the top-level CMakeLists.txt).
if(NOT VFORCE_CORTEX_M_CPU_FLAGS)
  message(FATAL_ERROR "arm-none-eabi-cortex-m.cmake is included by a core's toolchain file "
                      "(e.g. arm-none-eabi-cortex-m7.cmake), which sets VFORCE_CORTEX_M_CPU_FLAGS")
endif()
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# The firmware has no exceptions, RTTI or thread-safe statics (toolchain/cmake/poison_check.cmake
# forbids the first two in firmware/ and hal/); every function and object in its own section for
# the board link's --gc-sections.
set(CMAKE_C_FLAGS_INIT "${VFORCE_CORTEX_M_CPU_FLAGS} -ffunction-sections -fdata-sections")
# -fno-math-errno: with an FPU, sqrt is then the VSQRT instruction, not a libm call that checks for
# errno (soft-float calls newlib's sqrt either way).
set(CMAKE_CXX_FLAGS_INIT "${VFORCE_CORTEX_M_CPU_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-math-errno")
string(APPEND CMAKE_CXX_FLAGS_INIT " -ffunction-sections -fdata-sections")
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=nano.specs --specs=nosys.specs -Wl,--gc-sections")

# newlib and libstdc++ come with the compiler; Eigen (header-only) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
