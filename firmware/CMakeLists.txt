# The controller core: header-only, templated on its scalar type, allocation- and exception-free.
add_library(vforce_firmware INTERFACE)
add_library(vforce::firmware ALIAS vforce_firmware)
target_include_directories(vforce_firmware INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vforce_firmware INTERFACE Eigen3::Eigen vforce::hal)

# Build-time poison: no file of the core, its compile check or the bare-metal boards may name heap,
# exception or type-erasure facilities (a comment that mentions one is fine). Not the model, the
# set-up and the Linux board: they run before the loop and may allocate.
set(VFORCE_POISON_ROOTS
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/check ${CMAKE_CURRENT_SOURCE_DIR}/boards/mps2_an500
  CACHE INTERNAL "The folders of firmware/ under the poison check")
add_custom_target(vforce_firmware_poison ALL
  COMMAND ${CMAKE_COMMAND} "-DROOT=${VFORCE_POISON_ROOTS}"
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake
  COMMENT "Checking firmware/ for forbidden identifiers"
  VERBATIM)

# The compile check for every target (on the bare-metal preset m7 beside the board's images): the
# core and hal/ instantiated for float and double under the warnings policy. A static library,
# linked by no one (firmware/check/target_check.cpp).
add_library(vforce_firmware_check STATIC check/target_check.cpp)
target_link_libraries(vforce_firmware_check PRIVATE vforce::firmware vforce_warnings)
