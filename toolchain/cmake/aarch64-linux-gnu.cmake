# Cross toolchain: a 64-bit Arm Linux board with SocketCAN (Debian's g++-aarch64-linux-gnu).
# The target's tests run on this machine through QEMU user mode (qemu-user-static), which ctest
# and gtest_discover_tests use via CMAKE_CROSSCOMPILING_EMULATOR. Packages: toolchain/deps.sh test.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# Libraries and headers only from the target's sysroot; programs from the host. Packages BOTH:
# Eigen (header-only) is found through the host's Eigen3Config.cmake.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# No binfmt_misc here: a target binary runs only through qemu, with the sysroot's loader and libs.
set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/qemu-aarch64-static -L /usr/aarch64-linux-gnu)

# Eigen's NEON kernels multiply-add through the fused vfmaq_f64 whenever __ARM_FEATURE_FMA is
# defined (every ARMv8 core), and -ffp-contract=off does not reach an intrinsic: the torques then
# differ from the host's by about an ulp. Without the macro Eigen uses vmlaq_f64, which GCC's
# arm_neon.h writes as a separate multiply and add, so every product is rounded as on the host.
set(CMAKE_CXX_FLAGS_INIT "-U__ARM_FEATURE_FMA")
