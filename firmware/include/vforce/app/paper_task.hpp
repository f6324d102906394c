// The paper's task as the firmware builds it: the planar two-link rig (2 joints, 2 image
// features), 40 RBF neurons, an image path of up to 1024 points. One set of sizes for vforce-fw,
// the host simulator's set-up and the replay images.
#pragma once

#include <cstddef>

#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/law_signs.hpp"

namespace vforce::app {

inline constexpr int kPaperJoints = 2;
inline constexpr int kPaperFeatures = 2;
inline constexpr int kPaperNeurons = 40;
inline constexpr std::size_t kImagePathCapacity = 1024;  // points the firmware's path can hold

template <typename Scalar, typename Signs = control::CorrectedSigns>
using PaperTask = VisionForceTask<Scalar, kPaperNeurons, kImagePathCapacity, Signs>;

static_assert(PaperTask<double>::kJoints == kPaperJoints && PaperTask<double>::kFeatures == kPaperFeatures);

}  // namespace vforce::app
