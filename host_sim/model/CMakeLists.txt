# The two-link model: the rig's parameters, the arm's kinematics and dynamics, the surface and the
# pinhole camera. The host simulator's plant runs it with the true parameters; the set-up fits the
# controller's initial weights to it with the nominal ones. The host simulator's lowest room.
add_library(vforce_model STATIC
  src/arm_dynamics.cpp
  src/camera_model.cpp)
add_library(vforce::model ALIAS vforce_model)
target_include_directories(vforce_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vforce_model PUBLIC Eigen3::Eigen PRIVATE vforce_warnings)
