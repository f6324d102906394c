# Cross toolchain: a 32-bit Arm Linux board, hard-float ABI (Debian armhf: ARMv7-A, Thumb-2,
# VFPv3-D16; g++-arm-linux-gnueabihf). The target's tests run on this machine through QEMU user
# mode, as for aarch64-linux-gnu.cmake. Packages: toolchain/deps.sh test.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR armv7l)

set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)

set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/qemu-arm-static -L /usr/arm-linux-gnueabihf)

# GCC notes every by-value aggregate whose argument passing changed in GCC 7.1 (-Wpsabi): it
# matters only when linking against code built by an older GCC, which nothing here is.
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")
