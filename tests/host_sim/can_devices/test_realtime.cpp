// The devices in real time: their own service call, and the plant following the caller's clock
// from the first SYNC on.
#include <gtest/gtest.h>

#include <cstdint>
#include <utility>
#include <vector>

#include "can_devices_fixture.hpp"

namespace vforce::sim {
namespace {

using namespace testing;  // the scripted master: can_devices_fixture.hpp

TEST_F(CanDevicesTest, EachModeHasItsOwnServiceCall) {
  CanDevicesOptions options;
  options.mode = CanDevicesMode::kRealtime;
  create(options);
  devices_->power_on();
  (void)drain();
  send(co::sdo_upload_request(1, {0x1000, 0}));
  EXPECT_FALSE(devices_->service());
  EXPECT_TRUE(drain().empty()) << "lockstep's call does nothing in real time";
  EXPECT_FALSE(devices_->service_realtime(0));
  EXPECT_EQ(drain().size(), 1u);
}

// Real time: device time is the caller's clock (clock_ns_). The plant stands until the first
// SYNC, then advances one period per period of the clock, held by the brakes until a SYNC finds
// both drives enabled.
class CanDevicesRealTime : public CanDevicesTest {
 protected:
  Cycle sync_at(std::int64_t clock_ns) {
    clock_ns_ = clock_ns;
    return sync();
  }
};

TEST_F(CanDevicesRealTime, ThePlantFollowsTheClockAfterTheFirstSync) {
  CanDevicesOptions options;
  options.mode = CanDevicesMode::kRealtime;
  create(options);
  ASSERT_FALSE(devices_->service_realtime(1'000'000'000));
  clock_ns_ = 1'000'000'000;
  configure_and_start();  // the configuration and NMT start at 1 s (no SYNC: the plant stands meanwhile)
  clock_ns_ = 1'100'000'000;
  EXPECT_FALSE(service_devices());
  EXPECT_EQ(devices_->rig().now_ns(), 0) << "the plant stands until the first SYNC";
  EXPECT_FALSE(devices_->next_advance_ns().has_value());
  (void)drain();

  const Cycle first = sync_at(2'000'000'000);  // t_0 = 0 at device time 2 s
  EXPECT_TRUE(first.handled);
  EXPECT_EQ(devices_->next_advance_ns(), 2'001'000'000);
  EXPECT_FALSE(first.record.has_value()) << "the drives are not enabled: nothing is recorded";
  const auto frame1 = first.camera();
  ASSERT_TRUE(frame1.has_value());
  EXPECT_EQ(frame1->frame_counter, 1u);
  EXPECT_EQ(frame1->age_us, 0u);  // exposed at t_0, sent at once
  clock_ns_ = 2'003'500'000;
  (void)service_devices();
  EXPECT_EQ(devices_->rig().now_ns(), 3 * kPeriodNs);
  // The camera sends its frames as the rig delivers them, without a SYNC, each with its age when
  // sent: exposed at 2.001, 2.002 and 2.003 s, all sent at 2.0035 s.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> frames;  // counter, age
  for (const CanFrame& f : drain()) {
    if (f.id == 0x184) frames.emplace_back(co::get_le(&f.data[8], 4), co::get_le(&f.data[12], 4));
  }
  EXPECT_EQ(frames, (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{2, 2500}, {3, 1500}, {4, 500}}));
  // Three periods went by, held: the drives are not enabled.
  EXPECT_EQ(devices_->rig().plant().state().q_rad, devices_->rig().start_q_rad());
  EXPECT_EQ(devices_->rig().plant().state().dq_rad_s, Eigen::Vector2d::Zero());
  EXPECT_TRUE(devices_->records().empty());

  // The enable sequence within the plant's period [3, 4] ms: the run's t = 0 is its 3 ms.
  send_rpdos(cia402::kShutdown, 0, 0);
  ASSERT_TRUE(sync_at(2'003'600'000).handled);
  send_rpdos(cia402::kSwitchOn, 0, 0);
  ASSERT_TRUE(sync_at(2'003'700'000).handled);
  send_rpdos(cia402::kEnableOperation, 0, 0);
  const Cycle enabled = sync_at(2'003'800'000);
  ASSERT_TRUE(enabled.handled);
  ASSERT_TRUE(enabled.record.has_value());
  EXPECT_EQ(enabled.record->t_ns, 0);
  EXPECT_EQ(enabled.record->periods, 0u);
  EXPECT_EQ(enabled.record->state.q_rad, devices_->rig().start_q_rad());
  EXPECT_EQ(devices_->rig().now_ns(), 3 * kPeriodNs);

  // Released, the plant follows the clock with the drives' torque.
  send_rpdos(cia402::kEnableOperation, 300, -200);
  clock_ns_ = 2'006'500'000;
  (void)service_devices();
  EXPECT_EQ(devices_->rig().now_ns(), 6 * kPeriodNs);
  EXPECT_NE(devices_->rig().plant().state().q_rad, devices_->rig().start_q_rad());
  // A SYNC latches the current sample.
  const Cycle latched = sync_at(2'006'600'000);
  ASSERT_TRUE(latched.handled);
  ASSERT_TRUE(latched.record.has_value());
  EXPECT_EQ(latched.record->t_ns, 3 * kPeriodNs);  // the run's time
  EXPECT_EQ(latched.record->periods, 3u);
  EXPECT_EQ(latched.record->state.q_rad, devices_->rig().plant().state().q_rad);
  ASSERT_EQ(devices_->records().size(), 2u);
  // Falling far behind skips, and says so.
  clock_ns_ = 3'000'000'000;
  (void)service_devices();
  EXPECT_EQ(devices_->rig().now_ns(), (6 + SimCanDevices::kMaxRealtimeCatchUp) * kPeriodNs);
  EXPECT_EQ(devices_->counters().realtime_overruns, 1000u - 6u - static_cast<std::uint64_t>(SimCanDevices::kMaxRealtimeCatchUp));
}

}  // namespace
}  // namespace vforce::sim
