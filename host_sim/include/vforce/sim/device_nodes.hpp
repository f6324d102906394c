// The rig's four CANopen nodes as the devices serve them: two CiA 402 drives, the F/T sensor and
// the camera, each on its own transport; at most one drive runs in another process and is seen
// through its RemoteDriveLink (`vforce-sim devices --drive-process N`). Every step of the timing
// model (host_sim/README.md, "Timing model") asks a node the same way, local or remote, in node
// order; a lost link makes the remote drive silent (no torque, not waited for).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

#include "vforce/hal/can/can_transport.hpp"
#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/sim/canopen/virtual_drive.hpp"
#include "vforce/sim/canopen/virtual_sensors.hpp"
#include "vforce/sim/device_faults.hpp"
#include "vforce/sim/remote_drive_link.hpp"
#include "vforce/sim/sensors.hpp"

namespace vforce::sim {

// One transport per node, in the order of rig::kDeviceNodes (drive 1, drive 2, F/T, camera). Each
// must outlive the devices; it may be a VirtualCanBus endpoint or a SocketCanTransport (a remote
// drive's: null).
using CanDevicesTransports = std::array<hal::CanTransport*, hal::canopen::rig::kDeviceCount>;

// A drive as the devices know it: the local VirtualDrive, or what the remote one last reported.
struct DriveView {
  hal::canopen::cia402::State state = hal::canopen::cia402::State::kSwitchOnDisabled;
  double applied_torque_nm = 0.0;  // what the plant gets from it now
  bool master_lost = false;
  std::optional<std::int64_t> first_quick_stop_ns;  // device time
  std::optional<std::int64_t> first_fault_ns;
};

class DeviceNodes {
 public:
  // remote: the drive that runs elsewhere (its node a drive node), or null; its transport is not
  // used (it may be null): a silent placeholder stands in its slot.
  DeviceNodes(const CanDevicesTransports& transports, std::int32_t counts_per_rev, RemoteDriveLink* remote);
  ~DeviceNodes();
  DeviceNodes(const DeviceNodes&) = delete;
  DeviceNodes& operator=(const DeviceNodes&) = delete;

  [[nodiscard]] const canopen::VirtualDrive& drive(std::size_t i) const { return i == 0 ? drive1_ : drive2_; }
  [[nodiscard]] canopen::VirtualDrive& drive(std::size_t i) { return i == 0 ? drive1_ : drive2_; }
  [[nodiscard]] const canopen::VirtualForceSensor& force_sensor() const { return force_sensor_; }
  [[nodiscard]] canopen::VirtualForceSensor& force_sensor() { return force_sensor_; }
  [[nodiscard]] const canopen::VirtualCamera& camera() const { return camera_; }
  [[nodiscard]] canopen::VirtualCamera& camera() { return camera_; }
  // In rig::kDeviceNodes order, a remote drive's slot its placeholder.
  [[nodiscard]] std::array<const canopen::CanopenDevice*, hal::canopen::rig::kDeviceCount> devices() const {
    return {&drive1_, &drive2_, &force_sensor_, &camera_};
  }
  // Node i if it is served here, else null (the remote drive).
  [[nodiscard]] canopen::CanopenDevice* local(std::size_t i);

  [[nodiscard]] bool is_remote(std::size_t i) const { return remote_ != nullptr && i == remote_index_; }
  [[nodiscard]] RemoteDriveLink* remote() const { return remote_; }
  // The remote drive is there and neither lost nor silent.
  [[nodiscard]] bool remote_live() const;
  // Notes run_ns as the time the remote drive's link was lost, if it is first found so now.
  void check_remote(std::int64_t run_ns);
  [[nodiscard]] std::optional<std::int64_t> remote_lost_ns() const { return remote_lost_ns_; }

  // Node i, local or remote: live (not silent, not lost), its SYNC pending, that SYNC's counter,
  // its 0x1019.
  [[nodiscard]] bool live(std::size_t i) const;
  [[nodiscard]] bool pending(std::size_t i) const;
  [[nodiscard]] std::optional<std::uint8_t> counter(std::size_t i) const;
  [[nodiscard]] std::uint32_t sync_overflow(std::size_t i) const;
  [[nodiscard]] DriveView drive_view(std::size_t i) const;
  // Node i's counters, a remote drive's as last reported.
  [[nodiscard]] canopen::DeviceCounters counters(std::size_t i) const;
  [[nodiscard]] std::uint64_t total_resets() const;
  [[nodiscard]] std::uint64_t frames_addressed() const;

  // In node order (the boot-up messages keep it), then check_remote(run_ns).
  void power_on(std::int64_t now_ns, std::int64_t run_ns);
  // The local drives' joint states from the rig's encoder sample (the remote's goes with its
  // complete_sync request).
  void set_joint_states(const EncoderReading& joints);
  // Completes the pending SYNC on the camera, drive 1, drive 2, then the F/T sensor LAST: a
  // master knows a cycle's data is complete when the F/T TPDO is in.
  void complete_sync(std::int64_t now_ns, const EncoderReading& joints);
  // Every node's heartbeats, in node order, the remote's included (at a SYNC).
  void service_heartbeats(std::int64_t now_ns);
  // The local nodes' heartbeats (between SYNCs: the remote drive runs its own).
  void service_local_heartbeats(std::int64_t now_ns);
  // A fault that acts on a node (acts_on_node): on the local device, or a request over the link.
  void apply_fault(const DeviceFault& fault, std::int64_t now_ns, std::int64_t run_ns);

 private:
  class NullTransport;

  RemoteDriveLink* remote_;
  std::size_t remote_index_;                       // the remote drive's (0, 1)
  std::unique_ptr<NullTransport> null_transport_;  // the remote drive's placeholder's
  std::optional<std::int64_t> remote_lost_ns_;
  canopen::VirtualDrive drive1_;
  canopen::VirtualDrive drive2_;
  canopen::VirtualForceSensor force_sensor_;
  canopen::VirtualCamera camera_;
};

}  // namespace vforce::sim
