# GoogleTest: the host's; for a cross target, built from its sources (Debian package googletest)
# with the cross compiler. A cross build's test executables run under CMAKE_CROSSCOMPILING_EMULATOR
# (QEMU user mode, see toolchain/cmake/), for test discovery and for ctest alike.
if(CMAKE_CROSSCOMPILING)
  set(VFORCE_GOOGLETEST_SOURCE_DIR /usr/src/googletest CACHE PATH "GoogleTest sources for cross builds")
  set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  add_subdirectory(${VFORCE_GOOGLETEST_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/googletest
                   EXCLUDE_FROM_ALL SYSTEM)
  # GCC 12 at -O3 reports false overlaps inside std::string's operator+ (GCC PR 105329), as in
  # toolchain/cmake/VforceWarnings.cmake.
  target_compile_options(gtest PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
else()
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

# A heap that counts its calls, for the tests that prove code does not allocate.
add_library(vforce_counting_heap OBJECT support/counting_heap.cpp)
target_include_directories(vforce_counting_heap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vforce_counting_heap PRIVATE vforce_warnings)

# The test executables: GoogleTest cases linked to the room under test (and what it builds on),
# every case registered with ctest under its level, the executable's label (unit, sim, hil,
# timing). Sources include the shared helpers from here ("support/...").
set(VFORCE_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR})
function(vforce_add_gtest_executable name label library)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${library} GTest::gtest GTest::gtest_main vforce_warnings)
  target_include_directories(${name} PRIVATE ${VFORCE_TESTS_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()
# Needs only firmware/ and hal/, level unit: builds for every target with tests.
function(vforce_add_target_test_suite name)
  vforce_add_gtest_executable(${name} unit vforce::firmware ${ARGN})
endfunction()
# Needs the host simulator (host builds only).
function(vforce_add_test_suite name label)
  vforce_add_gtest_executable(${name} ${label} vforce::host_sim ${ARGN})
endfunction()

# One folder per room of the source tree (tests/README.md). The controller core's and the HAL's
# tests that need only firmware/ and hal/ build for every target with tests; in a cross build they
# are the only ones, and each also carries label cross (this directory's label, inherited by its
# subdirectories; the cross test presets run that label). Their tests that need the host
# simulator are in the same folders, built on the host only.
if(CMAKE_CROSSCOMPILING)
  set_property(DIRECTORY PROPERTY LABELS cross)
endif()
add_subdirectory(firmware)
add_subdirectory(hal)

# A Linux cross build's vforce-fw in the loop: under QEMU user mode in the VM with vcan0, driving
# the host build's simulated devices; its bus and torques must be the native firmware's. aarch64
# only: a run costs about 3 minutes of emulation; armhf's has not been tried.
if(CMAKE_CROSSCOMPILING AND TARGET vforce-fw AND VFORCE_HOST_BUILD_DIR AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  list(GET CMAKE_CROSSCOMPILING_EMULATOR 0 qemu)
  list(GET CMAKE_CROSSCOMPILING_EMULATOR 2 ld_prefix)
  add_test(NAME hil_cross_fw_lockstep_is_the_native_run
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hil/cross_fw_hil.sh ${VFORCE_HOST_BUILD_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil
            $<TARGET_FILE:vforce-fw> ${qemu} ${ld_prefix})
  set_tests_properties(hil_cross_fw_lockstep_is_the_native_run PROPERTIES LABELS hil TIMEOUT 1500 RUN_SERIAL TRUE)
endif()

# Everything else needs the host simulator: the host builds only.
if(NOT TARGET vforce::host_sim)
  return()
endif()
add_subdirectory(model)
add_subdirectory(setup)
add_subdirectory(host_sim)

# The paper-robust run recorded for replay (vforce-record), the replay's tests, and the timing
# tests (callgrind's instruction counts per step, the simulated clock, bit-reproducibility).
add_subdirectory(replay)
add_subdirectory(timing)

# Benchmarks (Google Benchmark): a separate executable, not a test. Speed is measured, never asserted.
add_subdirectory(benchmarks)

# HIL level: the independent tshark check of the candump logs and its own tests, the host-in-the-
# loop runs on vcan0, and the QEMU VM they run in.
add_subdirectory(hil)
