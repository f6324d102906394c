# The paper-robust run in the host simulator, recorded as C++ (vforce-record), as a library: the
# replay tests and the callgrind program link it; the bare-metal image (preset m7) embeds the same
# file, made by this build's vforce-record.
set(VFORCE_RECORDING_SOURCE ${CMAKE_BINARY_DIR}/recordings/paper_robust_recording.cpp)
add_custom_command(OUTPUT ${VFORCE_RECORDING_SOURCE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/recordings
  COMMAND vforce-record --scenario paper-robust --out ${VFORCE_RECORDING_SOURCE}
  DEPENDS vforce-record ${VFORCE_SCENARIO_DIR}/paper-robust.yaml ${VFORCE_SCENARIO_DIR}/paper.yaml
  COMMENT "Recording paper-robust for replay"
  VERBATIM)
add_library(vforce_recording_paper_robust STATIC ${VFORCE_RECORDING_SOURCE})
target_link_libraries(vforce_recording_paper_robust PUBLIC vforce::firmware)

vforce_add_test_suite(vforce_replay_tests sim test_replay.cpp)
target_link_libraries(vforce_replay_tests PRIVATE vforce_recording_paper_robust)
