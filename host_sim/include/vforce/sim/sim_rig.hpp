// The host simulator as the HAL: the true plant, encoders, force sensor and camera behind the
// HAL's device interfaces, in lockstep time. Time advances only in advance(): the devices report
// what the rig's sensors saw at the current tick, and the torque last commanded is held while
// the plant integrates to the next one.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

#include "vforce/hal/feature_camera.hpp"
#include "vforce/hal/force_sensor.hpp"
#include "vforce/hal/joint_drives.hpp"
#include "vforce/model/camera_model.hpp"
#include "vforce/sim/plant.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sensors.hpp"

namespace vforce::sim {

class SimRig;

class SimJointDrives final : public hal::JointDrives<2> {
 public:
  explicit SimJointDrives(SimRig& rig) : rig_(rig) {}
  // Always kOk: the simulated encoders never fail.
  [[nodiscard]] hal::DeviceStatus read(hal::JointSample<2>& out) override;
  // kOk; kNotReady after quick_stop(); kFault for a non-finite torque (the held torque is then 0).
  [[nodiscard]] hal::DeviceStatus command_torque(const std::array<double, 2>& tau_nm) override;
  void quick_stop() override;
  [[nodiscard]] bool stopped() const { return stopped_; }

 private:
  SimRig& rig_;
  bool stopped_ = false;
};

class SimForceSensor final : public hal::ForceSensor {
 public:
  explicit SimForceSensor(SimRig& rig) : rig_(rig) {}
  // Always kOk (saturation is flagged in the sample).
  [[nodiscard]] hal::DeviceStatus read(hal::ForceSample& out) override;

 private:
  SimRig& rig_;
};

class SimFeatureCamera final : public hal::FeatureCamera {
 public:
  explicit SimFeatureCamera(SimRig& rig) : rig_(rig) {}
  // kOk once a frame has been delivered, kNoData before.
  [[nodiscard]] hal::DeviceStatus read(hal::FeatureSample& out) override;

 private:
  SimRig& rig_;
};

class SimRig {
 public:
  // Builds the rig of the scenario with the tool at rest on the true surface at the start point.
  // Fails (null, error set) when the start point is out of the true arm's reach.
  [[nodiscard]] static std::unique_ptr<SimRig> create(const setup::Scenario& scenario, std::string& error);

  SimRig(const SimRig&) = delete;
  SimRig& operator=(const SimRig&) = delete;

  // Integrates the plant over one control period with the held torque, then samples every
  // sensor at the new tick (the devices report these samples until the next advance()).
  void advance();
  // One control period with the joints held by their brakes (a drive that is not in Operation
  // Enabled): the plant does not move and its velocity is zero; time advances and the sensors
  // sample as in advance().
  void hold();

  [[nodiscard]] std::int64_t now_ns() const { return now_ns_; }
  [[nodiscard]] const Plant& plant() const { return plant_; }
  [[nodiscard]] const model::CameraModel& camera_model() const { return camera_model_; }
  [[nodiscard]] const Eigen::Vector2d& start_point_m() const { return start_m_; }
  [[nodiscard]] const Eigen::Vector2d& start_q_rad() const { return start_q_rad_; }
  [[nodiscard]] const Eigen::Vector2d& held_torque_nm() const { return held_tau_nm_; }
  // Sets the torque held over the next advance() directly, bypassing drives(): for a coupling
  // that has its own drives (the CAN devices of can_devices.hpp, which apply what their target
  // torque says). A non-finite component holds zero torque, as command_torque() does.
  void set_held_torque(const Eigen::Vector2d& tau_nm);
  // The latest samples, as the devices last reported them (for logs).
  [[nodiscard]] const EncoderReading& last_joints() const { return last_joints_; }
  [[nodiscard]] const ForceReading& last_force() const { return last_force_; }
  [[nodiscard]] const CameraFrame& last_feature() const { return last_feature_; }

  SimJointDrives& drives() { return drives_; }
  SimForceSensor& force_sensor() { return force_device_; }
  SimFeatureCamera& camera() { return camera_device_; }

 private:
  friend class SimJointDrives;
  friend class SimForceSensor;
  friend class SimFeatureCamera;

  SimRig(const setup::Scenario& scenario, const Eigen::Vector2d& start_m, const Eigen::Vector2d& q_start);
  void sample_sensors();
  void step_period(bool held);

  setup::TaskParams task_;
  Eigen::Vector2d start_m_;
  Eigen::Vector2d start_q_rad_;
  Plant plant_;
  model::CameraModel camera_model_;
  CameraStream camera_stream_;
  EncoderModel encoders_;
  ForceSensorModel force_model_;
  std::int64_t now_ns_ = 0;
  std::int64_t period_ns_;
  Eigen::Vector2d held_tau_nm_ = Eigen::Vector2d::Zero();
  EncoderReading last_joints_;
  ForceReading last_force_;
  CameraFrame last_feature_;
  SimJointDrives drives_{*this};
  SimForceSensor force_device_{*this};
  SimFeatureCamera camera_device_{*this};
};

}  // namespace vforce::sim
