# The host simulator (host_sim/). Level unit: the plant, the sensors and the virtual CANopen
# devices (with their committed EDS files).
vforce_add_test_suite(vforce_host_sim_tests unit
  test_plant.cpp
  test_sensors.cpp
  test_camera_stream.cpp
  canopen/test_eds.cpp
  canopen/test_virtual_drive.cpp
  canopen/test_virtual_sensors.cpp)
target_compile_definitions(vforce_host_sim_tests PRIVATE VFORCE_EDS_DIR="${PROJECT_SOURCE_DIR}/host_sim/eds")

# Level sim: the scenarios in closed loop (acceptance bounds, the law's signs, learning, the law
# comparison, the sweep), the figures, vforce-sim as a user runs it, and the simulator as the
# rig's CANopen devices on the virtual bus.
vforce_add_test_suite(vforce_sim_tests sim
  test_cli.cpp
  test_closed_loop.cpp
  test_figures.cpp
  test_fixed_point_loop.cpp
  test_law_comparison.cpp
  test_law_signs.cpp
  test_learning.cpp
  test_learning_sweeps.cpp
  test_sweep.cpp
  test_timeseries_columns.cpp
  test_tracking_supervision.cpp
  can_devices/test_brakes.cpp
  can_devices/test_devices_cli.cpp
  can_devices/test_drive_process.cpp
  can_devices/test_faults.cpp
  can_devices/test_lockstep.cpp
  can_devices/test_realtime.cpp
  can_devices/test_sensor_pdos.cpp)
target_compile_definitions(vforce_sim_tests PRIVATE
  VFORCE_SIM_EXE="$<TARGET_FILE:vforce-sim>"
  VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}"
  VFORCE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(vforce_sim_tests vforce-sim)

# The scenario over CANopen in one process (the firmware's cycle and the simulated devices on the
# virtual bus): bounds, trajectory, reproducibility, the tshark check of its traffic, frame loss,
# malformed frames, and the fault table.
vforce_add_test_suite(vforce_can_run_tests sim test_can_run.cpp)
target_compile_definitions(vforce_can_run_tests PRIVATE
  VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}"
  VFORCE_CANDUMP_CHECK_EXE="$<TARGET_FILE:vforce-candump-check>")
add_dependencies(vforce_can_run_tests vforce-candump-check)

# The fixed-point range analysis: every value of the double controller's step over the shipped
# scenarios and 20 sweep draws within the format's headroom, and docs/fixed-point-ranges.md its
# current output.
# (The sanitizer build runs the same code in its other tests; this one there would take minutes.)
if(NOT VFORCE_SANITIZE)
  add_test(NAME fixed_point_ranges
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ranges_check.sh $<TARGET_FILE:vforce-sim>
            ${PROJECT_SOURCE_DIR}/docs/fixed-point-ranges.md)
  set_tests_properties(fixed_point_ranges PROPERTIES LABELS sim TIMEOUT 300)
endif()
