# The controller core: header-only, templated on its scalar type, allocation- and exception-free.
add_library(vforce_firmware INTERFACE)
add_library(vforce::firmware ALIAS vforce_firmware)
target_include_directories(vforce_firmware INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vforce_firmware INTERFACE Eigen3::Eigen vforce::hal)

# Build-time poison: no file of firmware/ may name heap, exception or type-erasure facilities (a
# comment that mentions one is fine), but the Linux board's programs: their start-up (arguments,
# reading the task file and the weight blob) may allocate; their cycle loop does not.
set(VFORCE_POISON_ROOTS ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "The folders under the poison check")
set(VFORCE_POISON_EXCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/boards/linux CACHE INTERNAL "Folders the poison check skips")
add_custom_target(vforce_firmware_poison ALL
  COMMAND ${CMAKE_COMMAND} "-DROOT=${VFORCE_POISON_ROOTS}" "-DEXCLUDE=${VFORCE_POISON_EXCLUDE}"
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake
  COMMENT "Checking firmware/ for forbidden identifiers"
  VERBATIM)

# The compile check for every target (on the bare-metal presets m7 and m3 beside the boards'
# images): the core and hal/ instantiated for float and double under the warnings policy. A static
# library, linked by no one (firmware/check/target_check.cpp).
add_library(vforce_firmware_check STATIC check/target_check.cpp)
target_link_libraries(vforce_firmware_check PRIVATE vforce::firmware vforce_warnings)
