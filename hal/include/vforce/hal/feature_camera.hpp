// The camera as a feature tracker: the tool's image feature (u, v) with its exposure time.
#pragma once

#include <array>
#include <cstdint>

#include "vforce/hal/device_status.hpp"

namespace vforce::hal {

struct FeatureSample {
  std::int64_t exposure_ns = 0;     // when the image was taken
  std::uint32_t frame_counter = 0;  // increments by one per frame
  std::array<double, 2> x_px{};     // v axis down
  bool visible = false;             // false: the tool is out of view and x_px is meaningless
};

class FeatureCamera {
 public:
  // The newest delivered frame. Returns kOk (visible or not: see out.visible), kNoData (no frame
  // yet) or kFault; out is written only on kOk. Staleness is judged by the caller from
  // exposure_ns, because what is too old depends on the control law.
  [[nodiscard]] virtual DeviceStatus read(FeatureSample& out) = 0;

 protected:
  // Not deleted through the interface: a non-virtual destructor keeps operator delete (the heap)
  // out of bare-metal images.
  ~FeatureCamera() = default;
};

}  // namespace vforce::hal
