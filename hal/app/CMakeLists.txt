# vforce-fw: the controller on a Linux board with SocketCAN (the CANopen master, the task, the
# supervisor). Its set-up reuses the host tools (scenario loader, initial weight fit), which
# allocate: that is why it is here and not in firmware/, whose every file is allocation-free.
add_executable(vforce-fw vforce_fw.cpp)
target_link_libraries(vforce-fw PRIVATE vforce::host_sim vforce::hal_linux vforce_warnings)
target_compile_definitions(vforce-fw PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")
