# QEMU's mps2-an500 board (Cortex-M7 with FPv5-D16): start-up code, linker script, semihosting
# output and exit, the SysTick instruction counter, and two functions for images and their tests.
# Bare metal only (the toolchain file toolchain/cmake/arm-none-eabi-cortex-m7.cmake). Everything is
# C++: the project needs no ASM or C language for it.
#
#   vforce_mps2_an500_image(<target> <sources...>)
#     An executable <target>.elf linked with this board's start-up code and mps2_an500.ld, with a
#     map file <target>.map next to it. Sources include this folder's headers directly
#     ("semihosting.hpp", "text_buffer.hpp", "instruction_counter.hpp", "stack_watermark.hpp").
#     Sizes: `cmake --build <build> --target <target>-size` prints arm-none-eabi-size -A (not part
#     of the normal build, which stays quiet). `.recording` is embedded test data; the firmware's
#     own flash is the rest of the allocated flash sections.
#
#   vforce_mps2_an500_add_test(NAME <name> IMAGE <target> [LABELS <label>...] [ARGS <arg>...])
#     Test <name>: the image under qemu-system-arm with deterministic instruction counting
#     (-icount shift=0,align=off,sleep=off); passes when main returns 0 (the semihosting exit
#     status is QEMU's). ARGS are extra qemu-system-arm options, appended. Also test
#     <name>.no_heap: fails if the image contains malloc, sbrk or operator new/delete.

set(VFORCE_MPS2_AN500_DIR "${CMAKE_CURRENT_LIST_DIR}" CACHE INTERNAL "firmware/boards/mps2_an500")

find_program(VFORCE_QEMU_SYSTEM_ARM qemu-system-arm)
get_filename_component(_vforce_mps2_compiler_dir "${CMAKE_CXX_COMPILER}" DIRECTORY)
find_program(VFORCE_ARM_NONE_EABI_SIZE arm-none-eabi-size HINTS "${_vforce_mps2_compiler_dir}")
if(CMAKE_NM)
  set(VFORCE_ARM_NONE_EABI_NM "${CMAKE_NM}" CACHE FILEPATH "nm for the board images")
else()
  find_program(VFORCE_ARM_NONE_EABI_NM arm-none-eabi-nm HINTS "${_vforce_mps2_compiler_dir}")
endif()

# The start-up code as an object library: its objects go into every image as they are (a static
# library would drop startup.o, which nothing references by name).
add_library(vforce_mps2_an500_startup OBJECT
  ${CMAKE_CURRENT_LIST_DIR}/startup.cpp
  ${CMAKE_CURRENT_LIST_DIR}/semihosting.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cxx_runtime.cpp)
