// The host simulator's force/torque sensor and camera nodes on the virtual bus.
#include <gtest/gtest.h>

#include <vector>

#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/hal/canopen/byte_order.hpp"
#include "vforce/hal/canopen/nmt.hpp"
#include "vforce/hal/canopen/sdo_client.hpp"
#include "vforce/sim/canopen/virtual_sensors.hpp"

namespace vforce::sim::canopen {
namespace {

namespace co = hal::canopen;
using Bus = hal::VirtualCanBus<2, 128>;

template <typename Device>
class SensorNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(bus_.open(0, false), hal::CanStatus::kOk);
    ASSERT_EQ(bus_.open(1, false), hal::CanStatus::kOk);
    device_.power_on(0);
    (void)drain();
  }
  std::vector<CanFrame> drain() {
    device_.process(0);
    std::vector<CanFrame> frames;
    CanFrame f;
    while (bus_.endpoint(0).receive(f) == hal::CanStatus::kOk) frames.push_back(f);
    return frames;
  }
  co::SdoClient& write(ObjectAddress at, std::uint32_t value, std::uint8_t size) {
    EXPECT_EQ(sdo_.start_download(at, value, size, 0), co::SdoStatus::kInProgress);
    for (const CanFrame& f : drain()) sdo_.on_frame(f);
    return sdo_;
  }
  // TPDO n with the given mapping and transmission type, valid.
  void map_tpdo(int n, std::initializer_list<std::uint32_t> entries, std::uint8_t type) {
    const auto comm = static_cast<std::uint16_t>(0x1800 + n - 1);
    const auto map = static_cast<std::uint16_t>(0x1A00 + n - 1);
    const std::uint32_t cob = co::kTpdoBase[n - 1] + node_;
    ASSERT_EQ(write({comm, 1}, 0x8000'0000u | cob, 4).status(), co::SdoStatus::kDone);
    ASSERT_EQ(write({map, 0}, 0, 1).status(), co::SdoStatus::kDone);
    std::uint8_t sub = 1;
    for (const std::uint32_t e : entries) ASSERT_EQ(write({map, sub++}, e, 4).status(), co::SdoStatus::kDone);
    ASSERT_EQ(write({map, 0}, static_cast<std::uint32_t>(entries.size()), 1).status(), co::SdoStatus::kDone);
    ASSERT_EQ(write({comm, 2}, type, 1).status(), co::SdoStatus::kDone);
    ASSERT_EQ(write({comm, 1}, cob, 4).status(), co::SdoStatus::kDone);
  }
  void start() {
    ASSERT_EQ(bus_.endpoint(0).send(co::nmt_frame(co::NmtCommand::kStart, node_)), hal::CanStatus::kOk);
    (void)drain();
  }
  std::vector<CanFrame> sync() {
    EXPECT_EQ(bus_.endpoint(0).send(co::sync_frame()), hal::CanStatus::kOk);
    return drain();
  }

  static constexpr NodeId node_ = 3;
  Bus bus_;
  Device device_{bus_.endpoint(1), node_};
  co::SdoClient sdo_{bus_.endpoint(0), node_, 50'000'000};
};

using ForceSensorNodeTest = SensorNodeTest<VirtualForceSensor>;
using CameraNodeTest = SensorNodeTest<VirtualCamera>;

TEST_F(ForceSensorNodeTest, StreamsTheForceInMilliNewtonOnSync) {
  map_tpdo(1, {0x2000'0120, 0x2000'0220}, 1);
  map_tpdo(2, {0x2001'0008, 0x2002'0010}, 1);
  start();
  device_.set_reading({3.5, -20.25}, false);
  std::vector<CanFrame> frames = sync();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].id, 0x183u);
  EXPECT_EQ(co::get_le_signed(&frames[0].data[0], 4), 3500);
  EXPECT_EQ(co::get_le_signed(&frames[0].data[4], 4), -20250);
  EXPECT_EQ(frames[1].id, 0x283u);
  EXPECT_EQ(frames[1].length, 3);
  EXPECT_EQ(frames[1].data[0], 0);  // not saturated
  EXPECT_EQ(co::get_le(&frames[1].data[1], 2), 1u);  // first sample
  device_.set_reading({500.0, 0.0}, true);
  frames = sync();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].data[0], 1);  // saturated
  EXPECT_EQ(co::get_le(&frames[1].data[1], 2), 2u);
}

