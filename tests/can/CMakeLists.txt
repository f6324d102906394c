# The CAN transports: the virtual bus's own tests, and one conformance suite run against every
# transport (the virtual bus always; SocketCAN on $VFORCE_VCAN, skipped when unset or unusable).
# Both build for every target with tests (in a cross build under QEMU user mode, label cross from
# tests/CMakeLists.txt; the SocketCAN cases skip there: no interface).
include(GoogleTest)

add_executable(vforce_can_virtual_tests test_virtual_can_bus.cpp)
target_link_libraries(vforce_can_virtual_tests PRIVATE vforce::hal vforce::firmware vforce_counting_heap GTest::gtest GTest::gtest_main vforce_warnings)
gtest_discover_tests(vforce_can_virtual_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

if(TARGET vforce::hal_linux)
  add_executable(vforce_can_conformance test_can_conformance.cpp)
  target_link_libraries(vforce_can_conformance PRIVATE vforce::hal_linux vforce_counting_heap GTest::gtest GTest::gtest_main vforce_warnings)
  gtest_discover_tests(vforce_can_conformance PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
