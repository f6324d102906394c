# A Linux board beside the drives (SocketCAN). vforce-busload: the worst-case bus load of the
# reference rig (and any rate / bit rate). vforce-fw: the controller as a Linux application (the
# CANopen master, the task, the supervisor). Its start-up reads the scenario and fits the initial
# weights (vforce::setup, which allocates); from the first SYNC on, the loop does not allocate.
add_executable(vforce-busload vforce_busload.cpp)
target_link_libraries(vforce-busload PRIVATE vforce::hal vforce_warnings)

if(TARGET vforce::setup AND TARGET vforce::hal_linux)
  add_executable(vforce-fw vforce_fw.cpp)
  target_link_libraries(vforce-fw PRIVATE vforce::setup vforce::hal_linux vforce_warnings)
  target_compile_definitions(vforce-fw PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")
endif()
