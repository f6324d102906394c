# The HAL (hal/): the CAN bus budget, the virtual CAN bus, the CANopen codec, and one conformance
# suite run against every CAN transport (the virtual bus always; SocketCAN on $VFORCE_VCAN,
# skipped when unset or unusable). They build for every target with tests (in a cross build under
# QEMU user mode, label cross from tests/CMakeLists.txt; the SocketCAN cases skip there: no
# interface). With VFORCE_BUSLOAD_EXE the bus budget tests also run vforce-busload as a user does.
vforce_add_target_test_suite(vforce_hal_tests
  can/test_bus_budget.cpp
  can/test_virtual_can_bus.cpp
  canopen/test_canopen_codec.cpp
  test_seconds_ns.cpp)
target_link_libraries(vforce_hal_tests PRIVATE vforce_counting_heap)
if(TARGET vforce-busload)
  # A cross build runs the tool through the emulator, as its tests.
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " busload_emulator)
  string(STRIP "${busload_emulator} $<TARGET_FILE:vforce-busload>" busload_command)
  target_compile_definitions(vforce_hal_tests PRIVATE VFORCE_BUSLOAD_EXE="${busload_command}")
  add_dependencies(vforce_hal_tests vforce-busload)
endif()

# Its own executable: the HIL level runs all of it on vcan0 in the VM (tests/hil/), none skipped.
if(TARGET vforce::hal_linux)
  vforce_add_gtest_executable(vforce_can_conformance unit vforce::hal_linux
    can/test_can_conformance.cpp
    can/test_socketcan_transport.cpp)
  target_link_libraries(vforce_can_conformance PRIVATE vforce_counting_heap)
endif()

# The rig's CANopen master against the host simulator's virtual devices: host builds only.
if(TARGET vforce::host_sim)
  vforce_add_test_suite(vforce_rig_master_tests unit canopen/test_rig_master.cpp)
endif()
