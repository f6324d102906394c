#include "vforce/sim/canopen/virtual_sensors.hpp"

#include <algorithm>
#include <cmath>

namespace vforce::sim::canopen {

namespace {
constexpr ObjectAddress kForceX{0x2000, 1};
constexpr ObjectAddress kForceY{0x2000, 2};
constexpr ObjectAddress kForceStatus{0x2001, 0};
constexpr ObjectAddress kForceSamples{0x2002, 0};
constexpr ObjectAddress kTare{0x2010, 0};
constexpr ObjectAddress kFeatureU{0x2100, 1};
constexpr ObjectAddress kFeatureV{0x2100, 2};
constexpr ObjectAddress kFrameCounter{0x2101, 0};
constexpr ObjectAddress kFrameAgeUs{0x2102, 0};
constexpr ObjectAddress kVisible{0x2103, 0};

// A physical value in integer units, saturated to the int32 range rather than wrapped.
std::uint32_t fixed_point(double value, double units_per_value) {
  const double scaled = std::round(value * units_per_value);
  const double bound = 2147483647.0;
  const double clamped = std::isfinite(scaled) ? (scaled > bound ? bound : (scaled < -bound ? -bound : scaled)) : 0.0;
  return static_cast<std::uint32_t>(static_cast<std::int32_t>(clamped));
}
}  // namespace

VirtualForceSensor::VirtualForceSensor(CanTransport& bus, NodeId node)
    : CanopenDevice(bus, node, kGenericIoDeviceType, "force/torque sensor " + std::to_string(node)) {
  od_.add({0x2000, 0}, {"Force: entries", 1, Access::kConst, 2});
  od_.add(kForceX, {"Force x [mN]", 4, Access::kReadOnly, 0, true, true});
  od_.add(kForceY, {"Force y [mN]", 4, Access::kReadOnly, 0, true, true});
  od_.add(kForceStatus, {"Status (bit 0: saturated)", 1, Access::kReadOnly, 0, true});
  od_.add(kForceSamples, {"Sample counter", 2, Access::kReadOnly, 0, true});
  od_.add(kTare, {"Tare (write 1)", 1, Access::kWriteOnly, 0});
}

void VirtualForceSensor::set_reading(const std::array<double, 2>& force_n, bool saturated) {
  force_n_ = force_n;
  saturated_ = saturated;
}

void VirtualForceSensor::on_sync(std::int64_t /*now_ns*/) {
  od_.set(kForceX, fixed_point(force_n_[0] - tare_n_[0], kForceUnitsPerNewton));
  od_.set(kForceY, fixed_point(force_n_[1] - tare_n_[1], kForceUnitsPerNewton));
  od_.set(kForceStatus, saturated_ ? 1u : 0u);
  od_.set(kForceSamples, ++samples_);
}

void VirtualForceSensor::on_sdo_write(ObjectAddress at, std::int64_t /*now_ns*/) {
  if (at == kTare && od_.get(kTare) == 1) tare_n_ = force_n_;
}

VirtualCamera::VirtualCamera(CanTransport& bus, NodeId node)
    : CanopenDevice(bus, node, kGenericIoDeviceType, "camera " + std::to_string(node)) {
  od_.add({0x2100, 0}, {"Feature: entries", 1, Access::kConst, 2});
  od_.add(kFeatureU, {"Feature u [1/64 px]", 4, Access::kReadOnly, 0, true, true});
  od_.add(kFeatureV, {"Feature v [1/64 px]", 4, Access::kReadOnly, 0, true, true});
  od_.add(kFrameCounter, {"Frame counter", 4, Access::kReadOnly, 0, true});
  od_.add(kFrameAgeUs, {"Frame age [us]", 4, Access::kReadOnly, 0, true});
  od_.add(kVisible, {"Feature visible", 1, Access::kReadOnly, 0, true});
}

void VirtualCamera::frame_ready(std::uint32_t frame_counter, std::int64_t exposure_ns, std::int64_t now_ns,
                                const std::array<double, 2>& x_px, bool visible) {
  constexpr auto kNotVisible = static_cast<std::uint32_t>(hal::canopen::rig::kFeatureNotVisible);
  od_.set(kFeatureU, visible ? fixed_point(x_px[0], kFeatureUnitsPerPixel) : kNotVisible);
  od_.set(kFeatureV, visible ? fixed_point(x_px[1], kFeatureUnitsPerPixel) : kNotVisible);
  od_.set(kFrameCounter, frame_counter);
  const std::int64_t age_us = std::clamp<std::int64_t>((now_ns - exposure_ns) / 1000, 0, INT64_C(0xFFFFFFFF));
  od_.set(kFrameAgeUs, static_cast<std::uint32_t>(age_us));
  od_.set(kVisible, visible ? 1u : 0u);
  for (int pdo = 1; pdo <= kPdoCount; ++pdo) {
    const auto comm = static_cast<std::uint16_t>(0x1800 + pdo - 1);
    if (od_.get({comm, 2}) >= 254) send_tpdo(pdo);  // event-driven: on every frame
  }
}

}  // namespace vforce::sim::canopen
