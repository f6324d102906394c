# QEMU's MPS2 boards, what they share: start-up code, linker script (mps2.ld: the boards use the
# same memory), semihosting output and exit, the SysTick instruction counter, the stack watermark,
# the self-test and replay programs, the size and no-heap checks, and the functions that make a
# board's images and tests. A board's folder holds only its vforce_mps2_board() call: QEMU machine
# and core, scenarios, budgets (mps2_an500: Cortex-M7 with FPv5-D16; mps2_an385: Cortex-M3, no
# FPU). Bare metal only, one board a build, the one of the toolchain's core (the top-level
# CMakeLists.txt). Everything is C++: the project needs no ASM or C language for it.
#
#   vforce_mps2_board(MACHINE <qemu machine> CPU <core> PREFIX <name prefix>
#                     SCENARIOS <scenario>... STEP_INSTRUCTION_BUDGET <n>
#                     STEP_STACK_BUDGET_BYTES <n> FLASH_BUDGET_BYTES <n> RAM_BUDGET_BYTES <n>
#                     [SOFT_FLOAT_SCALARS <scalar>...]
#                     [SCALAR_BUDGETS <scalar> <instructions> <stack bytes> <flash bytes>...])
#     The board's images and their tests. <prefix>-selftest (label unit). For each scalar of
#     VFORCE_MPS2_REPLAY_SCALARS and each scenario (the first is paper-robust):
#     <prefix>-replay-<scalar> over paper-robust, <prefix>-replay-<scenario>-<scalar> over the
#     others, each tested as an image (with .no_heap) and by the counting plugin (.exact); and
#     <prefix>-replay-<scalar>.size (label timing). CPU: QEMU's -cpu, the core the toolchain
#     compiles for (-mcpu; the top-level CMakeLists.txt picks the board by it).
#     SOFT_FLOAT_SCALARS: the scalars whose arithmetic the core has no instructions for, so that
#     it is libgcc's routines, whose paths depend on their operands: their step's instructions are
#     held constant outside the toolchain's libraries, and only the total to the budget
#     (tests/timing/qemu_exact_steps.sh; replay_main.cpp checks the list against the compiler's
#     FPU).
#     SCALAR_BUDGETS: a scalar's own budgets instead of the board's (step instructions, step
#     stack, flash), in fours.
#
#   vforce_mps2_image(<target> <sources...>)
#     An executable <target>.elf linked with the start-up code and mps2.ld, with a map file
#     <target>.map next to it. Sources include this folder's headers directly ("semihosting.hpp",
#     "text_buffer.hpp", "instruction_counter.hpp", "stack_watermark.hpp"). Sizes: `cmake --build
#     <build> --target <target>-size` prints arm-none-eabi-size -A (not part of the normal build,
#     which stays quiet). `.recording` is embedded test data; the firmware's own flash is the rest
#     of the allocated flash sections.
#
#   vforce_mps2_replay_image(<target> SCALAR <scalar> SCENARIO <scenario>)
#     A replay image (replay_main.cpp) of the board's over the scenario's recorded run.
#
#   vforce_mps2_add_test(NAME <name> IMAGE <target> [LABELS <label>...] [ARGS <arg>...])
#     Test <name>: the image under qemu-system-arm on the board's machine with deterministic
#     instruction counting (-icount shift=0,align=off,sleep=off); passes when main returns 0 (the
#     semihosting exit status is QEMU's). ARGS are extra qemu-system-arm options, appended. Also
#     test <name>.no_heap: fails if the image contains malloc, sbrk or operator new/delete.

set(VFORCE_MPS2_DIR "${CMAKE_CURRENT_LIST_DIR}" CACHE INTERNAL "firmware/boards/mps2")
# The scalar types of the replay images, on every board: float, double and fixed point
# (app::FixedControllerScalar; replay_main.cpp's VFORCE_REPLAY_SCALAR).
set(VFORCE_MPS2_REPLAY_SCALARS float double fixed CACHE INTERNAL "The replay images' scalar types")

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
add_library(vforce_mps2_startup OBJECT
  ${CMAKE_CURRENT_LIST_DIR}/startup.cpp
  ${CMAKE_CURRENT_LIST_DIR}/semihosting.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cxx_runtime.cpp)
