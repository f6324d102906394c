// The HAL's devices played back from a recording: each read answers what the recorded tick's
// read answered; the commanded torque is kept for the caller to compare.
#pragma once

#include <array>
#include <cmath>

#include "vforce/hal/feature_camera.hpp"
#include "vforce/hal/force_sensor.hpp"
#include "vforce/hal/joint_drives.hpp"
#include "vforce/replay/recording.hpp"

namespace vforce::replay {

class ReplayJointDrives final : public hal::JointDrives<kRecordedJoints> {
 public:
  void present(const RecordedTick& tick) {
    tick_ = &tick;
    commanded_nm_ = {};
  }
  // Returns the recorded status (kNoData before the first tick is presented).
  [[nodiscard]] hal::DeviceStatus read(hal::JointSample<kRecordedJoints>& out) override {
    if (tick_ == nullptr) return hal::DeviceStatus::kNoData;
    if (tick_->joints_status != hal::DeviceStatus::kOk) return tick_->joints_status;
    out = tick_->joints;
    return hal::DeviceStatus::kOk;
  }
  // Returns kOk, or kFault for a non-finite torque (not kept), as a drive would.
  [[nodiscard]] hal::DeviceStatus command_torque(const std::array<double, kRecordedJoints>& tau_nm) override {
    for (const double tau : tau_nm) {
      if (!std::isfinite(tau)) return hal::DeviceStatus::kFault;
    }
    commanded_nm_ = tau_nm;
    return hal::DeviceStatus::kOk;
  }
  void quick_stop() override { commanded_nm_ = {}; }
  [[nodiscard]] const std::array<double, kRecordedJoints>& commanded_nm() const { return commanded_nm_; }

 private:
  const RecordedTick* tick_ = nullptr;
  std::array<double, kRecordedJoints> commanded_nm_{};
};

class ReplayForceSensor final : public hal::ForceSensor {
 public:
  void present(const RecordedTick& tick) { tick_ = &tick; }
  // Returns the recorded status (kNoData before the first tick is presented).
  [[nodiscard]] hal::DeviceStatus read(hal::ForceSample& out) override {
    if (tick_ == nullptr) return hal::DeviceStatus::kNoData;
    if (tick_->force_status != hal::DeviceStatus::kOk) return tick_->force_status;
    out = tick_->force;
    return hal::DeviceStatus::kOk;
  }

 private:
  const RecordedTick* tick_ = nullptr;
};

class ReplayFeatureCamera final : public hal::FeatureCamera {
 public:
  void present(const RecordedTick& tick) { tick_ = &tick; }
  // Returns the recorded status (kNoData before the first tick is presented).
  [[nodiscard]] hal::DeviceStatus read(hal::FeatureSample& out) override {
    if (tick_ == nullptr) return hal::DeviceStatus::kNoData;
    if (tick_->camera_status != hal::DeviceStatus::kOk) return tick_->camera_status;
    out = tick_->feature;
    return hal::DeviceStatus::kOk;
  }

 private:
  const RecordedTick* tick_ = nullptr;
};

}  // namespace vforce::replay
