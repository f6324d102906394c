// The brakes and the run's time axis: the joints are held while either drive is out of Operation
// Enabled, and the run (records, time series, x_d, λ_d, duration, faults) starts at the first SYNC
// that finds both enabled.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "can_devices_fixture.hpp"
#include "vforce/sim/sim_rig.hpp"

namespace vforce::sim {
namespace {

using namespace testing;  // the scripted master: can_devices_fixture.hpp

// Brakes: over a period that starts with either drive not in Operation Enabled the joints are
// held. Gravity acts on this arm and drive 1, enabled, applies its torque: the plant still does not
// move, its velocity is zero, time goes on, and nothing is recorded or scored (no run yet).
TEST_F(CanDevicesTest, TheJointsAreHeldUntilBothDrivesAreEnabled) {
  ASSERT_GT(scenario_.truth.arm.gravity_m_s2, 0.0);
  create();
  configure_and_start();
  const Eigen::Vector2d q0 = devices_->rig().start_q_rad();
  ASSERT_EQ(devices_->rig().plant().state().q_rad, q0);
  {
    // Free, the arm falls in one period: holding it is not trivial.
    std::string error;
    const std::unique_ptr<SimRig> unheld = SimRig::create(scenario_, error);
    ASSERT_TRUE(unheld) << error;
    unheld->advance();
    EXPECT_NE(unheld->plant().state().q_rad, q0);
  }
  // Drive 1 goes all the way to Operation Enabled and applies 500 ‰; drive 2 stops at Switched On.
  const std::array<std::uint16_t, 3> cw1{cia402::kShutdown, cia402::kSwitchOn, cia402::kEnableOperation};
  const std::array<std::uint16_t, 3> cw2{cia402::kShutdown, cia402::kSwitchOn, cia402::kSwitchOn};
  constexpr int kHeld = 10;
  for (int k = 0; k < kHeld; ++k) {
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    EXPECT_EQ(devices_->rig().now_ns(), k * kPeriodNs) << "time goes on";
    const PlantState& s = devices_->rig().plant().state();
    EXPECT_EQ(s.q_rad, q0) << "cycle " << k;  // bit for bit: not one substep integrated
    EXPECT_EQ(s.dq_rad_s, Eigen::Vector2d::Zero()) << "cycle " << k;
    for (std::size_t i = 0; i < 2; ++i) {
      const auto tpdo = c.drive(i);
      ASSERT_TRUE(tpdo.has_value());
      EXPECT_EQ(tpdo->position_counts, co::position_counts(q0(static_cast<Eigen::Index>(i)), units_)) << "cycle " << k;
      EXPECT_EQ(tpdo->velocity_counts_s, 0) << "cycle " << k;
    }
    ASSERT_TRUE(c.drive(1).has_value());
    EXPECT_NE(cia402::decode_statusword(c.drive(1)->statusword), cia402::State::kOperationEnabled);
    EXPECT_FALSE(c.record.has_value()) << "cycle " << k;
    EXPECT_TRUE(devices_->records().empty());
    EXPECT_EQ(devices_->summary().steps, 0u);
    EXPECT_FALSE(devices_->finished());
    const auto step = static_cast<std::size_t>(std::min(k, 2));
    send_rpdo(0, cw1[step], 500);
    send_rpdo(1, cw2[step], 500);
  }
  EXPECT_EQ(devices_->drive(0).state(), cia402::State::kOperationEnabled);
  EXPECT_EQ(devices_->drive(1).state(), cia402::State::kSwitchedOn);
  EXPECT_EQ(devices_->drive(0).applied_torque_nm(), co::torque_nm(500, units_)) << "the brakes hold against it";
  EXPECT_EQ(devices_->counters().periods, static_cast<std::uint64_t>(kHeld - 1));
  EXPECT_EQ(devices_->summary().sim_time_s, 0.0);

  // Drive 2 enabled too: the next SYNC is the run's t = 0 (the period before it still held); the
  // torque acts from there on.
  send_rpdos(cia402::kEnableOperation, 500, 500);
  const Cycle start = sync();
  ASSERT_TRUE(start.record.has_value());
  EXPECT_EQ(start.record->t_ns, 0);
  EXPECT_EQ(start.record->state.q_rad, q0);
  EXPECT_EQ(start.record->state.dq_rad_s, Eigen::Vector2d::Zero());
  send_rpdos(cia402::kEnableOperation, 500, 500);
  const Cycle moved = sync();
  ASSERT_TRUE(moved.record.has_value());
  EXPECT_EQ(moved.record->t_ns, kPeriodNs);
  EXPECT_NE(moved.record->state.q_rad, q0) << "released, the plant moves";
  EXPECT_NE(moved.record->state.dq_rad_s, Eigen::Vector2d::Zero());
}

// The run's time axis starts at the first SYNC that finds both drives enabled: the records, the
// time series, x_d and λ_d, the duration and the faults' times.
TEST_F(CanDevicesTest, TheRunStartsAtTheFirstSyncWithBothDrivesEnabled) {
  const fs::path csv_path = fs::temp_directory_path() / ("vforce_can_devices_t0_" + std::to_string(getpid()) + ".csv");
  CanDevicesOptions options;
  options.timeseries_csv_path = csv_path.string();
  options.duration_s = 0.010;
  options.faults = {{DeviceFaultKind::kForceSaturate, 0, 0.004}};
  create(options);
  configure_and_start();
  ASSERT_TRUE(sync().handled);  // two SYNCs before the master starts enabling: the run starts later still
  ASSERT_TRUE(sync().handled);
  ASSERT_NO_FATAL_FAILURE(enable());
  EXPECT_EQ(enabled_at_ns_, 5 * kPeriodNs);
  ASSERT_EQ(devices_->records().size(), 1u);
  const SyncRecord first = devices_->records().front();
  EXPECT_EQ(first.t_ns, 0);
  EXPECT_EQ(first.sync_index, 5u);
  EXPECT_EQ(first.periods, 1u);
  EXPECT_EQ(first.drive_states[0], cia402::State::kOperationEnabled);
  EXPECT_EQ(first.drive_states[1], cia402::State::kOperationEnabled);
  EXPECT_EQ(first.state.q_rad, devices_->rig().start_q_rad());
  EXPECT_EQ(first.state.dq_rad_s, Eigen::Vector2d::Zero());
  EXPECT_DOUBLE_EQ(first.xd_px(0), scenario_.task.start_pixel_px[0]);  // x_d(0)
  EXPECT_DOUBLE_EQ(first.lambda_d_n, scenario_.task.lambda_d_offset_n);  // λ_d(0)
  EXPECT_EQ(devices_->summary().steps, 0u);
  ASSERT_EQ(devices_->faults().size(), 1u);
  EXPECT_FALSE(devices_->faults()[0].applied_ns.has_value()) << "due at 4 ms of the run, not of the rig (at 5 ms)";
  EXPECT_FALSE(devices_->finished());

  int k = 0;
  while (!devices_->finished()) {
    ++k;
    ASSERT_LE(k, 10) << "the duration is the run's: 10 ms from t = 0";
    send_rpdos(cia402::kEnableOperation, 200, -100);
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    ASSERT_TRUE(c.record.has_value());
    EXPECT_EQ(c.record->t_ns, k * kPeriodNs);  // k·T after the enabled instant
    EXPECT_EQ(c.record->periods, 1u);
    EXPECT_EQ(c.record->force.saturated, k >= 4) << "t = " << k << " ms";
  }
  EXPECT_EQ(k, 10);
  EXPECT_EQ(devices_->rig().now_ns(), enabled_at_ns_ + 10 * kPeriodNs);
  EXPECT_EQ(devices_->faults()[0].applied_ns, 4 * kPeriodNs);
  EXPECT_EQ(devices_->summary().steps, 10u);
  EXPECT_DOUBLE_EQ(devices_->summary().sim_time_s, 0.010);
  EXPECT_EQ(devices_->summary().force_saturated_ticks, 7u);  // 4 … 10 ms
  ASSERT_EQ(devices_->finish(), "");
  const std::string json = devices_->summary_json(1.0);
  EXPECT_NE(json.find("\"spec\": \"ft-saturate@0.004\", \"applied_t_s\": 0.004}"), std::string::npos) << json;
  EXPECT_NE(json.find("\"sim_time_s\": 0.01,"), std::string::npos) << json;
  // The in-process run's keys too: the lead along the path, and no laps for the paper's ramp.
  EXPECT_NE(json.find("\"dx_lead_mean_last5_px\": "), std::string::npos) << json;
  EXPECT_NE(json.find("\"lap_dx_max_px\": [],"), std::string::npos) << json;

  // The time series: a row per record, t_s from the enabled instant; the frames' exposure on the
  // same axis (this camera has no latency: each frame was exposed at its row's tick).
  const Csv csv = parse_csv(read_file(csv_path));
  fs::remove(csv_path);
  const std::vector<SyncRecord>& records = devices_->records();
  ASSERT_EQ(csv.rows.size(), records.size());
  const std::size_t t_col = csv.column("t_s");
  const std::size_t exposure_col = csv.column("exposure_s");
  const std::size_t periods_col = csv.column("sync_periods");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    ASSERT_EQ(csv.rows[i].size(), csv.columns.size()) << "row " << i;
    EXPECT_EQ(csv.rows[i][t_col], static_cast<double>(i) * static_cast<double>(kPeriodNs) * 1e-9) << "row " << i;
    EXPECT_EQ(csv.rows[i][t_col], static_cast<double>(records[i].t_ns) * 1e-9);
    EXPECT_EQ(csv.rows[i][exposure_col], csv.rows[i][t_col]) << "row " << i;
    EXPECT_EQ(csv.rows[i][periods_col], 1.0);
  }
}

// A drive that leaves Operation Enabled (here a quick stop by RPDO, drive 1 only) holds the plant
// from the next period on: the period it was commanded in started enabled; the next SYNC latches
// the quick stop, and from then on the velocity is zero and the pose frozen while time goes on.
TEST_F(CanDevicesTest, ADriveLeavingOperationEnabledHoldsThePlantFromTheNextPeriod) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  for (int k = 1; k <= 10; ++k) {
    send_rpdos(cia402::kEnableOperation, 300, -200);
    ASSERT_TRUE(sync().handled);
  }
  ASSERT_EQ(devices_->records().back().t_ns, 10 * kPeriodNs);
  ASSERT_NE(devices_->rig().plant().state().dq_rad_s, Eigen::Vector2d::Zero()) << "the arm moves";

