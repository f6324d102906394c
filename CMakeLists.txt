cmake_minimum_required(VERSION 3.25)
project(vforce VERSION 0.1.0 LANGUAGES CXX)

# The controller (firmware/) and hal/ build for every target; the host simulator only where the
# host libraries exist (yaml-cpp: the host); the tests wherever GoogleTest runs (not on the
# bare-metal boards; on the Linux cross targets those that need only firmware/ and hal/, under
# QEMU user mode). Toolchains and presets: toolchain/cmake/, CMakePresets.json.
option(VFORCE_BUILD_HOST_SIM "Build the host simulator (needs yaml-cpp)" ON)
option(VFORCE_BUILD_TESTS "Build the tests (needs GoogleTest; with the host simulator also Orocos KDL)" ON)
option(VFORCE_FUZZ "Build only the libFuzzer targets (tests/fuzz/) and what they need (clang, preset fuzz)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# No fused multiply-add contraction (GCC's default for C++ on Arm): every target then rounds every
# product and sum alike, and the boards' float and double torques equal the host's bit for bit
# (the replay tests check it).
add_compile_options(-ffp-contract=off)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/toolchain/cmake)
include(VforceWarnings)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# The rooms, bottom up; every include points down (toolchain/cmake/layering_check.cmake checks it):
# hal/ (device interfaces, CAN, CANopen), firmware/ (the controller core, its task and the boards),
# host_sim/ on top (the two-link model, the scenario set-up, then the simulator itself).
add_custom_target(vforce_layering ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/toolchain/cmake/layering_check.cmake
  COMMENT "Checking that every include points down"
  VERBATIM)
set(VFORCE_SCENARIO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/host_sim/scenarios CACHE PATH "Bundled scenario files")
# The fuzz build: every library instrumented for coverage and the sanitizers, then only the rooms
# the fuzz targets read from.
if(VFORCE_FUZZ)
  include(VforceFuzz)
  add_subdirectory(hal)
  add_subdirectory(firmware)
  add_subdirectory(host_sim/model)
  add_subdirectory(host_sim/setup)
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(hal)
add_subdirectory(firmware)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(firmware/boards/linux)
endif()
if(VFORCE_BUILD_HOST_SIM)
  add_subdirectory(host_sim/model)
  add_subdirectory(host_sim/setup)
  add_subdirectory(host_sim)
endif()
# Bare metal (CMAKE_SYSTEM_NAME Generic, presets m7 and m3): firmware/'s compile check and the
# QEMU MPS2 board of the toolchain's core under qemu-system-arm: firmware/boards/mps2/ (what the
# boards share: start-up code, linker script, semihosting, the self-test and replay images) and
# the board's own folder, mps2_an500 for the Cortex-M7 with its FPU, mps2_an385 for the Cortex-M3
# without one; their images are tested under ctest there.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  enable_testing()
  add_subdirectory(firmware/boards/mps2)
  if(" ${CMAKE_CXX_FLAGS} " MATCHES " -mcpu=cortex-m7 ")
    add_subdirectory(firmware/boards/mps2_an500)
  elseif(" ${CMAKE_CXX_FLAGS} " MATCHES " -mcpu=cortex-m3 ")
    add_subdirectory(firmware/boards/mps2_an385)
  else()
    message(FATAL_ERROR "no MPS2 board for the core of the compiler flags ${CMAKE_CXX_FLAGS} "
                        "(toolchain/cmake/arm-none-eabi-cortex-m7.cmake or -m3.cmake)")
  endif()
endif()
if(VFORCE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
