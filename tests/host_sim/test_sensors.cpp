// The rig's sensors through their public API: encoders, the wrist force sensor, the seeded noise
// source and the virtual camera stream. Times are integers in ns, as the models take them.
#include "vforce/sim/sensors.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include "vforce/model/camera_model.hpp"
#include "vforce/sim/gaussian_noise.hpp"
#include "vforce/model/rig_params.hpp"

namespace vforce::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr std::int64_t kNsPerMs = 1'000'000;

struct SampleStats {
  double mean = 0.0;
  double std_dev = 0.0;
};

SampleStats stats_of(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  double sum_sq = 0.0;
  for (const double v : values) sum_sq += (v - mean) * (v - mean);
  return {mean, std::sqrt(sum_sq / static_cast<double>(values.size() - 1))};
}

// ---------------------------------------------------------------------------------------------
// Encoders

model::EncoderParams quantised_encoder(std::uint32_t counts_per_rev, double filter_hz) {
  model::EncoderParams params;
  params.ideal = false;
  params.counts_per_rev = counts_per_rev;
  params.velocity_filter_hz = filter_hz;
  return params;
}

double rad_per_count(std::uint32_t counts_per_rev) {
  return kTwoPi / static_cast<double>(counts_per_rev);
}

TEST(EncoderModel, IdealPassesStateThroughExactly) {
  EncoderModel encoder(model::EncoderParams{});  // ideal by default
  const Eigen::Vector2d q_rad(0.123456789012345, -2.718281828459045);
  const Eigen::Vector2d dq_rad_s(3.3, -0.001);
  for (const std::int64_t t_ns :
       {std::int64_t{0}, std::int64_t{1'000'000}, std::int64_t{1'000'000}}) {
    const EncoderReading sample = encoder.sample(t_ns, q_rad, dq_rad_s);
    EXPECT_EQ(sample.t_ns, t_ns);
    EXPECT_EQ(sample.q_rad, q_rad);
    EXPECT_EQ(sample.dq_rad_s, dq_rad_s);
  }
}

TEST(EncoderModel, QuantisationErrorIsAtMostHalfACount) {
  constexpr std::uint32_t kCpr = 1u << 19;
  EncoderModel encoder(quantised_encoder(kCpr, 200.0));
  const double count_rad = rad_per_count(kCpr);
  // q·cpr/2π is rounded to ~1e-10 counts at |q| ≤ 10 rad, so a value on a half-count boundary may
  // round either way: allow 1e-9 counts beyond the half.
  const double bound_rad = (0.5 + 1e-9) * count_rad;
  double worst_rad = 0.0;
  for (int i = 0; i < 20000; ++i) {
    // An irrational step walks through every phase of the count grid; ±10 rad covers multi-turn.
    const double q1_rad = -10.0 + 1e-3 * std::numbers::sqrt2 * i;
    const Eigen::Vector2d q_rad(q1_rad, -0.5 * q1_rad);
    const EncoderReading sample = encoder.sample(i * kNsPerMs, q_rad, Eigen::Vector2d::Zero());
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double error_rad = std::abs(sample.q_rad(j) - q_rad(j));
      EXPECT_LE(error_rad, bound_rad) << "q = " << q_rad(j);
      worst_rad = std::max(worst_rad, error_rad);
      // The reading is a whole number of counts.
      const double counts = sample.q_rad(j) / count_rad;
      EXPECT_NEAR(counts, std::round(counts), 1e-6);
    }
  }
  // The sweep reaches near the worst case, so the reading really is quantised.
  EXPECT_GT(worst_rad, 0.45 * count_rad);
}

TEST(EncoderModel, CoarseEncoderRoundsToNearestCount) {
  // 16 counts/rev: one count is π/8 = 0.3927 rad.
  EncoderModel encoder(quantised_encoder(16, 200.0));
  const EncoderReading sample =
      encoder.sample(0, Eigen::Vector2d(0.19, 0.21), Eigen::Vector2d::Zero());
  EXPECT_DOUBLE_EQ(sample.q_rad(0), 0.0);
  EXPECT_DOUBLE_EQ(sample.q_rad(1), std::numbers::pi / 8.0);
  const EncoderReading negative =
      encoder.sample(kNsPerMs, Eigen::Vector2d(-0.6, -0.5), Eigen::Vector2d::Zero());
  EXPECT_DOUBLE_EQ(negative.q_rad(0), -2.0 * std::numbers::pi / 8.0);
  EXPECT_DOUBLE_EQ(negative.q_rad(1), -std::numbers::pi / 8.0);
}

