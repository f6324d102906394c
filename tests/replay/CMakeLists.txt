# The paper-robust run in the host simulator, recorded as C++ (vforce-record), as a library: the
# replay tests and the callgrind program link it; the bare-metal image (preset m7) embeds the same
# file, made by this build's vforce-record.
# paper (the printed R) too, for the instruction counts with the rotation acting.
foreach(scenario IN ITEMS paper-robust paper)
  string(REPLACE "-" "_" id ${scenario})
  set(source ${CMAKE_BINARY_DIR}/recordings/${id}_recording.cpp)
  add_custom_command(OUTPUT ${source}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/recordings
    COMMAND vforce-record --scenario ${scenario} --out ${source}
    DEPENDS vforce-record ${VFORCE_SCENARIO_DIR}/paper-robust.yaml ${VFORCE_SCENARIO_DIR}/paper.yaml
    COMMENT "Recording ${scenario} for replay"
    VERBATIM)
  add_library(vforce_recording_${id} STATIC ${source})
  target_link_libraries(vforce_recording_${id} PUBLIC vforce::firmware)
endforeach()

vforce_add_test_suite(vforce_replay_tests sim test_replay.cpp)
target_link_libraries(vforce_replay_tests PRIVATE vforce_recording_paper_robust)
