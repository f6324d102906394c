# Cross toolchain: bare-metal Cortex-M7 with the double-precision FPU (STM32H7 class; QEMU's
# mps2-an500 machine), Arm's GNU toolchain with newlib (gcc-arm-none-eabi, libnewlib-arm-none-eabi,
# libstdc++-arm-none-eabi-newlib). Packages: toolchain/deps.sh test.
#
# No operating system and no start-up code here: the compiler checks build static libraries, and
# an executable image needs a board's vector table, reset handler and linker script
# (firmware/boards/<board>/; see the top-level CMakeLists.txt).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# The core: Thumb-2, FPv5 with 16 double registers (float and double in hardware), hard-float ABI.
# The firmware has no exceptions, RTTI or thread-safe statics (toolchain/cmake/poison_check.cmake
# forbids the first two in firmware/ and hal/); every function and object in its own section for
# the board link's --gc-sections.
set(VFORCE_M7_CPU_FLAGS "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb")
set(CMAKE_C_FLAGS_INIT "${VFORCE_M7_CPU_FLAGS} -ffunction-sections -fdata-sections")
# -fno-math-errno: sqrt is then the VSQRT instruction, not a libm call that checks for errno.
set(CMAKE_CXX_FLAGS_INIT "${VFORCE_M7_CPU_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-math-errno")
string(APPEND CMAKE_CXX_FLAGS_INIT " -ffunction-sections -fdata-sections")
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=nano.specs --specs=nosys.specs -Wl,--gc-sections")

# newlib and libstdc++ come with the compiler; Eigen (header-only) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