TEST(EncoderModel, FirstSampleReportsZeroVelocity) {
  EncoderModel encoder(quantised_encoder(1u << 19, 200.0));
  // No previous sample to difference against: the plant's q̇ is not a measurement and is ignored.
  const EncoderReading sample =
      encoder.sample(5 * kNsPerMs, Eigen::Vector2d(0.3, 0.4), Eigen::Vector2d(7.0, -7.0));
  EXPECT_EQ(sample.t_ns, 5 * kNsPerMs);
  EXPECT_EQ(sample.dq_rad_s, Eigen::Vector2d::Zero());
}

TEST(EncoderModel, VelocityOfConstantRampConvergesToTrueVelocity) {
  constexpr std::uint32_t kCpr = 1u << 19;
  EncoderModel encoder(quantised_encoder(kCpr, 200.0));
  const Eigen::Vector2d velocity_rad_s(1.0, -2.5);
  const Eigen::Vector2d start_rad(0.1, 1.3);
  constexpr double kDtS = 1e-3;
  // Each backward difference is off by at most one count over dt (half a count at either end);
  // once the start-from-rest transient (1 − α)ⁿ has died (α = 1 − exp(−2π·200·1e-3) = 0.715, so
  // (1 − α)⁵⁰ ≈ 1e-27) the filter output is a weighted average of such differences.
  const double bound_rad_s = rad_per_count(kCpr) / kDtS;
  for (int n = 0; n <= 200; ++n) {
    const double t_s = n * kDtS;
    // dq is passed as zero on purpose: the estimate must come from the counts alone.
    const EncoderReading sample =
        encoder.sample(n * kNsPerMs, start_rad + velocity_rad_s * t_s, Eigen::Vector2d::Zero());
    if (n >= 50) {
      EXPECT_NEAR(sample.dq_rad_s(0), velocity_rad_s(0), bound_rad_s) << "n = " << n;
      EXPECT_NEAR(sample.dq_rad_s(1), velocity_rad_s(1), bound_rad_s) << "n = " << n;
    }
  }
}

// Feeds a ramp that advances by exactly counts_per_tick counts every tick of tick_ns, starting
// at rest at t = 0; the raw difference quotient is then a clean step to ω at t = 0⁺ and the
// filtered estimate must be the continuous first-order step response ω·(1 − exp(−2π·fc·t)).
void expect_first_order_step(const std::vector<int>& ticks_per_sample, std::int64_t tick_ns,
                             int counts_per_tick) {
  constexpr std::uint32_t kCpr = 1u << 19;
  constexpr double kFilterHz = 200.0;
  EncoderModel encoder(quantised_encoder(kCpr, kFilterHz));
  const double count_rad = rad_per_count(kCpr);
  const double velocity_rad_s = counts_per_tick * count_rad / (static_cast<double>(tick_ns) * 1e-9);
  std::int64_t ticks = 0;
  const EncoderReading first = encoder.sample(0, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero());
  EXPECT_EQ(first.dq_rad_s, Eigen::Vector2d::Zero());
  for (const int step_ticks : ticks_per_sample) {
    ticks += step_ticks;
    const double counts = static_cast<double>(ticks * counts_per_tick);
    const Eigen::Vector2d q_rad(counts * count_rad, -counts * count_rad);
    const std::int64_t t_ns = ticks * tick_ns;
    const EncoderReading sample = encoder.sample(t_ns, q_rad, Eigen::Vector2d::Zero());
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    const double expected_rad_s = velocity_rad_s * (1.0 - std::exp(-kTwoPi * kFilterHz * t_s));
    // Only the rounding of q and of the difference quotient (~1e-14 relative) separates them.
    EXPECT_NEAR(sample.dq_rad_s(0), expected_rad_s, 1e-9 * velocity_rad_s) << "t = " << t_ns;
    EXPECT_NEAR(sample.dq_rad_s(1), -expected_rad_s, 1e-9 * velocity_rad_s) << "t = " << t_ns;
  }
}

