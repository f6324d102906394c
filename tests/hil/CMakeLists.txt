# vforce-candump-check: decodes a `candump -L` log of a HIL run with tshark's CANopen dissector
# (Debian package tshark, installed by toolchain/deps.sh test) and checks the rig's session; usable
# from a shell script after a VM run (see its --help).
add_executable(vforce-candump-check candump_check.cpp)
target_link_libraries(vforce-candump-check PRIVATE vforce::hal vforce_warnings)

# The checker must pass a good session and fail each kind of bad one: synthetic candump logs,
# decoded by the real tshark (missing tshark fails these tests, it does not skip them).
add_executable(vforce_candump_check_tests test_candump_check.cpp)
target_link_libraries(vforce_candump_check_tests PRIVATE GTest::gtest GTest::gtest_main vforce_warnings)
target_compile_definitions(vforce_candump_check_tests PRIVATE
  VFORCE_CANDUMP_CHECK_EXE="$<TARGET_FILE:vforce-candump-check>")
add_dependencies(vforce_candump_check_tests vforce-candump-check)
gtest_discover_tests(vforce_candump_check_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
