#include "vforce/sim/sim_rig.hpp"

#include <cmath>

namespace vforce::sim {
namespace {

Eigen::Vector2d as_vector(const std::array<double, 2>& a) { return {a[0], a[1]}; }
std::array<double, 2> as_array(const Eigen::Vector2d& v) { return {v(0), v(1)}; }

}  // namespace

std::unique_ptr<SimRig> SimRig::create(const setup::Scenario& scenario, std::string& error) {
  const Eigen::Vector2d start_m = model::Surface(scenario.truth.surface).point_at(scenario.task.start_r1_m);
  const std::optional<Eigen::Vector2d> q_start = model::ArmDynamics(scenario.truth.arm).inverse_kinematics(start_m);
  if (!q_start) {
    error = "task.start_r1_m: the start point is out of reach of the true arm";
    return nullptr;
  }
  return std::unique_ptr<SimRig>(new SimRig(scenario, start_m, *q_start));
}

SimRig::SimRig(const setup::Scenario& scenario, const Eigen::Vector2d& start_m, const Eigen::Vector2d& q_start)
    : task_(scenario.task),
      start_m_(start_m),
      start_q_rad_(q_start),
      plant_(scenario.truth.arm, scenario.truth.surface, scenario.contact,
             PlantState{q_start, Eigen::Vector2d::Zero()}, true),
      camera_model_(scenario.truth.camera,
                    model::CameraModel::offset_for(scenario.truth.camera, start_m,
                                            as_vector(scenario.task.start_pixel_px))),
      camera_stream_(camera_model_, scenario.camera_stream),
      encoders_(scenario.encoder),
      force_model_(scenario.force_sensor),
      // The loader guarantees the period is a whole number of nanoseconds.
      period_ns_(static_cast<std::int64_t>(std::llround(scenario.task.control_period_s * 1e9))) {
  camera_stream_.on_plant_sample(0, plant_.tool_position_m());
  sample_sensors();
}

void SimRig::sample_sensors() {
  const PlantState& s = plant_.state();
  last_joints_ = encoders_.sample(now_ns_, s.q_rad, s.dq_rad_s);
  last_force_ = force_model_.sample(now_ns_, plant_.contact_force_world_n(), s.q_rad.sum());
  last_feature_ = camera_stream_.latest(now_ns_);
}

void SimRig::advance() { step_period(false); }

void SimRig::hold() { step_period(true); }

void SimRig::step_period(bool held) {
  if (held) plant_.stop_motion();
  const std::uint32_t substeps = task_.plant_substeps;
  const double substep_s = task_.control_period_s / substeps;
  const std::int64_t substep_ns = period_ns_ / substeps;
  for (std::uint32_t i = 1; i <= substeps; ++i) {
    if (!held) plant_.integrate(held_tau_nm_, substep_s);
    // The last substep lands exactly on the next tick, whatever the rounding of T / n.
    const std::int64_t t_ns = i == substeps ? now_ns_ + period_ns_ : now_ns_ + static_cast<std::int64_t>(i) * substep_ns;
    camera_stream_.on_plant_sample(t_ns, plant_.tool_position_m());
  }
  now_ns_ += period_ns_;
  sample_sensors();
}

void SimRig::set_held_torque(const Eigen::Vector2d& tau_nm) {
  if (tau_nm.allFinite()) {
    held_tau_nm_ = tau_nm;
  } else {
    held_tau_nm_.setZero();
  }
}

hal::DeviceStatus SimJointDrives::read(hal::JointSample<2>& out) {
  const EncoderReading& s = rig_.last_joints_;
  out.t_ns = s.t_ns;
  out.q_rad = as_array(s.q_rad);
  out.dq_rad_s = as_array(s.dq_rad_s);
  return hal::DeviceStatus::kOk;
}

hal::DeviceStatus SimJointDrives::command_torque(const std::array<double, 2>& tau_nm) {
  if (stopped_) return hal::DeviceStatus::kNotReady;
  if (!std::isfinite(tau_nm[0]) || !std::isfinite(tau_nm[1])) {
    rig_.held_tau_nm_.setZero();
    return hal::DeviceStatus::kFault;
  }
  rig_.held_tau_nm_ = as_vector(tau_nm);
  return hal::DeviceStatus::kOk;
}

void SimJointDrives::quick_stop() {
  stopped_ = true;
  rig_.held_tau_nm_.setZero();
}

hal::DeviceStatus SimForceSensor::read(hal::ForceSample& out) {
  const ForceReading& s = rig_.last_force_;
  out.t_ns = s.t_ns;
  out.force_n = as_array(s.force_sensor_n);
  out.saturated = s.saturated;
  return hal::DeviceStatus::kOk;
}

hal::DeviceStatus SimFeatureCamera::read(hal::FeatureSample& out) {
  const CameraFrame& s = rig_.last_feature_;
  if (s.frame_counter == 0) return hal::DeviceStatus::kNoData;
  out.exposure_ns = s.exposure_ns;
  out.frame_counter = s.frame_counter;
  out.x_px = as_array(s.x_px);
  out.visible = s.visible;
  return hal::DeviceStatus::kOk;
}

}  // namespace vforce::sim
