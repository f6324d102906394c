// The rig's sensors through their public API: encoders, the wrist force sensor and the seeded
// noise source. Times are integers in ns, as the models take them.
#include "vforce/sim/sensors.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include "sample_stats.hpp"
#include "vforce/sim/gaussian_noise.hpp"
#include "vforce/model/rig_params.hpp"

namespace vforce::sim {
namespace {

using testing::kNsPerMs;  // and the statistics: sample_stats.hpp
using testing::SampleStats;
using testing::stats_of;

constexpr double kTwoPi = 2.0 * std::numbers::pi;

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

}  // namespace
}  // namespace vforce::sim
