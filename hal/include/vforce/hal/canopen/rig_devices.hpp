// The HAL's device interfaces on the rig's CANopen master: what the control task reads and
// commands, converted between drive/sensor units and SI here (drive_units.hpp) and nowhere else.
#pragma once

#include <cmath>

#include "vforce/hal/canopen/drive_units.hpp"
#include "vforce/hal/canopen/rig_master.hpp"
#include "vforce/hal/feature_camera.hpp"
#include "vforce/hal/force_sensor.hpp"
#include "vforce/hal/joint_drives.hpp"

namespace vforce::hal::canopen {

class RigJointDrives final : public JointDrives<RigMaster::kDrives> {
 public:
  explicit RigJointDrives(RigMaster& master) : master_(master) {}

  // kOk with the newest TPDOs (possibly from an earlier cycle, while fewer than stale_cycles were
  // missed); kNoData before the first; kStale when a drive's TPDO is stale_cycles overdue; kFault
  // when a drive reports Fault / Fault Reaction Active.
  [[nodiscard]] DeviceStatus read(JointSample<RigMaster::kDrives>& out) override {
    const ProcessImage& image = master_.image();
    for (const auto& d : image.drives) {
      if (d.cycle == 0) return DeviceStatus::kNoData;
      if (d.missed_cycles >= master_.config().stale_cycles) return DeviceStatus::kStale;
      const cia402::State state = cia402::decode_statusword(d.statusword);
      if (state == cia402::State::kFault || state == cia402::State::kFaultReactionActive) return DeviceStatus::kFault;
    }
    out.t_ns = image.drives[0].t_ns;
    for (std::size_t i = 0; i < RigMaster::kDrives; ++i) {
      const auto& d = image.drives[i];
      if (d.t_ns < out.t_ns) out.t_ns = d.t_ns;  // the older of the two latches
      out.q_rad[i] = position_rad(d.position_counts, d.units);
      out.dq_rad_s[i] = velocity_rad_s(d.velocity_counts_s, d.units);
    }
    return DeviceStatus::kOk;
  }

  // kOk (staged for this cycle's RPDOs, limited to the max torque); kNotReady unless the master
  // is operational (enabling, or stopped: nothing is staged); kFault for a non-finite torque
  // (nothing is staged: the drives get zero).
  [[nodiscard]] DeviceStatus command_torque(const std::array<double, RigMaster::kDrives>& tau_nm) override {
    if (master_.phase() != MasterPhase::kOperational) return DeviceStatus::kNotReady;
    std::array<TorqueCommand, RigMaster::kDrives> commands{};
    for (std::size_t i = 0; i < RigMaster::kDrives; ++i) {
      commands[i] = torque_command(tau_nm[i], master_.image().drives[i].units);
      if (!commands[i].valid) return DeviceStatus::kFault;
    }
    for (std::size_t i = 0; i < RigMaster::kDrives; ++i) (void)master_.stage_torque(i, commands[i].permille);
    return DeviceStatus::kOk;
  }

  // Quick stop of every drive, now. The master stays stopped: later commands get kNotReady.
  void quick_stop() override { master_.stop({MasterFault::kRequested, 0, {}, 0, master_.cycle_t_ns()}, master_.cycle_t_ns()); }

 private:
  RigMaster& master_;
};

class RigForceSensor final : public ForceSensor {
 public:
  explicit RigForceSensor(RigMaster& master) : master_(master) {}

  // kOk (saturated flagged in the sample), kNoData before the first TPDO, kStale when it is
  // stale_cycles overdue.
  [[nodiscard]] DeviceStatus read(ForceSample& out) override {
    const ProcessImage::Force& f = master_.image().force;
    if (f.cycle == 0) return DeviceStatus::kNoData;
    if (f.missed_cycles >= master_.config().stale_cycles) return DeviceStatus::kStale;
    out.t_ns = f.t_ns;
    out.force_n = {static_cast<double>(f.x_mn) / rig::kForceUnitsPerNewton,
                   static_cast<double>(f.y_mn) / rig::kForceUnitsPerNewton};
    out.saturated = (f.status & 0x01u) != 0;
    return DeviceStatus::kOk;
  }

 private:
  RigMaster& master_;
};

class RigFeatureCamera final : public FeatureCamera {
 public:
  explicit RigFeatureCamera(RigMaster& master) : master_(master) {}

  // kOk with the newest frame (visible false when the camera reports the feature out of view),
  // kNoData before the first. The caller judges staleness from exposure_ns.
  [[nodiscard]] DeviceStatus read(FeatureSample& out) override {
    const ProcessImage::Camera& c = master_.image().camera;
    if (c.frames == 0) return DeviceStatus::kNoData;
    out.exposure_ns = c.exposure_ns;
    out.frame_counter = c.frame_counter;
    out.visible = c.u != rig::kFeatureNotVisible && c.v != rig::kFeatureNotVisible;
    out.x_px = {static_cast<double>(c.u) / rig::kFeatureUnitsPerPixel,
                static_cast<double>(c.v) / rig::kFeatureUnitsPerPixel};
    return DeviceStatus::kOk;
  }

 private:
  RigMaster& master_;
};

}  // namespace vforce::hal::canopen
