// From a scenario to what the firmware is given: its task configuration (the controller's, the
// path, the profiles; what vforce-config writes as the task file), and its initial weights as the
// blob the firmware loads. One mapping, used by the simulator, the benchmark and vforce-config.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "vforce/app/task_config.hpp"
#include "vforce/control/adaptive_config.hpp"
#include "vforce/control/image_trajectory.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/setup/weight_fit.hpp"

namespace vforce::setup {

template <typename Scalar>
[[nodiscard]] control::AdaptiveConfig<Scalar, kPaperJoints, kPaperFeatures> adaptive_config_from(
    const Scenario& scenario) {
  const auto vec = [](const std::array<double, 2>& a) { return Eigen::Matrix<Scalar, 2, 1>(Scalar(a[0]), Scalar(a[1])); };
  const auto bounds = [](const std::array<double, 2>& a) { return control::WeightBounds<Scalar>{Scalar(a[0]), Scalar(a[1])}; };
  const AdaptiveGains& g = scenario.controller.adaptive;
  control::AdaptiveConfig<Scalar, kPaperJoints, kPaperFeatures> c;
  c.alpha = Scalar(g.alpha);
  c.beta = Scalar(g.beta);
  c.gamma = Scalar(g.gamma);
  c.kappa = Scalar(g.kappa);
  c.kp = vec(g.kp);
  c.kv = vec(g.kv);
  c.k1 = Scalar(g.k1);
  c.k2 = Scalar(g.k2);
  c.k3 = Scalar(g.k3);
  c.k4 = Scalar(g.k4);
  c.l_d = Scalar(g.l_d);
  c.l_m = Scalar(g.l_m);
  c.l_x = Scalar(g.l_x);
  c.l_f = Scalar(g.l_f);
  c.leakage_target = g.leakage_target;
  c.update_direction = g.update_direction;
  c.km_bar = Scalar(g.km_bar);
  c.kf = Scalar(g.kf);
  c.switching = g.switching;
  c.switching_boundary = Scalar(g.switching_boundary);
  c.rotation = g.rotation;
  c.rotation_boundary = Scalar(g.rotation_boundary);
  c.rbf_grid = g.rbf_grid;
  c.rbf_lower_rad = vec({g.rbf_q1_range_rad[0], g.rbf_q2_range_rad[0]});
  c.rbf_upper_rad = vec({g.rbf_q1_range_rad[1], g.rbf_q2_range_rad[1]});
  c.rbf_width = Scalar(g.rbf_width);
  c.bounds_m = bounds(g.bounds_m);
  c.bounds_x = bounds(g.bounds_x);
  c.bounds_f = bounds(g.bounds_f);
  c.bounds_d = bounds(g.bounds_d);
  c.ddq_r_filter_hz = Scalar(g.ddq_r_filter_hz);
  c.feature_max_age_ns = static_cast<std::int64_t>(std::llround(g.feature_max_age_s * 1e9));
  // Ten missed ticks in a row mean the loop has stalled.
  c.dt_max_s = Scalar(10.0 * scenario.task.control_period_s);
  c.torque_limit_nm = vec(g.torque_limit_nm);
  c.singularity_threshold = Scalar(g.singularity_threshold);
  return c;
}

// The task's u_d(t) along the image path (task.xd_*).
template <typename Scalar>
[[nodiscard]] control::PathSpeedProfile<Scalar> speed_profile_from(const Scenario& scenario) {
  const TaskParams& t = scenario.task;
  const bool laps = has_laps(t);
  return {Scalar(t.start_pixel_px[0]), Scalar(t.xd_rate_px_s),
          Scalar(laps ? t.xd_lap_amplitude_px : 0.0),
          Scalar(laps ? 2.0 * std::numbers::pi / t.xd_lap_period_s : 0.0)};
}

// The task's parameters beside the controller's (the profiles, d̂'s nominal rig, the period).
[[nodiscard]] inline app::TaskParams task_params_from(const Scenario& scenario) {
  const control::PathSpeedProfile<double> speed = speed_profile_from<double>(scenario);
  const model::ArmParams& arm = scenario.nominal.arm;
  app::TaskParams p;
  p.u_start_px = speed.u_start_px;
  p.u_rate_px_s = speed.rate_px_s;
  p.u_lap_amplitude_px = speed.lap_amplitude_px;
  p.u_lap_omega_rad_s = speed.lap_omega_rad_s;
  p.lambda_d_offset_n = scenario.task.lambda_d_offset_n;
  p.lambda_d_amplitude_n = scenario.task.lambda_d_amplitude_n;
  p.lambda_d_omega_rad_s = scenario.task.lambda_d_omega_rad_s;
  p.link1_length_m = arm.link1_length_m;
  p.link2_length_m = arm.link2_length_m;
  p.surface_a_1_m = scenario.nominal.surface.a_1_m;
  p.surface_b_rad = scenario.nominal.surface.b_rad;
  p.control_period_s = scenario.task.control_period_s;
  // The sensor's range and the image as their data sheets give them: the controller is told the
  // sensor's range and the nominal camera's image size.
  p.limits.force_range_n = scenario.force_sensor.range_n;
  p.limits.image_size_px = scenario.nominal.camera.image_size_px;
  p.limits.max_joint_speed_rad_s = scenario.supervision.max_joint_speed_rad_s;
  return p;
}

// When the rig's cycle stops: the scenario's tracking limits, the contact-loss defaults.
[[nodiscard]] inline app::SupervisorConfig supervisor_config_from(const Scenario& scenario) {
  app::SupervisorConfig c;
  c.image_error_limit_px = scenario.supervision.image_error_limit_px;
  c.force_error_limit_n = scenario.supervision.force_error_limit_n;
  c.error_limit_ticks = scenario.supervision.error_limit_periods;
  return c;
}

// The task configuration of a scenario with its image path. A path longer than the firmware holds
// keeps its count in path_points (and its first kImagePathCapacity points): the task refuses it.
inline void task_config_from(const Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px,
                             app::TaskConfig& out) {
  out.controller = adaptive_config_from<double>(scenario);
  out.scalar = scenario.controller.scalar;
  out.task = task_params_from(scenario);
  out.supervision = supervisor_config_from(scenario);
  out.duration_s = scenario.task.duration_s;
  out.path_points = static_cast<std::uint32_t>(path_px.size());
  for (std::size_t i = 0; i < path_px.size() && i < out.path_px.size(); ++i) out.path_px[i] = path_px[i];
}

struct WeightBlobResult {
  std::vector<std::uint8_t> blob;  // the weight blob (format: weight_blob.hpp); empty on error
  std::string error;
};

// Fits the initial weights to the model controller.initial_weights names (nominal, or true for
// the perfectly calibrated baseline) and encodes them as the firmware receives them.
[[nodiscard]] inline WeightBlobResult initial_weight_blob(const Scenario& scenario) {
  const bool fit_true = scenario.controller.initial_weights == InitialWeights::kTrue;
  const model::RigParams& fitted = fit_true ? scenario.truth : scenario.nominal;
  const CameraOffsetResult offset = camera_offset_for_fit(scenario, fitted);
  if (!offset.offset_m) return {{}, offset.error};
  const FitResult fit = fit_initial_weights(fitted, scenario.nominal, *offset.offset_m, scenario.controller.adaptive);
  if (!fit.weights) return {{}, fit.error};
  return {encode_weight_blob(*fit.weights), ""};
}

}  // namespace vforce::setup
