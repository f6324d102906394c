# The scenario set-up (firmware/setup): the scenario loader against the bundled files and every
# kind of bad input, and the offline fit of the initial network weights.
vforce_add_gtest_executable(vforce_setup_tests unit vforce::setup
  test_scenario.cpp
  test_weight_fit.cpp)
target_compile_definitions(vforce_setup_tests PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")
