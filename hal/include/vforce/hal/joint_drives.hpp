// The joint drives as the control loop sees them: measured joint state in, joint torque out.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "vforce/hal/device_status.hpp"

namespace vforce::hal {

template <std::size_t Joints>
struct JointSample {
  std::int64_t t_ns = 0;  // when the positions were latched
  std::array<double, Joints> q_rad{};
  std::array<double, Joints> dq_rad_s{};
};

template <std::size_t Joints>
class JointDrives {
 public:
  // The newest joint state. Returns kOk, kNoData (no sample yet), kStale, or kFault (a drive is
  // in fault or reported a non-finite value); out is written only on kOk.
  [[nodiscard]] virtual DeviceStatus read(JointSample<Joints>& out) = 0;
  // Commands the joint torques, to act until the next command. Returns kOk, kNotReady (drives
  // not enabled, or stopped: nothing is sent), or kFault (non-finite torque: nothing is sent).
  [[nodiscard]] virtual DeviceStatus command_torque(const std::array<double, Joints>& tau_nm) = 0;
  // Zero torque and the drives' quick stop, at once. Never fails; commands after it are refused
  // with kNotReady until the drives are enabled again.
  virtual void quick_stop() = 0;

 protected:
  // Not deleted through the interface: a non-virtual destructor keeps operator delete (the heap)
  // out of bare-metal images.
  ~JointDrives() = default;
};

}  // namespace vforce::hal