target_compile_features(vforce_mps2_startup PUBLIC cxx_std_20)
target_include_directories(vforce_mps2_startup PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(vforce_mps2_startup PRIVATE vforce_warnings)

# The replay images embed a run the host simulator recorded (vforce-record of a host build, by
# default the release preset's) and are counted by a QEMU plugin of that build.
set(VFORCE_HOST_BUILD_DIR "" CACHE PATH
    "A host build (preset release) whose vforce-record records the run the replay images embed")
set(VFORCE_MPS2_RECORD_EXE "${VFORCE_HOST_BUILD_DIR}/host_sim/vforce-record" CACHE INTERNAL "")
set(VFORCE_MPS2_INSN_PLUGIN "${VFORCE_HOST_BUILD_DIR}/tests/timing/libvforce_qemu_insn_count.so"
    CACHE INTERNAL "")
foreach(host_file IN ITEMS "${VFORCE_MPS2_RECORD_EXE}" "${VFORCE_MPS2_INSN_PLUGIN}")
  if(NOT EXISTS "${host_file}")
    message(FATAL_ERROR
      "The replay images embed a run recorded by the host simulator and are counted by a QEMU "
      "plugin of the host build, and ${host_file} does not exist. Build the host first: "
      "cmake --preset release -DVFORCE_BUILD_TESTS=ON && cmake --build --preset release --target "
      "vforce-record vforce_qemu_insn_count (or set VFORCE_HOST_BUILD_DIR to another host build "
      "with its tests).")
  endif()
endforeach()

function(vforce_mps2_image target)
  if(ARGC LESS 2)
    message(FATAL_ERROR "vforce_mps2_image(${target}): no sources")
  endif()
  set(linker_script "${VFORCE_MPS2_DIR}/mps2.ld")
  add_executable(${target} ${ARGN})
  set_target_properties(${target} PROPERTIES
    SUFFIX ".elf"
    LINK_DEPENDS "${linker_script}")
  target_link_libraries(${target} PRIVATE vforce_mps2_startup vforce_warnings)
  target_link_options(${target} PRIVATE
    -nostartfiles
    "SHELL:-T \"${linker_script}\""
    -Wl,--gc-sections
    "-Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map")
  # nano.specs and nosys.specs, unless the linker flags have them already (the project's toolchain
  # files put them in CMAKE_EXE_LINKER_FLAGS_INIT): gcc rejects a specs file given twice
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

# The board's properties, set once by vforce_mps2_board().
function(_vforce_mps2_board_property name output)
  get_property(value GLOBAL PROPERTY vforce_mps2_${name})
  get_property(is_set GLOBAL PROPERTY vforce_mps2_${name} SET)
  if(NOT is_set)
    message(FATAL_ERROR "no MPS2 board yet: call vforce_mps2_board() first")
  endif()
  set(${output} "${value}" PARENT_SCOPE)
endfunction()

function(vforce_mps2_add_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;IMAGE" "LABELS;ARGS")
  if(NOT arg_NAME OR NOT arg_IMAGE)
    message(FATAL_ERROR "vforce_mps2_add_test: NAME and IMAGE are required")
  endif()
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "vforce_mps2_add_test(${arg_NAME}): unknown ${arg_UNPARSED_ARGUMENTS}")
  endif()
  _vforce_mps2_board_property(qemu_command qemu_command)
  add_test(NAME ${arg_NAME} COMMAND ${qemu_command} ${arg_ARGS} -kernel $<TARGET_FILE:${arg_IMAGE}>)
  set_tests_properties(${arg_NAME} PROPERTIES TIMEOUT 120)
  add_test(NAME ${arg_NAME}.no_heap
    COMMAND ${CMAKE_COMMAND}
      -DNM=${VFORCE_ARM_NONE_EABI_NM}
      -DIMAGE=$<TARGET_FILE:${arg_IMAGE}>
      -P ${VFORCE_MPS2_DIR}/no_heap_check.cmake)
  set_tests_properties(${arg_NAME}.no_heap PROPERTIES TIMEOUT 60)
  if(arg_LABELS)
    set_tests_properties(${arg_NAME} ${arg_NAME}.no_heap PROPERTIES LABELS "${arg_LABELS}")
  endif()
endfunction()

# The recorded run of a scenario as an object library, vforce_mps2_recording_<id> (id: the
# scenario's name with _ for -), made the first time an image asks for it.
function(_vforce_mps2_recording scenario id_output)
  string(REPLACE "-" "_" id ${scenario})
  set(${id_output} ${id} PARENT_SCOPE)
  if(TARGET vforce_mps2_recording_${id})
    return()
  endif()
  file(GLOB scenario_files "${PROJECT_SOURCE_DIR}/host_sim/scenarios/*.yaml")
  set(recording "${CMAKE_BINARY_DIR}/recordings/${id}_recording.cpp")
  add_custom_command(OUTPUT ${recording}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/recordings
    COMMAND ${VFORCE_MPS2_RECORD_EXE} --scenario ${scenario} --out ${recording}
    DEPENDS ${VFORCE_MPS2_RECORD_EXE} ${scenario_files}
    COMMENT "Recording ${scenario} with the host build's vforce-record"
    VERBATIM)
  add_library(vforce_mps2_recording_${id} OBJECT ${recording})
  target_link_libraries(vforce_mps2_recording_${id} PRIVATE vforce::firmware)
endfunction()

# The step budgets of a scalar's images: its own (SCALAR_BUDGETS) or the board's.
function(_vforce_mps2_scalar_budgets scalar instructions_output stack_output)
  get_property(own GLOBAL PROPERTY vforce_mps2_budgets_${scalar} SET)
  if(own)
    get_property(budgets GLOBAL PROPERTY vforce_mps2_budgets_${scalar})
    list(GET budgets 0 instructions)
    list(GET budgets 1 stack)
  else()
    _vforce_mps2_board_property(step_instruction_budget instructions)
    _vforce_mps2_board_property(step_stack_budget_bytes stack)
  endif()
  set(${instructions_output} ${instructions} PARENT_SCOPE)
  set(${stack_output} ${stack} PARENT_SCOPE)
endfunction()
# Its flash budget: its own or the board's (flash_default).
function(_vforce_mps2_scalar_flash_budget scalar flash_default flash_output)
  get_property(own GLOBAL PROPERTY vforce_mps2_budgets_${scalar} SET)
  set(flash ${flash_default})
  if(own)
    get_property(budgets GLOBAL PROPERTY vforce_mps2_budgets_${scalar})
    list(GET budgets 2 flash)
  endif()
  set(${flash_output} ${flash} PARENT_SCOPE)
endfunction()

function(vforce_mps2_replay_image target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "SCALAR;SCENARIO" "")
  if(NOT arg_SCALAR OR NOT arg_SCENARIO OR arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "vforce_mps2_replay_image(${target} SCALAR <scalar> SCENARIO <scenario>)")
  endif()
  _vforce_mps2_scalar_budgets(${arg_SCALAR} instruction_budget stack_budget_bytes)
  _vforce_mps2_board_property(soft_float_scalars soft_float_scalars)
  if(arg_SCALAR IN_LIST soft_float_scalars)
    set(soft_float 1)
  else()
    set(soft_float 0)
  endif()
  _vforce_mps2_recording(${arg_SCENARIO} id)
  vforce_mps2_image(${target} ${VFORCE_MPS2_DIR}/replay_main.cpp)
  target_link_libraries(${target} PRIVATE vforce_mps2_recording_${id} vforce::firmware)
  target_compile_definitions(${target} PRIVATE VFORCE_REPLAY_SCALAR=${arg_SCALAR}
    VFORCE_STEP_INSTRUCTION_BUDGET=${instruction_budget}
    VFORCE_STEP_STACK_BUDGET_BYTES=${stack_budget_bytes}
    VFORCE_SOFT_FLOAT_SCALAR=${soft_float})
  # The static frames for the size check's report.
  target_compile_options(${target} PRIVATE -fstack-usage)
endfunction()

function(vforce_mps2_board)
  set(one_value MACHINE CPU PREFIX STEP_INSTRUCTION_BUDGET STEP_STACK_BUDGET_BYTES
      FLASH_BUDGET_BYTES RAM_BUDGET_BYTES)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "${one_value}" "SCENARIOS;SOFT_FLOAT_SCALARS;SCALAR_BUDGETS")
  foreach(required IN LISTS one_value ITEMS SCENARIOS)
    if(NOT arg_${required})
      message(FATAL_ERROR "vforce_mps2_board: ${required} is required")
    endif()
  endforeach()
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "vforce_mps2_board: unknown ${arg_UNPARSED_ARGUMENTS}")
  endif()
  list(GET arg_SCENARIOS 0 first_scenario)
  if(NOT first_scenario STREQUAL "paper-robust")
    message(FATAL_ERROR "vforce_mps2_board: the first scenario must be paper-robust (its images "
                        "are <prefix>-replay-<scalar>, and their size is checked)")
  endif()
  get_property(board_set GLOBAL PROPERTY vforce_mps2_qemu_command SET)
  if(board_set)
    message(FATAL_ERROR "vforce_mps2_board(${arg_MACHINE}): one board a build")
  endif()
  if(NOT VFORCE_QEMU_SYSTEM_ARM)
    message(FATAL_ERROR "vforce_mps2_board(${arg_MACHINE}): qemu-system-arm not found")
  endif()
  set_property(GLOBAL PROPERTY vforce_mps2_qemu_command
    ${VFORCE_QEMU_SYSTEM_ARM} -machine ${arg_MACHINE} -cpu ${arg_CPU}
    -nographic -monitor none -serial none
    -semihosting-config enable=on,target=native
    -icount shift=0,align=off,sleep=off)
  set_property(GLOBAL PROPERTY vforce_mps2_step_instruction_budget ${arg_STEP_INSTRUCTION_BUDGET})
  set_property(GLOBAL PROPERTY vforce_mps2_step_stack_budget_bytes ${arg_STEP_STACK_BUDGET_BYTES})
  set_property(GLOBAL PROPERTY vforce_mps2_soft_float_scalars "${arg_SOFT_FLOAT_SCALARS}")
  foreach(scalar IN LISTS arg_SOFT_FLOAT_SCALARS)
    if(NOT scalar IN_LIST VFORCE_MPS2_REPLAY_SCALARS)
      message(FATAL_ERROR "vforce_mps2_board: SOFT_FLOAT_SCALARS ${scalar} is no replay scalar")
    endif()
  endforeach()
  list(LENGTH arg_SCALAR_BUDGETS budget_values)
  math(EXPR budget_rest "${budget_values} % 4")
  if(NOT budget_rest EQUAL 0)
    message(FATAL_ERROR "vforce_mps2_board: SCALAR_BUDGETS comes in fours: scalar, instructions, stack bytes, flash bytes")
  endif()
  while(arg_SCALAR_BUDGETS)
    list(POP_FRONT arg_SCALAR_BUDGETS scalar instructions stack flash)
    if(NOT scalar IN_LIST VFORCE_MPS2_REPLAY_SCALARS)
      message(FATAL_ERROR "vforce_mps2_board: SCALAR_BUDGETS ${scalar} is no replay scalar")
    endif()
    set_property(GLOBAL PROPERTY vforce_mps2_budgets_${scalar} ${instructions} ${stack} ${flash})
  endwhile()
  get_property(qemu_command GLOBAL PROPERTY vforce_mps2_qemu_command)

  # The board's own check: semihosting, floating point, instruction counter, stack watermark.
  set(selftest ${arg_PREFIX}-selftest)
  vforce_mps2_image(${selftest} ${VFORCE_MPS2_DIR}/board_selftest.cpp)
  target_compile_definitions(${selftest} PRIVATE VFORCE_MPS2_MACHINE="${arg_MACHINE}")
  vforce_mps2_add_test(NAME ${selftest} IMAGE ${selftest} LABELS unit)

  # The replay images: the paper's task over a run as the host simulator recorded it. Each
  # compares its torques with the host's, counts its instructions per step and reports its stack;
  # the size check holds paper-robust's sections to the board's budgets.
  foreach(scalar IN LISTS VFORCE_MPS2_REPLAY_SCALARS)
    # Fixed point on a core without an FPU too: its task still judges the samples in double, the
    # HAL's units (app/sample_limits.hpp), which is libgcc's soft-float there.
    if(scalar IN_LIST arg_SOFT_FLOAT_SCALARS OR (scalar STREQUAL "fixed" AND arg_SOFT_FLOAT_SCALARS))
      set(held own)
    else()
      set(held total)
    endif()
    foreach(scenario IN LISTS arg_SCENARIOS)
      if(scenario STREQUAL "paper-robust")
        set(image ${arg_PREFIX}-replay-${scalar})
      else()
        set(image ${arg_PREFIX}-replay-${scenario}-${scalar})
      endif()
      vforce_mps2_replay_image(${image} SCALAR ${scalar} SCENARIO ${scenario})
      vforce_mps2_add_test(NAME ${image} IMAGE ${image} LABELS timing)
      _vforce_mps2_scalar_budgets(${scalar} instruction_budget stack_budget)
      add_test(NAME ${image}.exact
        COMMAND bash ${PROJECT_SOURCE_DIR}/tests/timing/qemu_exact_steps.sh
                ${VFORCE_ARM_NONE_EABI_NM} $<TARGET_FILE:${image}> ${VFORCE_MPS2_INSN_PLUGIN}
                ${instruction_budget} ${held} ${qemu_command})
      set_tests_properties(${image}.exact PROPERTIES LABELS timing TIMEOUT 120)
    endforeach()
    set(image ${arg_PREFIX}-replay-${scalar})
    _vforce_mps2_scalar_flash_budget(${scalar} ${arg_FLASH_BUDGET_BYTES} flash_budget)
    add_test(NAME ${image}.size
      COMMAND ${CMAKE_COMMAND}
        -DSIZE=${VFORCE_ARM_NONE_EABI_SIZE}
        -DIMAGE=$<TARGET_FILE:${image}>
        -DSTACK_USAGE_DIR=${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/${image}.dir
        -DNAME=${scalar}
        -DFLASH_BUDGET_BYTES=${flash_budget}
        -DRAM_BUDGET_BYTES=${arg_RAM_BUDGET_BYTES}
        -P ${VFORCE_MPS2_DIR}/size_check.cmake)
    set_tests_properties(${image}.size PROPERTIES LABELS timing TIMEOUT 60)
  endforeach()
endfunction()
