// A CiA 402 joint drive in cyclic synchronous torque mode, as the host simulator's stand-in for a
// real one: the drive state machine, encoder counts, a torque in per-mille of the rated torque
// limited by the max torque, and a quick stop when the master's heartbeat is lost.
// The simulator gives it the joint's true state before each SYNC and takes the torque it applies.
// A silent drive (CanopenDevice::set_silent) applies no torque: a dead drive's power stage is off.
#pragma once

#include <cstdint>
#include <optional>

#include "vforce/hal/canopen/cia402.hpp"
#include "vforce/hal/canopen/drive_units.hpp"
#include "vforce/sim/canopen/canopen_device.hpp"

namespace vforce::sim::canopen {

namespace cia402 = hal::canopen::cia402;

inline constexpr std::uint32_t kCia402ServoDeviceType = 0x0002'0192;

// The rig's joint drives (sim/can_devices.hpp): a 20 Nm rated torque (0x6076 = 20000 mNm), so one
// per-mille step of the target torque is 20 mNm, and a max torque of 2500 ‰ = 50 Nm by default
// (0x6072; the master writes its own at configuration). The encoder resolution is the scenario's.
inline constexpr double kRigDriveRatedTorqueNm = 20.0;
inline constexpr std::uint16_t kRigDriveMaxTorquePermille = 2500;
[[nodiscard]] inline hal::canopen::DriveUnits rig_drive_units(std::int32_t counts_per_rev) {
  return {counts_per_rev, kRigDriveRatedTorqueNm, kRigDriveMaxTorquePermille};
}

class VirtualDrive final : public CanopenDevice {
 public:
  VirtualDrive(CanTransport& bus, NodeId node, const hal::canopen::DriveUnits& units);

  // The joint's true state now [rad, rad/s]; latched into 0x6064/0x606C at the next SYNC.
  void set_joint_state(double q_rad, double dq_rad_s);
  // The torque the drive applies to the joint [Nm]: the target torque limited to ±0x6072 while
  // Operation Enabled in cyclic synchronous torque mode (and not silent), else 0.
  [[nodiscard]] double applied_torque_nm() const;
  [[nodiscard]] cia402::State state() const { return state_; }
  [[nodiscard]] bool master_lost() const { return master_lost_; }
  [[nodiscard]] const hal::canopen::DriveUnits& units() const { return units_; }
  // Raise a drive fault (e.g. over-current): fault reaction, EMCY, zero torque. Error code 0
  // sends the generic error 0x1000.
  void raise_fault(std::uint16_t error_code, std::int64_t now_ns);
  // When the drive first entered Quick Stop Active / Fault (empty: never), in device time.
  [[nodiscard]] std::optional<std::int64_t> first_quick_stop_ns() const { return first_quick_stop_ns_; }
  [[nodiscard]] std::optional<std::int64_t> first_fault_ns() const { return first_fault_ns_; }

 protected:
  void on_sync(std::int64_t now_ns) override;
  void on_rpdo(int pdo, std::int64_t now_ns) override;
  void on_master_lost(std::int64_t now_ns) override;
  void on_nmt(NmtState state, std::int64_t now_ns) override;
  void on_sdo_write(ObjectAddress at, std::int64_t now_ns) override;

 private:
  void apply_controlword(std::int64_t now_ns);
  void publish_state(std::int64_t now_ns);

  hal::canopen::DriveUnits units_;
  cia402::State state_ = cia402::State::kSwitchOnDisabled;
  double q_rad_ = 0.0;
  double dq_rad_s_ = 0.0;
  bool master_lost_ = false;
  std::optional<std::int64_t> first_quick_stop_ns_;
  std::optional<std::int64_t> first_fault_ns_;
};

}  // namespace vforce::sim::canopen