TEST(EncoderModel, VelocityFilterStepMatchesFirstOrderResponse) {
  // 10 kHz samples, 3 counts each (ω ≈ 0.36 rad/s), for 10 ms ≈ 12.6 time constants.
  expect_first_order_step(std::vector<int>(100, 1), 100'000, 3);
}

TEST(EncoderModel, VelocityFilterIsExactForIrregularSampleTimes) {
  // Steps of 50, 150, 100, 350, 50, 200 µs …: a filter with a fixed α would drift off the curve.
  constexpr std::array<int, 6> kPattern{1, 3, 2, 7, 1, 4};
  std::vector<int> ticks;
  for (std::size_t i = 0; i < 40; ++i) ticks.push_back(kPattern[i % kPattern.size()]);
  expect_first_order_step(ticks, 50'000, 5);
}

TEST(EncoderModel, RepeatedTimeHoldsVelocityAndLaterSamplesAreUnaffected) {
  const model::EncoderParams params = quantised_encoder(1u << 19, 200.0);
  EncoderModel with_repeat(params);
  EncoderModel reference(params);
  const auto ramp_rad = [](int n) { return Eigen::Vector2d(0.002 * n, -0.001 * n); };
  for (int n = 0; n <= 20; ++n) {
    const EncoderReading expected =
        reference.sample(n * kNsPerMs, ramp_rad(n), Eigen::Vector2d::Zero());
    const EncoderReading actual =
        with_repeat.sample(n * kNsPerMs, ramp_rad(n), Eigen::Vector2d::Zero());
    EXPECT_EQ(actual.dq_rad_s, expected.dq_rad_s) << "n = " << n;
    if (n == 10) {
      // The same instant again (with a different, even non-physical, position): no dt to divide by.
      const EncoderReading repeated =
          with_repeat.sample(n * kNsPerMs, ramp_rad(n + 5), Eigen::Vector2d::Zero());
      EXPECT_EQ(repeated.dq_rad_s, expected.dq_rad_s);
      EXPECT_TRUE(repeated.dq_rad_s.allFinite());
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Force sensor

model::ForceSensorParams wide_range_sensor() {
  model::ForceSensorParams params;
  params.range_n = 1e6;
  return params;
}

TEST(ForceSensorModel, IdealSensorAtZeroAngleReadsTheWorldForceExactly) {
  ForceSensorModel sensor(model::ForceSensorParams{});
  const Eigen::Vector2d force_n(12.5, -20.25);
  const ForceReading sample = sensor.sample(42, force_n, 0.0);
  EXPECT_EQ(sample.t_ns, 42);
  EXPECT_EQ(sample.force_sensor_n, force_n);
  EXPECT_FALSE(sample.saturated);
}

TEST(ForceSensorModel, RotatesIntoTheSensorFrame) {
  model::ForceSensorParams params = wide_range_sensor();
  // φ = π/2: the sensor x axis is world +r2 and its y axis is world −r1, so a world force (3, 4)
  // reads (4, −3). Split over link angle and mount angle so both must be added.
  params.mount_angle_rad = std::numbers::pi / 6.0;
  ForceSensorModel sensor(params);
  const ForceReading sample = sensor.sample(0, Eigen::Vector2d(3.0, 4.0), std::numbers::pi / 3.0);
  EXPECT_NEAR(sample.force_sensor_n.x(), 4.0, 1e-12);
  EXPECT_NEAR(sample.force_sensor_n.y(), -3.0, 1e-12);

  // A general angle against Rot(φ)ᵀ written out: (c·fx + s·fy, −s·fx + c·fy).
  ForceSensorModel plain(wide_range_sensor());
  const double phi = 0.7;
  const ForceReading rotated = plain.sample(0, Eigen::Vector2d(3.0, 4.0), phi);
  EXPECT_NEAR(rotated.force_sensor_n.x(), 3.0 * std::cos(phi) + 4.0 * std::sin(phi), 1e-12);
  EXPECT_NEAR(rotated.force_sensor_n.y(), -3.0 * std::sin(phi) + 4.0 * std::cos(phi), 1e-12);
}

TEST(ForceSensorModel, AddsBiasInTheSensorFrame) {
  model::ForceSensorParams params = wide_range_sensor();
  params.bias_n = {0.5, -1.25};
  ForceSensorModel sensor(params);
  const ForceReading sample = sensor.sample(0, Eigen::Vector2d(3.0, 4.0), std::numbers::pi / 2.0);
  EXPECT_NEAR(sample.force_sensor_n.x(), 4.0 + 0.5, 1e-12);
  EXPECT_NEAR(sample.force_sensor_n.y(), -3.0 - 1.25, 1e-12);
}

TEST(ForceSensorModel, SaturationClipsEachAxisAndFlags) {
  model::ForceSensorParams params;
  params.range_n = 10.0;
  ForceSensorModel sensor(params);

  const ForceReading over_x = sensor.sample(0, Eigen::Vector2d(15.0, -3.0), 0.0);
  EXPECT_EQ(over_x.force_sensor_n, Eigen::Vector2d(10.0, -3.0));
  EXPECT_TRUE(over_x.saturated);

  const ForceReading under_y = sensor.sample(0, Eigen::Vector2d(2.0, -30.0), 0.0);
  EXPECT_EQ(under_y.force_sensor_n, Eigen::Vector2d(2.0, -10.0));
  EXPECT_TRUE(under_y.saturated);

  // Exactly at the range is a valid reading, not a clipped one.
  const ForceReading at_range = sensor.sample(0, Eigen::Vector2d(-10.0, 10.0), 0.0);
  EXPECT_EQ(at_range.force_sensor_n, Eigen::Vector2d(-10.0, 10.0));
  EXPECT_FALSE(at_range.saturated);

  // The bias is part of what the gauge reads, so it can push a reading into saturation.
  params.bias_n = {0.0, 2.0};
  ForceSensorModel biased(params);
  const ForceReading pushed = biased.sample(0, Eigen::Vector2d(0.0, 9.0), 0.0);
  EXPECT_EQ(pushed.force_sensor_n, Eigen::Vector2d(0.0, 10.0));
  EXPECT_TRUE(pushed.saturated);
}

std::vector<ForceReading> noisy_readings(std::uint64_t seed, int count) {
  model::ForceSensorParams params = wide_range_sensor();
  params.noise_std_n = 0.5;
  params.noise_seed = seed;
  ForceSensorModel sensor(params);
  std::vector<ForceReading> samples;
  samples.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    samples.push_back(sensor.sample(i, Eigen::Vector2d(3.0, -4.0), 0.0));
  }
  return samples;
}

TEST(ForceSensorModel, NoiseIsReproducibleWithTheSameSeed) {
  const std::vector<ForceReading> first = noisy_readings(7, 100);
  const std::vector<ForceReading> second = noisy_readings(7, 100);
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].force_sensor_n, second[i].force_sensor_n) << i;
  }
}

TEST(ForceSensorModel, DifferentSeedsGiveDifferentNoise) {
  const std::vector<ForceReading> first = noisy_readings(7, 100);
  const std::vector<ForceReading> second = noisy_readings(8, 100);
  int differing = 0;
  for (std::size_t i = 0; i < first.size(); ++i) {
    differing += first[i].force_sensor_n != second[i].force_sensor_n ? 1 : 0;
  }
  EXPECT_EQ(differing, 100);
}

TEST(ForceSensorModel, NoiseIsTheSeededGaussianStreamScaledByStd) {
  // Noise is std·N(0, 1) from GaussianNoise(noise_seed), drawn x then y for each sample.
  const std::vector<ForceReading> samples = noisy_readings(7, 50);
  GaussianNoise noise(7);
  for (const ForceReading& sample : samples) {
    const double noise_x_n = 0.5 * noise.next();
    const double noise_y_n = 0.5 * noise.next();
    EXPECT_NEAR(sample.force_sensor_n.x(), 3.0 + noise_x_n, 1e-12);
    EXPECT_NEAR(sample.force_sensor_n.y(), -4.0 + noise_y_n, 1e-12);
  }
}

TEST(ForceSensorModel, NoiseStdMatchesOver20000Draws) {
  constexpr int kDraws = 20000;
  const std::vector<ForceReading> samples = noisy_readings(2, kDraws);
  std::vector<double> x_n;
  std::vector<double> y_n;
  for (const ForceReading& sample : samples) {
    x_n.push_back(sample.force_sensor_n.x() - 3.0);
    y_n.push_back(sample.force_sensor_n.y() + 4.0);
  }
  // The sample std of N draws has relative spread 1/√(2N) = 0.5 %, so 3 % is a 6-σ band; the mean
  // has spread σ/√N = 0.7 % of σ, so 3 % of σ is a 4-σ band.
  for (const auto* axis : {&x_n, &y_n}) {
    const SampleStats stats = stats_of(*axis);
    EXPECT_NEAR(stats.std_dev, 0.5, 0.03 * 0.5);
    EXPECT_NEAR(stats.mean, 0.0, 0.03 * 0.5);
  }
}

// ---------------------------------------------------------------------------------------------
// GaussianNoise

TEST(GaussianNoise, DrawsAreStandardNormal) {
  constexpr int kDraws = 200000;
  GaussianNoise noise(12345);
  std::vector<double> draws;
  int within_one_sigma = 0;
  int within_two_sigma = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double z = noise.next();
    ASSERT_TRUE(std::isfinite(z));
    draws.push_back(z);
    within_one_sigma += std::abs(z) < 1.0 ? 1 : 0;
    within_two_sigma += std::abs(z) < 2.0 ? 1 : 0;
  }
  const SampleStats stats = stats_of(draws);
  // 5-σ bands for N = 2e5: mean ±5/√N, std ±5/√(2N), a fraction p ± 5·√(p(1 − p)/N). The
  // fractions tell a Gaussian from, say, a uniform of the same variance.
  EXPECT_NEAR(stats.mean, 0.0, 5.0 / std::sqrt(kDraws));
  EXPECT_NEAR(stats.std_dev, 1.0, 5.0 / std::sqrt(2.0 * kDraws));
  const double p1 = 0.6826894921370859;
  const double p2 = 0.9544997361036416;
  EXPECT_NEAR(within_one_sigma / static_cast<double>(kDraws), p1,
              5.0 * std::sqrt(p1 * (1.0 - p1) / kDraws));
  EXPECT_NEAR(within_two_sigma / static_cast<double>(kDraws), p2,
              5.0 * std::sqrt(p2 * (1.0 - p2) / kDraws));
}

