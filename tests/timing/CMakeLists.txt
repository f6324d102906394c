# Timing (label timing): instruction counts, not wall-clock time.
# vforce-replay-steps replays paper-robust, vforce-replay-steps-paper paper (the printed R).
foreach(suffix_id IN ITEMS "=paper_robust" "-paper=paper")
  string(REPLACE "=" ";" suffix_id "${suffix_id}")
  list(GET suffix_id 0 suffix)
  list(GET suffix_id 1 id)
  add_executable(vforce-replay-steps${suffix} replay_steps.cpp)
  target_link_libraries(vforce-replay-steps${suffix} PRIVATE vforce_recording_${id} vforce::host_sim vforce_warnings)
  # Lazy binding would add the dynamic linker's symbol lookup to the first call of each libm
  # function: bind everything at start-up.
  target_link_options(vforce-replay-steps${suffix} PRIVATE -Wl,-z,now)
endforeach()

# The simulated clock (every tick at k·T) and bit-reproducibility (time series hashes).
vforce_add_test_suite(vforce_timing_tests timing test_timing.cpp)
target_link_libraries(vforce_timing_tests PRIVATE vforce_recording_paper_robust)
target_compile_definitions(vforce_timing_tests PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

# The QEMU plugin that counts the bare-metal images' instructions per step exactly (presets m7 and
# m3 run it from this build; not under the sanitizers: QEMU would load an instrumented library).
if(NOT VFORCE_SANITIZE)
  add_library(vforce_qemu_insn_count MODULE qemu_insn_count.cpp)
  set_target_properties(vforce_qemu_insn_count PROPERTIES CXX_VISIBILITY_PRESET hidden)
  target_link_libraries(vforce_qemu_insn_count PRIVATE vforce_warnings)
endif()

# callgrind's instruction count of every step of the recorded run (not under the sanitizers:
# valgrind cannot run an AddressSanitizer binary).
find_program(VFORCE_VALGRIND valgrind)
if(NOT VFORCE_SANITIZE)
  if(NOT VFORCE_VALGRIND)
    message(FATAL_ERROR "valgrind not found (toolchain/deps.sh test installs it)")
  endif()
  foreach(scalar IN ITEMS float double)
    foreach(suffix IN ITEMS "" "-paper")
      string(REPLACE "-" "_" name "host_callgrind_steps_${scalar}${suffix}")
      add_test(NAME ${name}
        COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/callgrind_steps.sh ${VFORCE_VALGRIND}
                $<TARGET_FILE:vforce-replay-steps${suffix}> ${scalar} ${CMAKE_CURRENT_BINARY_DIR}/${name})
      set_tests_properties(${name} PROPERTIES LABELS timing TIMEOUT 300)
    endforeach()
  endforeach()
endif()
