# The size report of a board image, checked against the board's budgets: flash (the firmware's own
# code and constants: every allocated section below RAM except the embedded .recording, plus
# .data's initial values) and RAM (.data + .bss; the stack is reserved separately); it prints the
# static stack frames (-fstack-usage) of the control step's call chain.
# Usage: cmake -DSIZE=<arm-none-eabi-size> -DIMAGE=<elf> -DSTACK_USAGE_DIR=<the image's object dir>
#              -DNAME=<label> -DFLASH_BUDGET_BYTES=<n> -DRAM_BUDGET_BYTES=<n> -P size_check.cmake
# The budgets are the board's (its CMakeLists.txt says why).
foreach(required IN ITEMS SIZE IMAGE STACK_USAGE_DIR NAME FLASH_BUDGET_BYTES RAM_BUDGET_BYTES)
  if(NOT DEFINED ${required})
    message(FATAL_ERROR "size_check.cmake: -D${required}=... is required")
  endif()
endforeach()

execute_process(COMMAND ${SIZE} -A -d ${IMAGE} OUTPUT_VARIABLE table RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "${SIZE} -A ${IMAGE} failed")
endif()
string(REPLACE "\n" ";" lines "${table}")
set(text 0)
set(data 0)
set(bss 0)
set(recording 0)
set(stack 0)
foreach(line IN LISTS lines)
  if(NOT line MATCHES "^(\\.[A-Za-z0-9_.]+)[ \t]+([0-9]+)[ \t]+([0-9]+)")
    continue()
  endif()
  set(section ${CMAKE_MATCH_1})
  set(bytes ${CMAKE_MATCH_2})
  set(address ${CMAKE_MATCH_3})
  if(section STREQUAL ".recording")
    set(recording ${bytes})
  elseif(section STREQUAL ".data")
    set(data ${bytes})
  elseif(section STREQUAL ".bss")
    set(bss ${bytes})
  elseif(section STREQUAL ".stack")
    set(stack ${bytes})
  elseif(address GREATER 0 OR section STREQUAL ".vectors")
    if(address LESS 536870912)  # below RAM (0x20000000): flash
      math(EXPR text "${text} + ${bytes}")
    endif()
  endif()
endforeach()
math(EXPR flash "${text} + ${data}")
math(EXPR ram "${data} + ${bss}")

# The static frames of the step's call chain (informative: the replay image measures the stack
# the step really uses and holds it to its budget). GCC writes replay_main.cpp.su beside the
# object, whose path under the target's object directory depends on where the source lies.
file(GLOB_RECURSE stack_usage_files "${STACK_USAGE_DIR}/*replay_main.cpp.su")
list(LENGTH stack_usage_files stack_usage_count)
if(NOT stack_usage_count EQUAL 1)
  message(FATAL_ERROR
    "expected one replay_main.cpp.su under ${STACK_USAGE_DIR}, found: ${stack_usage_files}")
endif()
set(chain "")
foreach(name_pattern IN ITEMS "timed_tick=timed_tick" "task tick=VisionForceTask<.*>::tick"
                              "controller step=AdaptiveController<.*>::step")
  string(REPLACE "=" ";" name_pattern "${name_pattern}")
  list(GET name_pattern 0 name)
  list(GET name_pattern 1 pattern)
  file(STRINGS ${stack_usage_files} frame_lines REGEX "${pattern}")
  if(NOT frame_lines)  # inlined into its caller: no frame of its own
    string(APPEND chain " ${name} inlined")
    continue()
  endif()
  list(GET frame_lines 0 frame_line)
  if(NOT frame_line MATCHES "[ \t]([0-9]+)[ \t]+([a-z,]+)$")
    message(FATAL_ERROR "no frame matching ${pattern} in ${stack_usage_files}")
  endif()
  string(APPEND chain " ${name} ${CMAKE_MATCH_1} (${CMAKE_MATCH_2})")
endforeach()

message("size ${NAME}: text ${text} data ${data} bss ${bss} (flash ${flash} of ${FLASH_BUDGET_BYTES}, "
        "RAM ${ram} of ${RAM_BUDGET_BYTES}; stack reserved ${stack}; .recording ${recording} not counted); "
        "static frames [bytes]:${chain}")
set(failures "")
if(flash GREATER FLASH_BUDGET_BYTES)
  string(APPEND failures " flash")
endif()
if(ram GREATER RAM_BUDGET_BYTES)
  string(APPEND failures " RAM")
endif()
if(failures)
  message(FATAL_ERROR "over budget:${failures}")
endif()