TEST(GaussianNoise, SeedDeterminesTheSequence) {
  GaussianNoise first(99);
  GaussianNoise second(99);
  GaussianNoise other(100);
  int differing = 0;
  for (int i = 0; i < 1000; ++i) {
    const double a = first.next();
    EXPECT_EQ(a, second.next());
    differing += a != other.next() ? 1 : 0;
  }
  EXPECT_EQ(differing, 1000);
}

// ---------------------------------------------------------------------------------------------
// CameraStream

// The paper's true camera, placed so the start point r = (0.2, sin(1.32·0.2 + 0.225)) is seen at
// (520, 199). Stored once: a CameraStream keeps a reference to its model.
const model::CameraModel& paper_camera() {
  static const model::CameraModel camera = [] {
    model::CameraParams params;
    params.focal_length_m = 0.0138;
    params.rotation_rad = 0.255;
    const Eigen::Vector2d start_m(0.2, std::sin(1.32 * 0.2 + 0.225));
    return model::CameraModel(params,
                       model::CameraModel::offset_for(params, start_m, Eigen::Vector2d(520.0, 199.0)));
  }();
  return camera;
}

// A tool that moves, so every frame's position tells when it was taken.
Eigen::Vector2d moving_tool_m(std::int64_t t_ns) {
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  return {0.2 + 0.01 * t_s, 0.47 - 0.005 * t_s};
}

