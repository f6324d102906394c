// The rig's sensors as a real rig has them: every sample carries the simulated time it describes.
// Time is an input; nothing here reads a clock.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>

#include "vforce/model/camera_model.hpp"
#include "vforce/sim/gaussian_noise.hpp"
#include "vforce/model/rig_params.hpp"

namespace vforce::sim {

struct EncoderReading {
  std::int64_t t_ns = 0;
  Eigen::Vector2d q_rad = Eigen::Vector2d::Zero();
  Eigen::Vector2d dq_rad_s = Eigen::Vector2d::Zero();
};

// Joint encoders: positions quantised to counts, velocity from the backward difference of counts
// between samples through a first-order low-pass. Ideal: q and q̇ as given.
class EncoderModel {
 public:
  explicit EncoderModel(const model::EncoderParams& params);
  [[nodiscard]] EncoderReading sample(std::int64_t t_ns, const Eigen::Vector2d& q_rad,
                                   const Eigen::Vector2d& dq_rad_s);

 private:
  model::EncoderParams params_;
  bool has_previous_ = false;
  std::int64_t previous_t_ns_ = 0;
  Eigen::Vector2d previous_q_rad_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d filtered_dq_rad_s_ = Eigen::Vector2d::Zero();
};

struct ForceReading {
  std::int64_t t_ns = 0;
  Eigen::Vector2d force_sensor_n = Eigen::Vector2d::Zero();  // in the sensor's own frame
  bool saturated = false;  // an axis exceeded the range and was clipped
};

// Wrist force sensor: the force the surface exerts on the tool, expressed in the sensor frame
// (rotated by q1 + q2 + mount angle from the world frame), plus bias and Gaussian noise, clipped
// per axis at the range.
class ForceSensorModel {
 public:
  explicit ForceSensorModel(const model::ForceSensorParams& params);
  [[nodiscard]] ForceReading sample(std::int64_t t_ns, const Eigen::Vector2d& force_world_n,
                                   double link2_angle_rad);

 private:
  model::ForceSensorParams params_;
  GaussianNoise noise_;
};

struct CameraFrame {
  std::int64_t exposure_ns = 0;  // when the image was taken
  std::uint32_t frame_counter = 0;  // 1 for the first frame; 0 = no frame delivered yet
  Eigen::Vector2d x_px = Eigen::Vector2d::Zero();
  bool visible = false;  // false: the tool was outside the image; x_px is meaningless
};

// The camera as a stream: exposes a frame at the first plant sample at or after each frame time
// (k·round(1e9 / frame_rate) ns), delivers it latency_s later, with Gaussian pixel noise.
class CameraStream {
 public:
  // Keeps a reference to model, which must outlive the camera.
  CameraStream(const model::CameraModel& model, const model::CameraStreamParams& params);
  // Call at every plant sample (each integration step and t = 0) with the true tool position.
  void on_plant_sample(std::int64_t t_ns, const Eigen::Vector2d& tool_m);
  // The newest frame delivered by t_ns (exposure + latency ≤ t_ns).
  [[nodiscard]] CameraFrame latest(std::int64_t t_ns);

 private:
  const model::CameraModel& model_;
  model::CameraStreamParams params_;
  GaussianNoise noise_;
  std::int64_t frame_period_ns_;
  std::int64_t latency_ns_;
  std::int64_t next_exposure_ns_ = 0;
  std::uint32_t frames_taken_ = 0;
  std::deque<CameraFrame> in_flight_;
  CameraFrame delivered_;
};

}  // namespace vforce::sim
