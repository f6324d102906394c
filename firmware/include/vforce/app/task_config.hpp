// What the firmware is told about its task, apart from the initial weights: the controller's
// configuration, the desired image path with its speed along it, the desired force, the nominal
// surface normal's parameters and the control period. Values as configured (double); the
// firmware rounds them to its Scalar when it sets the task up (configured_task.hpp). The host
// tools fill it from a scenario, vforce-fw decodes it from its task file (task_config_file.hpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/app/paper_task.hpp"
#include "vforce/app/supervisor.hpp"
#include "vforce/app/task_params.hpp"
#include "vforce/control/adaptive_config.hpp"
#include "vforce/control/adaptive_config_fields.hpp"

namespace vforce::app {

struct TaskConfig {
  control::AdaptiveConfig<double, kPaperJoints, kPaperFeatures> controller;
  ControllerScalar scalar = ControllerScalar::kDouble;
  TaskParams task;          // the profiles, d̂'s nominal rig, the period, the sample limits
  SupervisorConfig supervision;  // when the rig's cycle stops the drives
  double duration_s = 0.0;  // control time a run lasts unless told otherwise
  // The desired image path, in path order: the first path_points entries (more points than
  // kImagePathCapacity: a path too long for the firmware, which its set-up refuses).
  std::uint32_t path_points = 0;
  std::array<Eigen::Vector2d, kImagePathCapacity> path_px{};
};

// Calls visit(key, field_of_a, field_of_b) for every value of a task configuration but the path:
// the controller's fields (as "controller.<key>"), then the task's. One list, so the task file's
// encoder and decoder and its layout fingerprint cannot disagree.
template <typename ConfigA, typename ConfigB, typename Visitor>
void visit_task_config_fields(ConfigA& a, ConfigB& b, Visitor&& visit) {
  control::visit_config_fields(a.controller, b.controller,
                               [&visit](const char* key, auto& x, auto& y) { visit("controller", key, x, y); });
  visit("task", "scalar", a.scalar, b.scalar);
  visit("task", "control_period_s", a.task.control_period_s, b.task.control_period_s);
  visit("task", "duration_s", a.duration_s, b.duration_s);
  visit("task", "u_start_px", a.task.u_start_px, b.task.u_start_px);
  visit("task", "u_rate_px_s", a.task.u_rate_px_s, b.task.u_rate_px_s);
  visit("task", "u_lap_amplitude_px", a.task.u_lap_amplitude_px, b.task.u_lap_amplitude_px);
  visit("task", "u_lap_omega_rad_s", a.task.u_lap_omega_rad_s, b.task.u_lap_omega_rad_s);
  visit("task", "lambda_d_offset_n", a.task.lambda_d_offset_n, b.task.lambda_d_offset_n);
  visit("task", "lambda_d_amplitude_n", a.task.lambda_d_amplitude_n, b.task.lambda_d_amplitude_n);
  visit("task", "lambda_d_omega_rad_s", a.task.lambda_d_omega_rad_s, b.task.lambda_d_omega_rad_s);
  visit("task", "link1_length_m", a.task.link1_length_m, b.task.link1_length_m);
  visit("task", "link2_length_m", a.task.link2_length_m, b.task.link2_length_m);
  visit("task", "surface_a_1_m", a.task.surface_a_1_m, b.task.surface_a_1_m);
  visit("task", "surface_b_rad", a.task.surface_b_rad, b.task.surface_b_rad);
  visit("task", "force_range_n", a.task.limits.force_range_n, b.task.limits.force_range_n);
  visit("task", "image_size_px", a.task.limits.image_size_px, b.task.limits.image_size_px);
  visit("task", "max_joint_speed_rad_s", a.task.limits.max_joint_speed_rad_s, b.task.limits.max_joint_speed_rad_s);
  visit_supervisor_fields(a.supervision, b.supervision,
                          [&visit](const char* key, auto& x, auto& y) { visit("supervision", key, x, y); });
}

}  // namespace vforce::app
