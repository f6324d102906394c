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

# The tests that need only firmware/ and hal/ (and GoogleTest), level unit: built for every target
# with tests. In a cross build they are the only ones, and each also carries label cross (the
# directory's label; its test presets run that label).
if(CMAKE_CROSSCOMPILING)
  set_property(DIRECTORY PROPERTY LABELS cross)
endif()
function(vforce_add_target_test_suite name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vforce::firmware GTest::gtest GTest::gtest_main vforce_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

vforce_add_target_test_suite(vforce_firmware_tests
  unit/test_adaptive_controller.cpp
  unit/test_fixed_cost_math.cpp
  unit/test_image_trajectory.cpp
  canopen/test_canopen_codec.cpp)

vforce_add_target_test_suite(vforce_bus_budget_tests can/test_bus_budget.cpp)
if(TARGET vforce-busload)
  # A cross build runs the tool through the emulator, as its tests.
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " busload_emulator)
  string(STRIP "${busload_emulator} $<TARGET_FILE:vforce-busload>" busload_command)
  target_compile_definitions(vforce_bus_budget_tests PRIVATE VFORCE_BUSLOAD_EXE="${busload_command}")
  add_dependencies(vforce_bus_budget_tests vforce-busload)
endif()

# The CAN transports: one conformance suite against the virtual bus and SocketCAN.
add_subdirectory(can)

# Everything else needs the host simulator (and Orocos KDL): the host builds only.
if(NOT TARGET vforce::host_sim)
  return()
endif()
find_package(orocos_kdl REQUIRED)  # an independent dynamics oracle, tests only

# One executable per level; every test case is registered with ctest and carries its level.
function(vforce_add_test_suite name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vforce::host_sim GTest::gtest GTest::gtest_main vforce_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

vforce_add_test_suite(vforce_unit_tests unit
  unit/test_arm_dynamics.cpp
  unit/test_plant.cpp
  unit/test_camera.cpp
  unit/test_sensors.cpp
  unit/test_scenario.cpp
  unit/test_weight_blob.cpp
  unit/test_weight_fit.cpp)
target_include_directories(vforce_unit_tests SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(vforce_unit_tests PRIVATE ${orocos_kdl_LIBRARIES})
target_compile_definitions(vforce_unit_tests PRIVATE
  VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

vforce_add_test_suite(vforce_sim_tests sim
  sim/test_can_devices.cpp
  sim/test_cli.cpp
  sim/test_closed_loop.cpp
  sim/test_law_comparison.cpp
  sim/test_law_signs.cpp
  sim/test_learning.cpp
  sim/test_learning_sweeps.cpp
  sim/test_figures.cpp
  sim/test_sweep.cpp
  sim/test_timeseries_columns.cpp)
target_compile_definitions(vforce_sim_tests PRIVATE
  VFORCE_SIM_EXE="$<TARGET_FILE:vforce-sim>"
  VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}"
  VFORCE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(vforce_sim_tests vforce-sim)

# The scenario over CANopen in one process (the firmware's cycle and the simulated devices on the
# virtual bus): bounds, trajectory, reproducibility, the tshark check of its traffic, frame loss,
# malformed frames, and the fault table.
vforce_add_test_suite(vforce_can_run_tests sim sim/test_can_run.cpp)
target_compile_definitions(vforce_can_run_tests PRIVATE
  VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}"
  VFORCE_CANDUMP_CHECK_EXE="$<TARGET_FILE:vforce-candump-check>")
add_dependencies(vforce_can_run_tests vforce-candump-check)
if(TARGET vforce-fw)
  vforce_add_test_suite(vforce_fw_cli_tests sim sim/test_fw_cli.cpp)
  target_compile_definitions(vforce_fw_cli_tests PRIVATE
    VFORCE_FW_EXE="$<TARGET_FILE:vforce-fw>"
    VFORCE_TEST_PATH_CSV="${CMAKE_CURRENT_SOURCE_DIR}/fixtures/image_path.csv")
  add_dependencies(vforce_fw_cli_tests vforce-fw)
endif()

# The build-time poison check must itself be able to fail.
add_test(NAME firmware_poison_check_rejects_forbidden_identifiers
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/poisoned_firmware
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake)
set_tests_properties(firmware_poison_check_rejects_forbidden_identifiers PROPERTIES
  PASS_REGULAR_EXPRESSION "heap_user.hpp:3: new" LABELS unit)
add_test(NAME firmware_poison_check_passes_firmware
  COMMAND ${CMAKE_COMMAND} "-DROOT=${VFORCE_POISON_ROOTS}"
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake)
set_tests_properties(firmware_poison_check_passes_firmware PROPERTIES LABELS unit)

# The layering check (every include points down) must itself be able to fail: a fixture tree with
# a HAL header that includes the simulator and a controller header that includes the set-up.
add_test(NAME layering_check_rejects_upward_includes
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/upward_includes
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/layering_check.cmake)
set_tests_properties(layering_check_rejects_upward_includes PROPERTIES
  PASS_REGULAR_EXPRESSION "uses_the_simulator.hpp \\(level 0, hal\\) includes vforce/sim/plant.hpp.*reads_a_scenario.hpp \\(level 1, firmware/include\\) includes vforce/setup/scenario.hpp"
  LABELS unit)
add_test(NAME layering_check_passes_the_tree
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/layering_check.cmake)
set_tests_properties(layering_check_passes_the_tree PROPERTIES LABELS unit)

# The controller's no-heap claim, in its own executable: it replaces the global allocator.
vforce_add_test_suite(vforce_alloc_tests unit alloc/test_no_allocation.cpp)
target_link_libraries(vforce_alloc_tests PRIVATE vforce_counting_heap)
target_compile_definitions(vforce_alloc_tests PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

# The paper-robust run recorded for replay (vforce-record), the replay's tests, and the timing
# tests (callgrind's instruction counts per step, the simulated clock, bit-reproducibility).
add_subdirectory(replay)
add_subdirectory(timing)

# Benchmarks (Google Benchmark): a separate executable, not a test. Speed is measured, never asserted.
add_subdirectory(benchmarks)

# The CANopen building blocks of the HAL.
vforce_add_test_suite(vforce_canopen_tests unit
  canopen/test_virtual_drive.cpp
  canopen/test_eds.cpp
  canopen/test_virtual_sensors.cpp
  canopen/test_rig_master.cpp)
target_compile_definitions(vforce_canopen_tests PRIVATE VFORCE_EDS_DIR="${PROJECT_SOURCE_DIR}/host_sim/eds")

# HIL level: the independent CANopen check of the candump logs (tshark), and its own unit tests.
add_subdirectory(hil)

# HIL level: real SocketCAN (vcan0) under Debian's kernel in QEMU (toolchain/vm/). The image is
# built (and its kernel downloaded with apt-get) once, into build/vm/, shared by both presets.
# Serial: the emulated machine wants both cores.
add_test(NAME hil_vm_image
  COMMAND bash ${PROJECT_SOURCE_DIR}/toolchain/vm/build-image.sh ${PROJECT_SOURCE_DIR}/build/vm)
set_tests_properties(hil_vm_image PROPERTIES LABELS hil TIMEOUT 900 FIXTURES_SETUP vforce_vm_image RUN_SERIAL TRUE)
add_test(NAME hil_vm_smoke COMMAND bash ${PROJECT_SOURCE_DIR}/tests/hil/vm_smoke.sh)
set_tests_properties(hil_vm_smoke PROPERTIES LABELS hil TIMEOUT 180 FIXTURES_REQUIRED vforce_vm_image RUN_SERIAL TRUE)
if(TARGET vforce_can_conformance)
  add_test(NAME hil_can_conformance_socketcan
    COMMAND bash ${PROJECT_SOURCE_DIR}/toolchain/vm/run-in-vm.sh --timeout 600 --env VFORCE_VCAN=vcan0
            -- $<TARGET_FILE:vforce_can_conformance>)
  # Every SocketCAN case must run (none skipped) and pass.
  set_tests_properties(hil_can_conformance_socketcan PROPERTIES LABELS hil TIMEOUT 900
    FIXTURES_REQUIRED vforce_vm_image RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "\\[  PASSED  \\] [0-9]+ tests"
    FAIL_REGULAR_EXPRESSION "SKIPPED|FAILED")
endif()
