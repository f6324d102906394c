# The host simulator: the true plant, the virtual camera and sensors, scenario files, and the
# closed loop that runs the controller against them.
add_library(vforce_host_sim STATIC
  src/plant.cpp
  src/realtime_pacer.cpp
  src/recording_writer.cpp
  src/can_devices.cpp
  src/can_devices_summary.cpp
  src/can_run.cpp
  src/canopen/canopen_device.cpp
  src/canopen/eds.cpp
  src/canopen/virtual_drive.cpp
  src/canopen/virtual_sensors.cpp
  src/device_faults.cpp
  src/device_nodes.cpp
  src/figures.cpp
  src/gnuplot.cpp
  src/lap_figures.cpp
  src/law_comparison.cpp
  src/remote_drive_link.cpp
  src/sensors.cpp
  src/sim_rig.cpp
  src/sim_run.cpp
  src/range_analysis.cpp
  src/sweep.cpp
  src/fault_table.cpp
  src/sync_barrier.cpp
  src/tick_recorder.cpp
  src/timeseries.cpp)
add_library(vforce::host_sim ALIAS vforce_host_sim)
target_include_directories(vforce_host_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vforce_host_sim
  PUBLIC Eigen3::Eigen vforce::firmware vforce::setup
  PRIVATE vforce_warnings)

add_executable(vforce-sim
  app/vforce_sim.cpp
  app/vforce_sim/arguments.cpp
  app/vforce_sim/canrun_command.cpp
  app/vforce_sim/compare_command.cpp
  app/vforce_sim/devices_command.cpp
  app/vforce_sim/faults_command.cpp
  app/vforce_sim/ranges_command.cpp
  app/vforce_sim/run_command.cpp)
target_link_libraries(vforce-sim PRIVATE vforce::host_sim vforce_warnings)
# `vforce-sim devices` runs the virtual CANopen devices on SocketCAN (Linux only).
if(TARGET vforce::hal_linux)
  target_link_libraries(vforce-sim PRIVATE vforce::hal_linux)
  target_compile_definitions(vforce-sim PRIVATE VFORCE_HAVE_SOCKETCAN=1)
else()
  target_compile_definitions(vforce-sim PRIVATE VFORCE_HAVE_SOCKETCAN=0)
endif()

# Scenario files ship next to the binary so `vforce-sim --scenario paper` finds them
# (VFORCE_SCENARIO_DIR: the top-level CMakeLists.txt).
target_compile_definitions(vforce-sim PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

add_executable(vforce-fit app/vforce_fit.cpp)
target_link_libraries(vforce-fit PRIVATE vforce::host_sim vforce_warnings)
target_compile_definitions(vforce-fit PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

add_executable(vforce-config app/vforce_config.cpp)
target_link_libraries(vforce-config PRIVATE vforce::host_sim vforce_warnings)
target_compile_definitions(vforce-config PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

add_executable(vforce-eds app/vforce_eds.cpp)
target_link_libraries(vforce-eds PRIVATE vforce::host_sim vforce_warnings)

# vforce-record: a scenario's run as C++ source that a board replays (the bare-metal image's input).
add_executable(vforce-record app/vforce_record.cpp)
target_link_libraries(vforce-record PRIVATE vforce::host_sim vforce_warnings)
target_compile_definitions(vforce-record PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")
