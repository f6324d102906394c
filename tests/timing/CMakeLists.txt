# Timing (label timing): instruction counts, not wall-clock time.
add_executable(vforce-replay-steps replay_steps.cpp)
target_link_libraries(vforce-replay-steps PRIVATE vforce_recording_paper_robust vforce::host_sim vforce_warnings)
# Lazy binding would add the dynamic linker's symbol lookup to the first call of each libm
# function: bind everything at start-up.
target_link_options(vforce-replay-steps PRIVATE -Wl,-z,now)

# The simulated clock (every tick at k·T) and bit-reproducibility (time series hashes).
vforce_add_test_suite(vforce_timing_tests timing test_timing.cpp)
target_link_libraries(vforce_timing_tests PRIVATE vforce_recording_paper_robust)
target_compile_definitions(vforce_timing_tests PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

# The QEMU plugin that counts the bare-metal images' instructions per step exactly (preset m7 runs
# it from this build; not under the sanitizers: QEMU would load an instrumented library).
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
    add_test(NAME host_callgrind_steps_${scalar}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/callgrind_steps.sh ${VFORCE_VALGRIND}
              $<TARGET_FILE:vforce-replay-steps> ${scalar} ${CMAKE_CURRENT_BINARY_DIR}/callgrind-${scalar})
    set_tests_properties(host_callgrind_steps_${scalar} PROPERTIES LABELS timing TIMEOUT 300)
  endforeach()
endif()
