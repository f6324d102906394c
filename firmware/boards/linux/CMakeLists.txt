# A Linux board beside the drives (SocketCAN). vforce-busload: the worst-case bus load of the
# reference rig (and any rate / bit rate). vforce-fw: the controller as a Linux application (the
# CANopen master, the task, the supervisor), configured by the task file and the weight blob that
# vforce-config writes on the host. Its start-up may allocate; from the first SYNC on, the loop
# does not. Built for the host and the Linux cross targets alike.
add_executable(vforce-busload vforce_busload.cpp)
target_link_libraries(vforce-busload PRIVATE vforce::hal vforce_warnings)

if(TARGET vforce::hal_linux)
  add_executable(vforce-fw vforce_fw.cpp)
  target_link_libraries(vforce-fw PRIVATE vforce::firmware vforce::hal_linux vforce_warnings)
endif()
