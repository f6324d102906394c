# The HAL: the device interfaces the control loop uses, the CAN transports and the CANopen
# building blocks and master.
add_library(vforce_hal INTERFACE)
add_library(vforce::hal ALIAS vforce_hal)
target_include_directories(vforce_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The HAL runs in the firmware process: the same build-time poison as firmware/.
add_custom_target(vforce_hal_poison ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/include
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake
  COMMENT "Checking hal/ for forbidden identifiers"
  VERBATIM)

# The SocketCAN transport (Linux only): compiled, so a STATIC library on top of the headers.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(vforce_hal_linux STATIC src/socketcan_transport.cpp)
  add_library(vforce::hal_linux ALIAS vforce_hal_linux)
  target_link_libraries(vforce_hal_linux PUBLIC vforce_hal PRIVATE vforce_warnings)
endif()