model::CameraStreamParams stream(double frame_rate_hz, double latency_s) {
  model::CameraStreamParams params;
  params.frame_rate_hz = frame_rate_hz;
  params.latency_s = latency_s;
  return params;
}

struct Delivery {
  std::int64_t t_ns;
  CameraFrame frame;
};

// Runs the camera at every plant sample (t = 0, sample_ns, …, end_ns) and polls it right after.
std::vector<Delivery> run(CameraStream& camera, std::int64_t sample_ns, std::int64_t end_ns) {
  std::vector<Delivery> deliveries;
  for (std::int64_t t_ns = 0; t_ns <= end_ns; t_ns += sample_ns) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    deliveries.push_back({t_ns, camera.latest(t_ns)});
  }
  return deliveries;
}

// The exposure times, in order, of the distinct frames seen in a run.
std::vector<std::int64_t> exposures_of(const std::vector<Delivery>& deliveries) {
  std::vector<std::int64_t> exposures_ns;
  std::uint32_t last_counter = 0;
  for (const Delivery& delivery : deliveries) {
    if (delivery.frame.frame_counter != last_counter) {
      exposures_ns.push_back(delivery.frame.exposure_ns);
      last_counter = delivery.frame.frame_counter;
    }
  }
  return exposures_ns;
}

TEST(CameraStream, NothingIsDeliveredBeforeTheFirstFrame) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  EXPECT_EQ(camera.latest(0).frame_counter, 0u);
  EXPECT_EQ(camera.latest(10 * kNsPerMs).frame_counter, 0u);
}