  // Quick stop of drive 1 after SYNC 10 ms; drive 2 goes on with its torque.
  send_rpdo(0, cia402::kQuickStop, 300);
  send_rpdo(1, cia402::kEnableOperation, -200);
  const Cycle stop = sync();
  ASSERT_TRUE(stop.handled);
  ASSERT_TRUE(stop.record.has_value());
  EXPECT_EQ(stop.record->t_ns, 11 * kPeriodNs);
  EXPECT_EQ(stop.record->drive_states[0], cia402::State::kQuickStopActive);
  EXPECT_EQ(stop.record->drive_states[1], cia402::State::kOperationEnabled);
  ASSERT_TRUE(stop.drive(0).has_value());
  EXPECT_EQ(cia402::decode_statusword(stop.drive(0)->statusword), cia402::State::kQuickStopActive);
  EXPECT_NE(stop.record->state.dq_rad_s, Eigen::Vector2d::Zero()) << "[10, 11] ms started enabled: not held";
  const Eigen::Vector2d q_stop = stop.record->state.q_rad;

  for (int j = 1; j <= 5; ++j) {
    send_rpdo(0, cia402::kQuickStop, 300);
    send_rpdo(1, cia402::kEnableOperation, -200);
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    ASSERT_TRUE(c.record.has_value());
    EXPECT_EQ(c.record->t_ns, (11 + j) * kPeriodNs) << "time goes on";
    EXPECT_EQ(c.record->periods, 1u);
    EXPECT_EQ(c.record->state.q_rad, q_stop) << j << " periods after";  // bit for bit
    EXPECT_EQ(c.record->state.dq_rad_s, Eigen::Vector2d::Zero()) << j << " periods after";
    EXPECT_EQ(devices_->rig().plant().state().q_rad, q_stop);
    for (std::size_t i = 0; i < 2; ++i) {
      const auto tpdo = c.drive(i);
      ASSERT_TRUE(tpdo.has_value());
      EXPECT_EQ(tpdo->velocity_counts_s, 0);
      EXPECT_EQ(tpdo->position_counts, co::position_counts(q_stop(static_cast<Eigen::Index>(i)), units_));
    }
  }
  EXPECT_EQ(devices_->drive(0).applied_torque_nm(), 0.0);
  EXPECT_EQ(devices_->drive(1).applied_torque_nm(), co::torque_nm(-200, units_)) << "held against drive 2's torque";
  EXPECT_EQ(devices_->records().size(), 17u) << "recorded on: the run goes on";
  // The quick stop was commanded at the run's 10 ms (the RPDO handled before SYNC 11 ms).
  EXPECT_EQ(devices_->drive(0).first_quick_stop_ns(), enabled_at_ns_ + 10 * kPeriodNs);
  ASSERT_EQ(devices_->finish(), "");
  EXPECT_NE(devices_->summary_json(0.0).find("\"quick_stop_t_s_drive1\": 0.01,"), std::string::npos)
      << devices_->summary_json(0.0);
}

}  // namespace
}  // namespace vforce::sim