TEST_F(ForceSensorNodeTest, TareBySdoRemovesTheCurrentReading) {
  map_tpdo(1, {0x2000'0120, 0x2000'0220}, 1);
  device_.set_reading({1.25, -0.5}, false);
  ASSERT_EQ(write({0x2010, 0}, 1, 1).status(), co::SdoStatus::kDone);
  EXPECT_EQ(device_.tare_offset_n()[0], 1.25);
  start();
  device_.set_reading({2.25, -0.5}, false);
  const std::vector<CanFrame> frames = sync();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(co::get_le_signed(&frames[0].data[0], 4), 1000);
  EXPECT_EQ(co::get_le_signed(&frames[0].data[4], 4), 0);
  // The tare object is write-only.
  EXPECT_EQ(sdo_.start_upload({0x2010, 0}, 0), co::SdoStatus::kInProgress);
  for (const CanFrame& f : drain()) sdo_.on_frame(f);
  EXPECT_EQ(sdo_.abort_code(), static_cast<std::uint32_t>(co::SdoAbort::kWriteOnly));
}

TEST_F(CameraNodeTest, SendsEachFrameWhenReadyNotOnSync) {
  map_tpdo(1, {0x2100'0120, 0x2100'0220}, 255);
  map_tpdo(2, {0x2101'0020, 0x2102'0020}, 255);
  device_.frame_ready(1, 0, 0, {1.0, 1.0}, true);  // pre-operational: nothing is sent
  EXPECT_TRUE(drain().empty());
  start();
  device_.frame_ready(7, 1'000'000'000, 1'001'234'567, {520.5, 199.25}, true);
  const std::vector<CanFrame> frames = drain();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].id, 0x183u);  // the fixture puts every sensor on node 3
  EXPECT_EQ(co::get_le_signed(&frames[0].data[0], 4), 33312);  // 520.5 px · 64
  EXPECT_EQ(co::get_le_signed(&frames[0].data[4], 4), 12752);  // 199.25 px · 64
  EXPECT_EQ(co::get_le(&frames[1].data[0], 4), 7u);
  EXPECT_EQ(co::get_le(&frames[1].data[4], 4), 1'234u);  // the frame's age [µs]
  EXPECT_TRUE(sync().empty());  // event-driven PDOs do not follow SYNC
}

TEST_F(CameraNodeTest, AFeatureOutOfViewReadsInt32Min) {
  map_tpdo(1, {0x2100'0120, 0x2100'0220}, 254);
  start();
  device_.frame_ready(8, 0, 0, {520.5, 199.25}, false);
  const std::vector<CanFrame> frames = drain();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(co::get_le_signed(&frames[0].data[0], 4), hal::canopen::rig::kFeatureNotVisible);
  EXPECT_EQ(co::get_le_signed(&frames[0].data[4], 4), hal::canopen::rig::kFeatureNotVisible);
  EXPECT_EQ(device_.dictionary().get({0x2103, 0}), 0u);
  // A visible feature never reads so: it saturates at ±INT32_MAX.
  device_.frame_ready(9, 0, 0, {-1e12, 1e12}, true);
  const std::vector<CanFrame> saturated = drain();
  ASSERT_EQ(saturated.size(), 1u);
  EXPECT_EQ(co::get_le_signed(&saturated[0].data[0], 4), -INT32_MAX);
  EXPECT_EQ(co::get_le_signed(&saturated[0].data[4], 4), INT32_MAX);
}

}  // namespace
}  // namespace vforce::sim::canopen
