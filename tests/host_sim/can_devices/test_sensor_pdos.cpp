// The sensors' TPDOs: the camera's before the force sensor's in every cycle, the rig's frames (an
// invisible feature as INT32_MIN) with each frame's age at sending, and the force in mN.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include "can_devices_fixture.hpp"
#include "vforce/hal/canopen/cob_id.hpp"

namespace vforce::sim {
namespace {

using namespace testing;  // the scripted master: can_devices_fixture.hpp

TEST_F(CanDevicesTest, TheCameraComesFirstAndTheForceSensorLast) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  for (int k = 0; k < 12; ++k) {  // 1 kHz frames: a camera TPDO every cycle; heartbeats in between
    const Cycle c = sync();
    std::vector<std::uint32_t> pdos;
    for (const CanFrame& f : c.frames) {
      const auto meaning = co::decode_cob_id(f.id);
      if (meaning && meaning->function == co::FunctionCode::kTpdo) pdos.push_back(f.id);
    }
    ASSERT_EQ(pdos, (std::vector<std::uint32_t>{0x184, 0x181, 0x182, 0x183})) << "cycle " << k;
    // Nothing of this cycle comes after the F/T sensor's TPDO but heartbeats.
    bool after_ft = false;
    for (const CanFrame& f : c.frames) {
      if (after_ft) {
        EXPECT_EQ(f.id & 0x780u, co::kHeartbeatBase) << std::hex << f.id;
      }
      if (f.id == 0x183) after_ft = true;
    }
    send_rpdos(cia402::kEnableOperation, 0, 0);
  }
}

TEST_F(CanDevicesTest, TheCameraSendsTheRigsFramesAndAnInvisibleFeatureAsInt32Min) {
  CanDevicesOptions options;
  options.faults = {{DeviceFaultKind::kCameraHide, 0, 0.010}};  // at the run's 10 ms
  create(options);
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  for (int k = 1; k <= 15; ++k) {
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    ASSERT_TRUE(c.record.has_value());
    EXPECT_EQ(c.record->t_ns, k * kPeriodNs);
    const auto cam = c.camera();
    ASSERT_TRUE(cam.has_value()) << "cycle " << k;
    const CameraFrame& frame = devices_->rig().last_feature();
    EXPECT_EQ(cam->frame_counter, frame.frame_counter);
    // Its age at sending (this camera: no latency, the frame of this very tick).
    EXPECT_EQ(frame.exposure_ns, devices_->rig().now_ns());
    EXPECT_EQ(cam->age_us, static_cast<std::uint32_t>((devices_->device_now_ns() - frame.exposure_ns) / 1000));
    if (c.record->t_ns < 10 * kPeriodNs) {
      ASSERT_TRUE(frame.visible);
      EXPECT_EQ(cam->u, static_cast<std::int32_t>(std::lround(frame.x_px(0) * rig::kFeatureUnitsPerPixel)));
      EXPECT_EQ(cam->v, static_cast<std::int32_t>(std::lround(frame.x_px(1) * rig::kFeatureUnitsPerPixel)));
      EXPECT_EQ(devices_->camera().dictionary().get({0x2103, 0}), 1u);
      EXPECT_TRUE(c.record->feature.visible);
    } else {
      EXPECT_TRUE(frame.visible) << "the rig sees it; the camera is told it is out of view";
      EXPECT_EQ(cam->u, rig::kFeatureNotVisible) << "t = " << c.record->t_ns;
      EXPECT_EQ(cam->v, rig::kFeatureNotVisible);
      EXPECT_EQ(devices_->camera().dictionary().get({0x2103, 0}), 0u);
      EXPECT_FALSE(c.record->feature.visible);
    }
  }
  ASSERT_EQ(devices_->faults().size(), 1u);
  EXPECT_EQ(devices_->faults()[0].applied_ns, 10 * kPeriodNs);
}

// 0x2102 is the frame's age when its PDO is sent (now − exposure), in µs. With a 400 Hz camera and
// 2.5 ms latency, frame n is exposed at t_e = (n − 1)·2.5 ms (the 0.1 ms substeps hit the frame
// times), arrives 2.5 ms later and is sent at the first SYNC t_s at or after that.
TEST_F(CanDevicesTest, TheCameraSendsEachFramesAgeAtSending) {
  scenario_.camera_stream.frame_rate_hz = 400.0;
  scenario_.camera_stream.latency_s = 0.0025;
  constexpr std::int64_t kFramePeriodNs = 2'500'000;
  constexpr std::int64_t kLatencyNs = 2'500'000;
  create();
  configure_and_start();
  // An idle SYNC, then the enable sequence: the first frame is sent at 3 ms, before the run, which
  // starts at 4 ms, a SYNC without a new frame.
  std::set<std::uint32_t> ages;
  std::uint32_t frames = 0;
  for (int k = 0; k < 30; ++k) {
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    const std::int64_t t_s = c.device_ns;
    EXPECT_EQ(t_s, k * kPeriodNs);
    const auto cam = c.camera();
    if (cam) {
      ++frames;
      EXPECT_EQ(cam->frame_counter, frames) << "one frame at a time, none lost";
      const std::int64_t t_e = static_cast<std::int64_t>(cam->frame_counter - 1) * kFramePeriodNs;
      EXPECT_EQ(devices_->rig().last_feature().exposure_ns, t_e) << "frame " << cam->frame_counter;
      EXPECT_EQ(cam->age_us, static_cast<std::uint32_t>((t_s - t_e) / 1000)) << "frame " << cam->frame_counter;
      EXPECT_GE(t_s - t_e, kLatencyNs);
      EXPECT_LT(t_s - t_e, kLatencyNs + kPeriodNs) << "sent at the first SYNC after it arrived";
      EXPECT_EQ(devices_->camera().dictionary().get({0x2102, 0}), cam->age_us);
      ages.insert(cam->age_us);
    }
    EXPECT_EQ(c.record.has_value(), k >= 4) << "k = " << k;
    if (c.record) {
      EXPECT_EQ(c.record->new_frame, cam.has_value()) << "t = " << c.record->t_ns;
      EXPECT_EQ(c.record->feature.frame_counter, frames);
    }
    if (k >= 1) send_rpdos(k == 1 ? cia402::kShutdown : k == 2 ? cia402::kSwitchOn : cia402::kEnableOperation, 0, 0);
  }
  EXPECT_EQ(frames, 11u);  // frame 11 arrives at 27.5 ms, frame 12 at 30 ms
  EXPECT_EQ(ages, (std::set<std::uint32_t>{2500, 3000}));  // exposed on a whole ms, or half-way
  ASSERT_FALSE(devices_->records().empty());
  const SyncRecord& first = devices_->records().front();
  EXPECT_EQ(first.t_ns, 0);
  EXPECT_EQ(first.feature.frame_counter, 1u);
  EXPECT_FALSE(first.new_frame) << "frame 1 was given at 3 ms, before the run";
}

TEST_F(CanDevicesTest, TheForceSensorSendsTheRigsReadingInMilliNewton) {
  scenario_.force_sensor.bias_n = {1.5, -2.25};  // a reading that is not zero whatever the contact
  create();
  configure_and_start();
  for (int k = 0; k < 5; ++k) {
    const Cycle c = sync();
    const auto ft = c.force();
    ASSERT_TRUE(ft.has_value());
    const ForceReading& s = devices_->rig().last_force();
    EXPECT_EQ(ft->x_mn, static_cast<std::int32_t>(std::lround(s.force_sensor_n(0) * 1e3)));
    EXPECT_EQ(ft->y_mn, static_cast<std::int32_t>(std::lround(s.force_sensor_n(1) * 1e3)));
    EXPECT_EQ(ft->status, 0);
    EXPECT_EQ(ft->counter, k + 1);
  }
}

}  // namespace
}  // namespace vforce::sim