target_compile_features(vforce_mps2_an500_startup PUBLIC cxx_std_20)
target_include_directories(vforce_mps2_an500_startup PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(vforce_mps2_an500_startup PRIVATE vforce_warnings)

function(vforce_mps2_an500_image target)
  if(ARGC LESS 2)
    message(FATAL_ERROR "vforce_mps2_an500_image(${target}): no sources")
  endif()
  set(linker_script "${VFORCE_MPS2_AN500_DIR}/mps2_an500.ld")
  add_executable(${target} ${ARGN})
  set_target_properties(${target} PROPERTIES
    SUFFIX ".elf"
    LINK_DEPENDS "${linker_script}")
  target_link_libraries(${target} PRIVATE vforce_mps2_an500_startup vforce_warnings)
  target_link_options(${target} PRIVATE
    -nostartfiles
    "SHELL:-T \"${linker_script}\""
    -Wl,--gc-sections
    "-Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map")
  # nano.specs and nosys.specs, unless the linker flags have them already (the project's toolchain
  # file puts them in CMAKE_EXE_LINKER_FLAGS_INIT): gcc rejects a specs file given twice
  # ("attempt to rename spec 'link' to already defined spec 'nano_link'").
  foreach(specs IN ITEMS nano.specs nosys.specs)
    string(FIND " ${CMAKE_EXE_LINKER_FLAGS} " "--specs=${specs}" position)
    if(position EQUAL -1)
      target_link_options(${target} PRIVATE --specs=${specs})
    endif()
  endforeach()
  # libm after the objects.
  target_link_libraries(${target} PRIVATE m)
  if(VFORCE_ARM_NONE_EABI_SIZE)
    add_custom_target(${target}-size
      COMMAND ${VFORCE_ARM_NONE_EABI_SIZE} -A $<TARGET_FILE:${target}>
      DEPENDS ${target}
      COMMENT "Section sizes of ${target}"
      VERBATIM)
  endif()
endfunction()

function(vforce_mps2_an500_add_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;IMAGE" "LABELS;ARGS")
  if(NOT arg_NAME OR NOT arg_IMAGE)
    message(FATAL_ERROR "vforce_mps2_an500_add_test: NAME and IMAGE are required")
  endif()
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "vforce_mps2_an500_add_test(${arg_NAME}): unknown ${arg_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT VFORCE_QEMU_SYSTEM_ARM)
    message(FATAL_ERROR "vforce_mps2_an500_add_test(${arg_NAME}): qemu-system-arm not found")
  endif()
  add_test(NAME ${arg_NAME}
    COMMAND ${VFORCE_QEMU_SYSTEM_ARM}
      -machine mps2-an500 -cpu cortex-m7
      -nographic -monitor none -serial none
      -semihosting-config enable=on,target=native
      -icount shift=0,align=off,sleep=off
      ${arg_ARGS}
      -kernel $<TARGET_FILE:${arg_IMAGE}>)
  set_tests_properties(${arg_NAME} PROPERTIES TIMEOUT 120)
  add_test(NAME ${arg_NAME}.no_heap
    COMMAND ${CMAKE_COMMAND}
      -DNM=${VFORCE_ARM_NONE_EABI_NM}
      -DIMAGE=$<TARGET_FILE:${arg_IMAGE}>
      -P ${VFORCE_MPS2_AN500_DIR}/no_heap_check.cmake)
  set_tests_properties(${arg_NAME}.no_heap PROPERTIES TIMEOUT 60)
  if(arg_LABELS)
    set_tests_properties(${arg_NAME} ${arg_NAME}.no_heap PROPERTIES LABELS "${arg_LABELS}")
  endif()
endfunction()

# The board's own check: semihosting, FPU, instruction counter, stack watermark.
vforce_mps2_an500_image(vforce-mps2-selftest ${CMAKE_CURRENT_LIST_DIR}/board_selftest.cpp)
vforce_mps2_an500_add_test(NAME vforce-mps2-selftest IMAGE vforce-mps2-selftest LABELS unit)

# The replay images: the paper's task over the paper-robust run as the host simulator recorded it
# (vforce-record of a host build, by default the release preset's), in float and in double. Each
# compares its torques with the host's, counts its instructions per step and reports its stack; the
# size check holds its sections to the budgets (firmware/README.md, "Fixed cost and the M7 board").
set(VFORCE_HOST_BUILD_DIR "" CACHE PATH
    "A host build (preset release) whose vforce-record records the run the replay images embed")
set(_vforce_record_exe "${VFORCE_HOST_BUILD_DIR}/host_sim/vforce-record")
set(_vforce_insn_plugin "${VFORCE_HOST_BUILD_DIR}/tests/timing/libvforce_qemu_insn_count.so")
foreach(host_file IN ITEMS "${_vforce_record_exe}" "${_vforce_insn_plugin}")
  if(NOT EXISTS "${host_file}")
    message(FATAL_ERROR
      "The replay images embed a run recorded by the host simulator and are counted by a QEMU "
      "plugin of the host build, and ${host_file} does not exist. Build the host first: "
      "cmake --preset release && cmake --build --preset release (or set VFORCE_HOST_BUILD_DIR to "
      "another host build with its tests).")
  endif()
endforeach()
# The instructions one full control step may take (firmware/README.md, "Fixed cost and the M7
# board"): the images and the exact count hold it.
set(VFORCE_STEP_INSTRUCTION_BUDGET 20000)
file(GLOB _vforce_scenarios "${PROJECT_SOURCE_DIR}/host_sim/scenarios/*.yaml")
# paper-robust (R = I), and paper (the printed R acting every step) for the counts.
foreach(scenario IN ITEMS paper-robust paper)
  string(REPLACE "-" "_" id ${scenario})
  set(recording "${CMAKE_BINARY_DIR}/recordings/${id}_recording.cpp")
  add_custom_command(OUTPUT ${recording}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/recordings
    COMMAND ${_vforce_record_exe} --scenario ${scenario} --out ${recording}
    DEPENDS ${_vforce_record_exe} ${_vforce_scenarios}
    COMMENT "Recording ${scenario} with the host build's vforce-record"
    VERBATIM)
  add_library(vforce_mps2_recording_${id} OBJECT ${recording})
  target_link_libraries(vforce_mps2_recording_${id} PRIVATE vforce::firmware)
endforeach()

# vforce-mps2-replay-<scalar>: paper-robust; vforce-mps2-replay-paper-<scalar>: paper.
foreach(scalar IN ITEMS float double)
  foreach(prefix_id IN ITEMS "=paper_robust" "paper-=paper")
    string(REPLACE "=" ";" prefix_id "${prefix_id}")
    list(GET prefix_id 0 prefix)
    list(GET prefix_id 1 id)
    set(image vforce-mps2-replay-${prefix}${scalar})
    vforce_mps2_an500_image(${image} ${CMAKE_CURRENT_LIST_DIR}/replay_main.cpp)
    target_link_libraries(${image} PRIVATE vforce_mps2_recording_${id} vforce::firmware)
    target_compile_definitions(${image} PRIVATE VFORCE_REPLAY_SCALAR=${scalar}
      VFORCE_STEP_INSTRUCTION_BUDGET=${VFORCE_STEP_INSTRUCTION_BUDGET})
    target_compile_options(${image} PRIVATE -fstack-usage)
    vforce_mps2_an500_add_test(NAME ${image} IMAGE ${image} LABELS timing)
    add_test(NAME ${image}.exact
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/timing/qemu_exact_steps.sh ${VFORCE_QEMU_SYSTEM_ARM}
              ${VFORCE_ARM_NONE_EABI_NM} $<TARGET_FILE:${image}> ${_vforce_insn_plugin}
              ${VFORCE_STEP_INSTRUCTION_BUDGET})
    set_tests_properties(${image}.exact PROPERTIES LABELS timing TIMEOUT 120)
  endforeach()
  set(image vforce-mps2-replay-${scalar})
  add_test(NAME ${image}.size
    COMMAND ${CMAKE_COMMAND}
      -DSIZE=${VFORCE_ARM_NONE_EABI_SIZE}
      -DIMAGE=$<TARGET_FILE:${image}>
      -DSTACK_USAGE=${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/${image}.dir/replay_main.cpp.su
      -DNAME=${scalar}
      -P ${CMAKE_CURRENT_LIST_DIR}/size_check.cmake)
  set_tests_properties(${image}.size PROPERTIES LABELS timing TIMEOUT 60)
endforeach()

# The comparison can fail: the same float image with fused multiply-adds (GCC's default on Arm)
# must report torques that differ from the host's.
vforce_mps2_an500_image(vforce-mps2-replay-float-fused ${CMAKE_CURRENT_LIST_DIR}/replay_main.cpp)
target_link_libraries(vforce-mps2-replay-float-fused PRIVATE vforce_mps2_recording_paper_robust vforce::firmware)
target_compile_definitions(vforce-mps2-replay-float-fused PRIVATE VFORCE_REPLAY_SCALAR=float
  VFORCE_STEP_INSTRUCTION_BUDGET=${VFORCE_STEP_INSTRUCTION_BUDGET})
target_compile_options(vforce-mps2-replay-float-fused PRIVATE -ffp-contract=fast)
vforce_mps2_an500_add_test(NAME vforce-mps2-replay-float-fused IMAGE vforce-mps2-replay-float-fused LABELS timing)
set_tests_properties(vforce-mps2-replay-float-fused PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL torques differ from the host's")