TEST(CameraStream, TakesOneFramePerPeriodAtTheFrameTimes) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  // Plant samples every 0.1 ms for 20 ms.
  const std::vector<Delivery> deliveries = run(camera, 100'000, 20 * kNsPerMs);
  for (const Delivery& delivery : deliveries) {
    // Zero latency: at t the newest frame is the one exposed at ⌊t / 1 ms⌋·1 ms.
    const std::int64_t expected_exposure_ns = delivery.t_ns / kNsPerMs * kNsPerMs;
    EXPECT_EQ(delivery.frame.exposure_ns, expected_exposure_ns) << "t = " << delivery.t_ns;
    EXPECT_EQ(delivery.frame.frame_counter,
              static_cast<std::uint32_t>(expected_exposure_ns / kNsPerMs + 1));
    // The frame saw the tool where it was at exposure, and the paper's view keeps it in the image.
    EXPECT_EQ(delivery.frame.x_px, paper_camera().project(moving_tool_m(expected_exposure_ns)));
    EXPECT_TRUE(delivery.frame.visible);
  }
  EXPECT_EQ(exposures_of(deliveries).size(), 21u);
}

TEST(CameraStream, FrameCounterIncrementsByOneFromOne) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  std::uint32_t previous = 0;
  for (std::int64_t t_ns = 0; t_ns <= 50 * kNsPerMs; t_ns += 250'000) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    const std::uint32_t counter = camera.latest(t_ns).frame_counter;
    EXPECT_TRUE(counter == previous || counter == previous + 1) << "t = " << t_ns;
    previous = counter;
  }
  EXPECT_EQ(previous, 51u);
}

