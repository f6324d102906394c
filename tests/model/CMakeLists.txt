# The two-link model (host_sim/model): the arm's dynamics against Orocos KDL, an independent
# recursive Newton–Euler implementation (tests only), and the pinhole camera.
find_package(orocos_kdl REQUIRED)
vforce_add_gtest_executable(vforce_model_tests unit vforce::model
  test_arm_dynamics.cpp
  test_camera_model.cpp)
target_include_directories(vforce_model_tests SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(vforce_model_tests PRIVATE ${orocos_kdl_LIBRARIES})
