#include "vforce/sim/sensors.hpp"

#include <cmath>
#include <cstddef>
#include <numbers>

namespace vforce::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kSecondsPerNs = 1e-9;
constexpr double kNsPerSecond = 1e9;

Eigen::Vector2d quantise_rad(const Eigen::Vector2d& q_rad, std::uint32_t counts_per_rev) {
  const double counts_per_rad = static_cast<double>(counts_per_rev) / kTwoPi;
  const double rad_per_count = kTwoPi / static_cast<double>(counts_per_rev);
  Eigen::Vector2d quantised_rad;
  for (Eigen::Index joint = 0; joint < 2; ++joint) {
    const long long counts = std::llround(q_rad(joint) * counts_per_rad);
    quantised_rad(joint) = static_cast<double>(counts) * rad_per_count;
  }
  return quantised_rad;
}

// Rot(φ)ᵀ·f: a world vector seen from a frame rotated by φ.
Eigen::Vector2d world_to_frame(const Eigen::Vector2d& v_world, double frame_angle_rad) {
  const double c = std::cos(frame_angle_rad);
  const double s = std::sin(frame_angle_rad);
  return {c * v_world.x() + s * v_world.y(), -s * v_world.x() + c * v_world.y()};
}

// Clips each axis to ±range; true if any axis had to be clipped.
bool clip_to_range(Eigen::Vector2d& force_n, double range_n) {
  bool clipped = false;
  for (Eigen::Index axis = 0; axis < 2; ++axis) {
    if (std::abs(force_n(axis)) > range_n) {
      force_n(axis) = std::copysign(range_n, force_n(axis));
      clipped = true;
    }
  }
  return clipped;
}

// Independent N(0, std²) per axis, u then v. A zero std draws nothing, so an ideal sensor is exact
// and does not advance the stream.
Eigen::Vector2d noise_sample(GaussianNoise& noise, double std_dev) {
  if (!(std_dev > 0.0)) {
    return Eigen::Vector2d::Zero();
  }
  const double first = noise.next();
  const double second = noise.next();
  return {std_dev * first, std_dev * second};
}

std::int64_t frame_period_ns(double frame_rate_hz) {
  // At least 1 ns, so the exposure schedule always advances.
  const auto period_ns = static_cast<std::int64_t>(std::llround(kNsPerSecond / frame_rate_hz));
  return period_ns > 0 ? period_ns : 1;
}

// Delivery cannot precede exposure; a negative latency is read as none.
std::int64_t latency_ns(double latency_s) {
  const auto delay_ns = static_cast<std::int64_t>(std::llround(latency_s * kNsPerSecond));
  return delay_ns > 0 ? delay_ns : 0;
}

}  // namespace

EncoderModel::EncoderModel(const model::EncoderParams& params) : params_(params) {}

// The first sample has no predecessor to difference against, so it reports q̇ = 0 and the filter
// starts from rest: a joint already moving at t = 0 shows a first-order rise to its speed.
EncoderReading EncoderModel::sample(std::int64_t t_ns, const Eigen::Vector2d& q_rad,
                                 const Eigen::Vector2d& dq_rad_s) {
  if (params_.ideal) {
    return {t_ns, q_rad, dq_rad_s};
  }
  const Eigen::Vector2d q_meas_rad = quantise_rad(q_rad, params_.counts_per_rev);
  if (!has_previous_) {
    has_previous_ = true;
    previous_t_ns_ = t_ns;
    previous_q_rad_ = q_meas_rad;
    filtered_dq_rad_s_.setZero();
    return {t_ns, q_meas_rad, filtered_dq_rad_s_};
  }
  const std::int64_t dt_ns = t_ns - previous_t_ns_;
  // A repeated (or out-of-order) time has no defined difference quotient: hold the estimate and
  // keep differencing against the last sample that advanced time.
  if (dt_ns <= 0) {
    return {t_ns, q_meas_rad, filtered_dq_rad_s_};
  }
  const double dt_s = static_cast<double>(dt_ns) * kSecondsPerNs;
  const Eigen::Vector2d raw_dq_rad_s = (q_meas_rad - previous_q_rad_) / dt_s;
  // Exact discretisation of τ·ẏ = u − y for u held over dt, valid for any (varying) dt; expm1
  // keeps 1 − exp(−x) accurate when fc·dt is small.
  const double alpha = -std::expm1(-kTwoPi * params_.velocity_filter_hz * dt_s);
  filtered_dq_rad_s_ += alpha * (raw_dq_rad_s - filtered_dq_rad_s_);
  previous_t_ns_ = t_ns;
  previous_q_rad_ = q_meas_rad;
  return {t_ns, q_meas_rad, filtered_dq_rad_s_};
}

ForceSensorModel::ForceSensorModel(const model::ForceSensorParams& params)
    : params_(params), noise_(params.noise_seed) {}

ForceReading ForceSensorModel::sample(std::int64_t t_ns, const Eigen::Vector2d& force_world_n,
                                     double link2_angle_rad) {
  Eigen::Vector2d force_sensor_n =
      world_to_frame(force_world_n, link2_angle_rad + params_.mount_angle_rad);
  force_sensor_n += Eigen::Vector2d(params_.bias_n[0], params_.bias_n[1]);
  force_sensor_n += noise_sample(noise_, params_.noise_std_n);
  // Bias and noise go in before the clip: the strain gauge saturates on what it actually reads.
  const bool saturated = clip_to_range(force_sensor_n, params_.range_n);
  return {t_ns, force_sensor_n, saturated};
}

CameraStream::CameraStream(const model::CameraModel& model, const model::CameraStreamParams& params)
    : model_(model),
      params_(params),
      noise_(params.noise_seed),
      frame_period_ns_(frame_period_ns(params.frame_rate_hz)),
      latency_ns_(latency_ns(params.latency_s)) {}

void CameraStream::on_plant_sample(std::int64_t t_ns, const Eigen::Vector2d& tool_m) {
  if (t_ns < next_exposure_ns_) {
    return;
  }
  ++frames_taken_;
  const Eigen::Vector2d x_px = model_.project(tool_m);
  CameraFrame frame;
  frame.exposure_ns = t_ns;  // the sample the shutter actually saw, not the nominal frame time
  frame.frame_counter = frames_taken_;
  // Visibility is a property of where the tool is, not of the noise on its measured position.
  frame.visible = model_.in_image(x_px);
  frame.x_px = x_px + noise_sample(noise_, params_.pixel_noise_std_px);
  in_flight_.push_back(frame);

  // Skip every frame time up to t: after a gap between samples the camera takes one frame, not a
  // burst of the ones it missed.
  const std::int64_t frames_due = (t_ns - next_exposure_ns_) / frame_period_ns_ + 1;
  next_exposure_ns_ += frames_due * frame_period_ns_;

  // Each frame time admits at most one exposure, so no more than latency/period + 2 frames can be
  // undelivered at t; one more already-deliverable frame must survive for latest(). Anything older
  // is superseded by a newer deliverable frame, so dropping it changes nothing latest() returns.
  const auto max_in_flight = static_cast<std::size_t>(latency_ns_ / frame_period_ns_ + 3);
  while (in_flight_.size() > max_in_flight) {
    in_flight_.pop_front();
  }
}

CameraFrame CameraStream::latest(std::int64_t t_ns) {
  // Frames are queued in exposure order and share one latency, so they arrive in that order too.
  while (!in_flight_.empty() && in_flight_.front().exposure_ns + latency_ns_ <= t_ns) {
    delivered_ = in_flight_.front();
    in_flight_.pop_front();
  }
  return delivered_;
}

}  // namespace vforce::sim