TEST(CameraStream, LatencyDelaysDeliveryByExactlyTheLatency) {
  CameraStream camera(paper_camera(), stream(1000.0, 3e-3));
  const std::vector<Delivery> deliveries = run(camera, 100'000, 20 * kNsPerMs);
  for (const Delivery& delivery : deliveries) {
    if (delivery.t_ns < 3 * kNsPerMs) {
      EXPECT_EQ(delivery.frame.frame_counter, 0u) << "t = " << delivery.t_ns;
      continue;
    }
    // The newest frame at t is the one exposed at ⌊(t − 3 ms) / 1 ms⌋·1 ms.
    const std::int64_t expected_exposure_ns = (delivery.t_ns - 3 * kNsPerMs) / kNsPerMs * kNsPerMs;
    EXPECT_EQ(delivery.frame.exposure_ns, expected_exposure_ns) << "t = " << delivery.t_ns;
    EXPECT_EQ(delivery.frame.frame_counter,
              static_cast<std::uint32_t>(expected_exposure_ns / kNsPerMs + 1));
    EXPECT_EQ(delivery.frame.x_px, paper_camera().project(moving_tool_m(expected_exposure_ns)));
  }
}

TEST(CameraStream, LatencyThatIsNotAWholeNumberOfFrames) {
  CameraStream camera(paper_camera(), stream(1000.0, 2.5e-3));
  const std::vector<Delivery> deliveries = run(camera, 100'000, 20 * kNsPerMs);
  for (const Delivery& delivery : deliveries) {
    if (delivery.t_ns < 2'500'000) {
      EXPECT_EQ(delivery.frame.frame_counter, 0u) << "t = " << delivery.t_ns;
    } else {
      EXPECT_EQ(delivery.frame.exposure_ns, (delivery.t_ns - 2'500'000) / kNsPerMs * kNsPerMs)
          << "t = " << delivery.t_ns;
    }
  }
}

TEST(CameraStream, RarelyPolledCameraStillDeliversTheNewestDueFrame) {
  CameraStream camera(paper_camera(), stream(1000.0, 3e-3));
  // 50 ms of samples without a single poll: 51 frames exposed, far more than are ever in flight.
  std::int64_t t_ns = 0;
  for (; t_ns <= 50 * kNsPerMs; t_ns += 100'000) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
  }
  const CameraFrame at_50_ms = camera.latest(50 * kNsPerMs);
  EXPECT_EQ(at_50_ms.exposure_ns, 47 * kNsPerMs);
  EXPECT_EQ(at_50_ms.frame_counter, 48u);
  // The frames still in flight (48, 49, 50 ms) arrive on time afterwards.
  for (; t_ns <= 54 * kNsPerMs; t_ns += 100'000) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    EXPECT_EQ(camera.latest(t_ns).exposure_ns, (t_ns - 3 * kNsPerMs) / kNsPerMs * kNsPerMs)
        << "t = " << t_ns;
  }
}

TEST(CameraStream, ToolOutsideTheImageIsNotVisible) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  // 0.5 m beyond the start point along r1 is ~575 px to the right of (520, 199): off the image.
  const Eigen::Vector2d outside_m(0.7, 0.47);
  ASSERT_FALSE(paper_camera().in_image(paper_camera().project(outside_m)));
  camera.on_plant_sample(0, outside_m);
  EXPECT_FALSE(camera.latest(0).visible);
  EXPECT_EQ(camera.latest(0).frame_counter, 1u);
  camera.on_plant_sample(kNsPerMs, Eigen::Vector2d(0.2, 0.47));
  EXPECT_TRUE(camera.latest(kNsPerMs).visible);
}

TEST(CameraStream, ExposesAtTheFirstSampleAtOrAfterEachFrameTime) {
  {
    // 1 kHz frames, 0.3 ms samples: frame times 0, 1, 2, 3, 4 ms are first met at
    // 0, 1.2, 2.1, 3.0, 4.2 ms (by hand).
    CameraStream camera(paper_camera(), stream(1000.0, 0.0));
    const std::vector<std::int64_t> exposures_ns = exposures_of(run(camera, 300'000, 4'500'000));
    EXPECT_EQ(exposures_ns,
              (std::vector<std::int64_t>{0, 1'200'000, 2'100'000, 3'000'000, 4'200'000}));
  }
  {
    // 300 Hz: period round(1e9 / 300) = 3 333 333 ns, which 0.1 ms samples never hit exactly.
    constexpr std::int64_t kPeriodNs = 3'333'333;
    constexpr std::int64_t kSampleNs = 100'000;
    CameraStream camera(paper_camera(), stream(300.0, 0.0));
    const std::vector<std::int64_t> exposures_ns =
        exposures_of(run(camera, kSampleNs, 100 * kNsPerMs));
    ASSERT_EQ(exposures_ns.size(), 31u);  // frame times 0 … 30·P ≤ 100 ms
    for (std::size_t k = 0; k < exposures_ns.size(); ++k) {
      const std::int64_t frame_time_ns = static_cast<std::int64_t>(k) * kPeriodNs;
      const std::int64_t first_sample_ns = (frame_time_ns + kSampleNs - 1) / kSampleNs * kSampleNs;
      EXPECT_EQ(exposures_ns[k], first_sample_ns) << "k = " << k;
    }
  }
}

TEST(CameraStream, SamplesSlowerThanFramesNeverBunchFrames) {
  // 2.5 kHz frames (0.4 ms) but a sample only every 1 ms up to 5 ms: each sample takes exactly one
  // frame, not one for every frame time it passed. Then samples every 0.1 ms: the schedule must
  // have moved on to the first frame time after 5 ms (5.2 ms), not catch up with a burst of the
  // frame times it skipped.
  CameraStream camera(paper_camera(), stream(2500.0, 0.0));
  std::vector<std::int64_t> exposures_ns;
  std::uint32_t last_counter = 0;
  const auto sample_at = [&](std::int64_t t_ns) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    const CameraFrame frame = camera.latest(t_ns);
    EXPECT_LE(frame.frame_counter, last_counter + 1) << "t = " << t_ns;
    if (frame.frame_counter != last_counter) exposures_ns.push_back(frame.exposure_ns);
    last_counter = frame.frame_counter;
  };
  for (std::int64_t t_ns = 0; t_ns <= 5 * kNsPerMs; t_ns += kNsPerMs) sample_at(t_ns);
  for (std::int64_t t_ns = 5'100'000; t_ns <= 8 * kNsPerMs; t_ns += 100'000) sample_at(t_ns);
  const std::vector<std::int64_t> expected_ns{0,         1'000'000, 2'000'000, 3'000'000, 4'000'000,
                                              5'000'000, 5'200'000, 5'600'000, 6'000'000, 6'400'000,
                                              6'800'000, 7'200'000, 7'600'000, 8'000'000};
  EXPECT_EQ(exposures_ns, expected_ns);
}

TEST(CameraStream, LateExposureDoesNotLoseAFrameThatIsDue) {
  // 1 kHz, 2.5 ms latency, irregular samples and no poll until 4.4 ms. The 1 ms frame is only
  // exposed at 1.95 ms, so at 4.4 ms four frames (1.95, 2, 3, 4 ms) are still in flight, one more
  // than ⌈latency/period⌉, and the 0 ms frame (due at 2.5 ms) must still be there to deliver.
  CameraStream camera(paper_camera(), stream(1000.0, 2.5e-3));
  for (const std::int64_t t_ns : {0, 1'950'000, 2'000'000, 3'000'000, 4'000'000, 4'400'000}) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
  }
  const CameraFrame at_4_4_ms = camera.latest(4'400'000);
  EXPECT_EQ(at_4_4_ms.frame_counter, 1u);
  EXPECT_EQ(at_4_4_ms.exposure_ns, 0);
  const CameraFrame at_4_45_ms = camera.latest(4'450'000);
  EXPECT_EQ(at_4_45_ms.frame_counter, 2u);
  EXPECT_EQ(at_4_45_ms.exposure_ns, 1'950'000);
  EXPECT_EQ(camera.latest(4'500'000).exposure_ns, 2'000'000);
}

std::vector<Eigen::Vector2d> noisy_pixels(std::uint64_t seed, double std_px, int frames,
                                          const Eigen::Vector2d& tool_m) {
  model::CameraStreamParams params = stream(1000.0, 0.0);
  params.pixel_noise_std_px = std_px;
  params.noise_seed = seed;
  CameraStream camera(paper_camera(), params);
  std::vector<Eigen::Vector2d> pixels_px;
  for (int k = 0; k < frames; ++k) {
    camera.on_plant_sample(k * kNsPerMs, tool_m);
    const CameraFrame frame = camera.latest(k * kNsPerMs);
    EXPECT_EQ(frame.frame_counter, static_cast<std::uint32_t>(k + 1));
    EXPECT_TRUE(frame.visible) << "frame " << k;
    pixels_px.push_back(frame.x_px);
  }
  return pixels_px;
}

TEST(CameraStream, PixelNoiseIsSeededAndHasTheConfiguredStd) {
  const Eigen::Vector2d tool_m(0.2, 0.47);
  const Eigen::Vector2d true_px = paper_camera().project(tool_m);
  const std::vector<Eigen::Vector2d> first = noisy_pixels(5, 0.8, 20000, tool_m);
  const std::vector<Eigen::Vector2d> again = noisy_pixels(5, 0.8, 200, tool_m);
  const std::vector<Eigen::Vector2d> other = noisy_pixels(6, 0.8, 200, tool_m);
  for (std::size_t k = 0; k < again.size(); ++k) {
    EXPECT_EQ(first[k], again[k]) << k;
    EXPECT_NE(first[k], other[k]) << k;
  }
  std::vector<double> u_px;
  std::vector<double> v_px;
  for (const Eigen::Vector2d& x_px : first) {
    u_px.push_back(x_px.x() - true_px.x());
    v_px.push_back(x_px.y() - true_px.y());
  }
  // Same 6-σ (std) and 4-σ (mean) bands as for the force sensor.
  for (const auto* axis : {&u_px, &v_px}) {
    const SampleStats stats = stats_of(*axis);
    EXPECT_NEAR(stats.std_dev, 0.8, 0.03 * 0.8);
    EXPECT_NEAR(stats.mean, 0.0, 0.03 * 0.8);
  }
}

TEST(CameraStream, VisibilityComesFromTheNoiseFreeProjection) {
  // Half a pixel inside the right edge with 2 px noise: many noisy readings fall past u = 640,
  // but the tool itself is in view, so every frame is visible (checked in noisy_pixels).
  const model::CameraParams& params = paper_camera().params();
  const Eigen::Vector2d edge_px(639.5, 240.0);
  const Eigen::Vector2d tool_m(0.2, 0.47);
  const model::CameraModel edge_camera(params, model::CameraModel::offset_for(params, tool_m, edge_px));
  model::CameraStreamParams stream_params = stream(1000.0, 0.0);
  stream_params.pixel_noise_std_px = 2.0;
  CameraStream camera(edge_camera, stream_params);
  int past_edge = 0;
  for (int k = 0; k < 200; ++k) {
    camera.on_plant_sample(k * kNsPerMs, tool_m);
    const CameraFrame frame = camera.latest(k * kNsPerMs);
    EXPECT_TRUE(frame.visible) << "frame " << k;
    past_edge += frame.x_px.x() >= 640.0 ? 1 : 0;
  }
  EXPECT_GT(past_edge, 20);  // P(N(0, 2²) > 0.5) ≈ 0.4: ~80 of 200
}

TEST(CameraStream, NoiseFreeStreamIsExact) {
  const Eigen::Vector2d tool_m(0.2, 0.47);
  const std::vector<Eigen::Vector2d> pixels_px = noisy_pixels(5, 0.0, 10, tool_m);
  for (const Eigen::Vector2d& x_px : pixels_px) {
    EXPECT_EQ(x_px, paper_camera().project(tool_m));
  }
}

}  // namespace
}  // namespace vforce::sim
