// The recorded paper-robust run (vforce-record's output, compiled into this test) replayed on the
// host: the recording is complete (a double replay reproduces the closed loop bit for bit) and
// exact (the float replay reproduces the recorded float torques), and the replay refuses a
// recording it cannot set up.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "vforce/control/adaptive_config_fields.hpp"
#include "vforce/replay/replay_run.hpp"
#include "vforce/sim/closed_loop.hpp"

namespace {

using vforce::replay::Recording;
using vforce::replay::recorded_run;
using vforce::replay::ReplayStatus;
template <typename Scalar>
using Replay = vforce::replay::ReplayRun<Scalar, vforce::setup::kPaperNeurons, vforce::setup::kImagePathCapacity>;

template <typename Scalar>
void expect_replay_reproduces_recording() {
  const Recording& recording = recorded_run();
  auto replay = std::make_unique<Replay<Scalar>>();
  ASSERT_EQ(replay->init(recording), ReplayStatus::kOk);
  std::size_t ok_ticks = 0;
  for (std::size_t k = 0; k < recording.tick_count; ++k) {
    const vforce::replay::RecordedTick& tick = recording.ticks[k];
    replay->present(k);
    const auto report = replay->tick();
    const bool is_double = std::is_same_v<Scalar, double>;
    const std::uint8_t expected_status = is_double ? tick.host_status_double : tick.host_status_float;
    ASSERT_EQ(static_cast<std::uint8_t>(report.status), expected_status) << "tick " << k;
    for (int j = 0; j < 2; ++j) {
      const Scalar expected = is_double ? Scalar(tick.host_tau_double_nm[static_cast<std::size_t>(j)])
                                        : Scalar(tick.host_tau_float_nm[static_cast<std::size_t>(j)]);
      ASSERT_EQ(report.output.tau_nm(j), expected) << "tick " << k << " joint " << j;
    }
    ok_ticks += report.status == vforce::app::TickStatus::kOk;
  }
  EXPECT_EQ(ok_ticks, recording.tick_count);  // paper-robust never stops
}

TEST(Replay, TheRecordingIsPaperRobustsTenSeconds) {
  const Recording& recording = recorded_run();
  EXPECT_STREQ(recording.scenario, "paper-robust");
  EXPECT_EQ(recording.tick_count, 10001u);
  EXPECT_GT(recording.path_points, 2u);
}

TEST(Replay, DoubleReplayReproducesTheClosedLoopBitForBit) { expect_replay_reproduces_recording<double>(); }

TEST(Replay, FloatReplayReproducesTheRecordedFloatTorques) { expect_replay_reproduces_recording<float>(); }

TEST(Replay, FloatStaysNearDouble) {
  const Recording& recording = recorded_run();
  double max_difference_nm = 0.0;
  double max_torque_nm = 0.0;
  for (std::size_t k = 0; k < recording.tick_count; ++k) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double d = recording.ticks[k].host_tau_double_nm[j];
      max_difference_nm = std::max(max_difference_nm, std::abs(double(recording.ticks[k].host_tau_float_nm[j]) - d));
      max_torque_nm = std::max(max_torque_nm, std::abs(d));
    }
  }
  // float's 24-bit mantissa through 10,000 adaptation steps: within 1 % of the largest torque.
  EXPECT_LT(max_difference_nm, 0.01 * max_torque_nm) << "max |Δτ| " << max_difference_nm << " Nm";
  std::printf("float vs double over the run: max |dtau| %.4g Nm (max |tau| %.3f Nm)\n", max_difference_nm,
              max_torque_nm);
}

TEST(Replay, ConfigCastRoundsEveryFieldToTheTargetScalar) {
  const Recording& recording = recorded_run();
  const auto as_float = vforce::control::config_cast<float>(recording.config);
  int fields = 0;
  vforce::control::visit_config_fields(as_float, recording.config, [&fields](const char* key, const auto& f, const auto& d) {
    ++fields;
    using Field = std::remove_cv_t<std::remove_reference_t<decltype(f)>>;
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<Field>, Field>) {
      EXPECT_TRUE(f == d.template cast<float>()) << key;
    } else {
      EXPECT_TRUE(f == static_cast<Field>(d)) << key;
    }
  });
  EXPECT_EQ(fields, 39);  // every visited field was compared
}

TEST(Replay, RefusesARecordingItCannotSetUp) {
  const Recording& good = recorded_run();
  auto replay = std::make_unique<Replay<float>>();

  std::vector<std::uint8_t> blob(good.weight_blob, good.weight_blob + good.weight_blob_bytes);
  blob[blob.size() / 2] ^= 0x01;  // the CRC no longer matches
  Recording bad_blob = good;
  bad_blob.weight_blob = blob.data();
  EXPECT_EQ(replay->init(bad_blob), ReplayStatus::kBadWeights);

  Recording long_path = good;
  long_path.path_points = vforce::setup::kImagePathCapacity + 1;
  EXPECT_EQ(replay->init(long_path), ReplayStatus::kPathTooLong);

  Recording bad_config = good;
  bad_config.config.kv(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(replay->init(bad_config), ReplayStatus::kSetupRefused);
  EXPECT_EQ(replay->setup_status(), vforce::app::SetupStatus::kInvalidConfig);
}

TEST(Replay, ANonFiniteRecordedSampleGivesZeroTorqueAndSaysWhy) {
  const Recording& good = recorded_run();
  std::vector<vforce::replay::RecordedTick> ticks(good.ticks, good.ticks + 3);
  ticks[2].joints.q_rad[1] = std::numeric_limits<double>::quiet_NaN();
  ticks[1].camera_status = vforce::hal::DeviceStatus::kStale;
  Recording recording = good;
  recording.ticks = ticks.data();
  recording.tick_count = ticks.size();
  auto replay = std::make_unique<Replay<double>>();
  ASSERT_EQ(replay->init(recording), ReplayStatus::kOk);
  replay->present(0);
  EXPECT_EQ(replay->tick().status, vforce::app::TickStatus::kOk);
  replay->present(1);
  const auto stale = replay->tick();
  EXPECT_EQ(stale.status, vforce::app::TickStatus::kCameraUnavailable);
  EXPECT_EQ(stale.device, vforce::hal::DeviceStatus::kStale);
  EXPECT_TRUE(stale.output.tau_nm.isZero());
  replay->present(2);
  const auto nan = replay->tick();
  EXPECT_EQ(nan.status, vforce::app::TickStatus::kControllerFault);
  EXPECT_EQ(nan.step, vforce::control::StepStatus::kNonFiniteInput);
  EXPECT_TRUE(nan.output.tau_nm.isZero());
}

}  // namespace
