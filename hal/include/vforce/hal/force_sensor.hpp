// The wrist force/torque sensor: the contact force in the sensor's own frame.
#pragma once

#include <array>
#include <cstdint>

#include "vforce/hal/device_status.hpp"

namespace vforce::hal {

struct ForceSample {
  std::int64_t t_ns = 0;
  std::array<double, 2> force_n{};  // in the sensor frame
  bool saturated = false;           // an axis hit the sensor's range: the value is clipped
};

class ForceSensor {
 public:
  // The newest reading. Returns kOk, kNoData, kStale or kFault; out is written only on kOk
  // (a saturated reading is kOk with saturated set: the caller decides what to do with it).
  [[nodiscard]] virtual DeviceStatus read(ForceSample& out) = 0;

 protected:
  // Not deleted through the interface: a non-virtual destructor keeps operator delete (the heap)
  // out of bare-metal images.
  ~ForceSensor() = default;
};

}  // namespace vforce::hal
