# vforce-candump-check: decodes a `candump -L` log of a HIL run with tshark's CANopen dissector
# (Debian package tshark, installed by toolchain/deps.sh test) and checks the rig's session; usable
# from a shell script after a VM run (see its --help).
add_executable(vforce-candump-check candump_check.cpp candump_options.cpp candump_tshark.cpp candump_checks.cpp)
target_link_libraries(vforce-candump-check PRIVATE vforce::hal vforce_warnings)

# The checker must pass a good session and fail each kind of bad one: synthetic candump logs,
# decoded by the real tshark (missing tshark fails these tests, it does not skip them).
add_executable(vforce_candump_check_tests test_candump_check.cpp)
target_link_libraries(vforce_candump_check_tests PRIVATE GTest::gtest GTest::gtest_main vforce_warnings)
target_compile_definitions(vforce_candump_check_tests PRIVATE
  VFORCE_CANDUMP_CHECK_EXE="$<TARGET_FILE:vforce-candump-check>")
add_dependencies(vforce_candump_check_tests vforce-candump-check)
gtest_discover_tests(vforce_candump_check_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# A launcher that opens the CAN socket for a firmware that cannot (under QEMU user mode).
if(TARGET vforce::hal_linux)
  add_executable(vforce-can-socket can_socket_launch.cpp)
  target_link_libraries(vforce-can-socket PRIVATE vforce::hal_linux vforce_warnings)
endif()

# Host-in-the-loop on a real vcan0: vforce-fw, `vforce-sim devices` and candump as separate
# processes in the QEMU guest (or natively where the host has vcan0), paper-robust in lockstep and
# the fault table's rows over vcan. Serial: the emulated machine wants both cores.
if(TARGET vforce-fw)
  add_executable(vforce_hil_tests test_hil_vcan.cpp)
  target_link_libraries(vforce_hil_tests PRIVATE vforce::host_sim GTest::gtest GTest::gtest_main vforce_warnings)
  target_compile_definitions(vforce_hil_tests PRIVATE
    VFORCE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VFORCE_BINARY_DIR="${PROJECT_BINARY_DIR}"
    VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}"
    VFORCE_CANDUMP_CHECK_EXE="$<TARGET_FILE:vforce-candump-check>")
  add_dependencies(vforce_hil_tests vforce-fw vforce-sim vforce-candump-check vforce-can-socket)
  gtest_discover_tests(vforce_hil_tests PROPERTIES LABELS hil TIMEOUT 1200 RUN_SERIAL TRUE
    FIXTURES_REQUIRED vforce_vm_image DISCOVERY_TIMEOUT 60)
endif()

# The QEMU VM: real SocketCAN (vcan0) under Debian's kernel (toolchain/vm/). The image is built
# (and its kernel downloaded with apt-get) once, into build/vm/, shared by both presets. Serial:
# the emulated machine wants both cores.
add_test(NAME hil_vm_image
  COMMAND bash ${PROJECT_SOURCE_DIR}/toolchain/vm/build-image.sh ${PROJECT_SOURCE_DIR}/build/vm)
set_tests_properties(hil_vm_image PROPERTIES LABELS hil TIMEOUT 900 FIXTURES_SETUP vforce_vm_image RUN_SERIAL TRUE)
add_test(NAME hil_vm_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vm_smoke.sh)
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
