// The host simulator's force/torque sensor and camera as CANopen nodes.
//   F/T sensor: the force vector in its own frame, in mN, sampled on SYNC (TPDO), a saturation
//     flag and a sample counter, and a tare command by SDO (write 1 to 0x2010).
//   Camera: the feature (u, v) in 1/64 px, a frame counter and the frame's age in µs (how long before
//     the PDO was sent the image was exposed: the master needs no clock shared with the camera),
//     sent as soon as a frame is ready (event-driven TPDOs), not on SYNC. A feature out of view
//     reads u = v = INT32_MIN (rig::kFeatureNotVisible), which no visible feature can (the values
//     saturate at ±INT32_MAX), so a master needs no second PDO for 0x2103.
// Objects (manufacturer area): 0x2000:1/2 force x/y [mN, i32], 0x2001 status (bit 0 saturated),
// 0x2002 sample counter (u16), 0x2010 tare (u8, write 1); 0x2100:1/2 u/v [1/64 px, i32],
// 0x2101 frame counter (u32), 0x2102 frame age [µs, u32], 0x2103 visible (u8).
// The units are the rig's (hal/canopen/rig_layout.hpp).
#pragma once

#include <array>
#include <cstdint>

#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/sim/canopen/canopen_device.hpp"

namespace vforce::sim::canopen {

inline constexpr std::uint32_t kGenericIoDeviceType = 0x0000'0000;  // no CiA device profile
inline constexpr double kFeatureUnitsPerPixel = hal::canopen::rig::kFeatureUnitsPerPixel;
inline constexpr double kForceUnitsPerNewton = hal::canopen::rig::kForceUnitsPerNewton;

class VirtualForceSensor final : public CanopenDevice {
 public:
  VirtualForceSensor(CanTransport& bus, NodeId node);
  // The reading of this instant, in the sensor frame [N]; latched into the TPDO objects at SYNC.
  void set_reading(const std::array<double, 2>& force_n, bool saturated);
  // What a tare removed (the reading at the moment of the tare) [N].
  [[nodiscard]] const std::array<double, 2>& tare_offset_n() const { return tare_n_; }

 protected:
  void on_sync(std::int64_t now_ns) override;
  void on_sdo_write(ObjectAddress at, std::int64_t now_ns) override;

 private:
  std::array<double, 2> force_n_{};
  std::array<double, 2> tare_n_{};
  bool saturated_ = false;
  std::uint16_t samples_ = 0;
};

class VirtualCamera final : public CanopenDevice {
 public:
  VirtualCamera(CanTransport& bus, NodeId node);
  // A frame exposed at exposure_ns is ready at now_ns (the camera's clock): puts it into the
  // objects and sends the event-driven TPDOs at once. Not visible: u and v are
  // rig::kFeatureNotVisible, x_px is ignored. The age saturates at 0 and UINT32_MAX µs.
  void frame_ready(std::uint32_t frame_counter, std::int64_t exposure_ns, std::int64_t now_ns,
                   const std::array<double, 2>& x_px, bool visible);
};

}  // namespace vforce::sim::canopen
