// The host simulator as the rig's CANopen devices (vforce/sim/can_devices.hpp), on the in-process
// virtual bus, driven by a scripted master that speaks raw CANopen on its own endpoint: it
// configures the nodes by SDO as vforce/hal/canopen/rig_layout.hpp says, starts them, enables the
// drives and runs cycles in lockstep. What is checked is what a real master would see on the wire.
// The joints are held by their brakes until both drives are in Operation Enabled, and the run's
// time axis (records, time series, x_d, λ_d, duration, faults) starts at the first SYNC that finds
// them so: a test that wants the plant to move, records or faults enables the drives first.
// This header: the scripted master (CanDevicesTest) and its helpers, for the tests in this folder.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/hal/canopen/byte_order.hpp"
#include "vforce/hal/canopen/cia402.hpp"
#include "vforce/hal/canopen/drive_units.hpp"
#include "vforce/hal/canopen/nmt.hpp"
#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/hal/canopen/sdo.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/can_devices.hpp"
#include "vforce/sim/remote_drive_link.hpp"

namespace vforce::sim::testing {

namespace co = hal::canopen;
namespace rig = hal::canopen::rig;
namespace cia402 = hal::canopen::cia402;
namespace fs = std::filesystem;
using hal::CanFrame;
using hal::CanStatus;

using Bus = hal::VirtualCanBus<5, 512>;
inline constexpr std::size_t kMasterEndpoint = 0;  // endpoints 1 … 4 carry nodes 1 … 4
inline constexpr std::int64_t kPeriodNs = 1'000'000;

inline std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

inline setup::Scenario paper() {
  const setup::ScenarioLoad load = setup::load_scenario_file(setup::scenario_file_path("paper", VFORCE_SCENARIO_DIR));
  EXPECT_TRUE(load.scenario.has_value()) << load.error;
  return *load.scenario;
}

// A drive's TPDO1 as the master decodes it.
struct DriveTpdo {
  std::uint16_t statusword = 0;
  std::int32_t position_counts = 0;
  std::int32_t velocity_counts_s = 0;
};
struct ForceTpdo {
  std::int32_t x_mn = 0;
  std::int32_t y_mn = 0;
  std::uint8_t status = 0;
  std::uint16_t counter = 0;
};
struct CameraTpdo {
  std::int32_t u = 0;
  std::int32_t v = 0;
  std::uint32_t frame_counter = 0;
  std::uint32_t age_us = 0;  // 0x2102: how long before sending the frame was exposed
};

// The frames of one cycle, as the master received them.
struct Cycle {
  std::vector<CanFrame> frames;
  bool handled = false;              // service() reported a SYNC
  std::int64_t device_ns = 0;        // device time after the SYNC (lockstep: the rig's time t_k)
  std::optional<SyncRecord> record;  // this SYNC's record (its torque not yet known); none before the run

  [[nodiscard]] const CanFrame* find(std::uint32_t id) const {
    for (const CanFrame& f : frames) {
      if (f.id == id) return &f;
    }
    return nullptr;
  }
  [[nodiscard]] std::size_t count(std::uint32_t id) const {
    return static_cast<std::size_t>(std::count_if(frames.begin(), frames.end(), [&](const CanFrame& f) { return f.id == id; }));
  }
  [[nodiscard]] std::optional<DriveTpdo> drive(std::size_t i) const {
    const CanFrame* f = find(rig::kDriveTpdo1.cob_id(rig::kDriveNodes[i]));
    if (f == nullptr || f->length != 12 || !f->fd) return std::nullopt;
    return DriveTpdo{static_cast<std::uint16_t>(co::get_le(&f->data[0], 2)), co::get_le_signed(&f->data[2], 4),
                     co::get_le_signed(&f->data[6], 4)};
  }
  [[nodiscard]] std::optional<ForceTpdo> force() const {
    const CanFrame* f = find(rig::kForceTpdo1.cob_id(rig::kForceSensorNode));
    if (f == nullptr || f->length != 12 || !f->fd) return std::nullopt;
    return ForceTpdo{co::get_le_signed(&f->data[0], 4), co::get_le_signed(&f->data[4], 4), f->data[8],
                     static_cast<std::uint16_t>(co::get_le(&f->data[9], 2))};
  }
  [[nodiscard]] std::optional<CameraTpdo> camera() const {
    const CanFrame* f = find(rig::kCameraTpdo1.cob_id(rig::kCameraNode));
    if (f == nullptr || f->length != 16 || !f->fd) return std::nullopt;
    return CameraTpdo{co::get_le_signed(&f->data[0], 4), co::get_le_signed(&f->data[4], 4), co::get_le(&f->data[8], 4),
                      co::get_le(&f->data[12], 4)};
  }
};

// A time series as text: the header's column names and the rows' numbers.
struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  [[nodiscard]] std::size_t column(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    EXPECT_NE(it, columns.end()) << name;
    return static_cast<std::size_t>(it - columns.begin());
  }
};

// A drive "in another process" for the in-process tests: the link's far end (DriveProcessNode)
// on the drive's own bus endpoint, over a real socketpair, run in this thread by the link's idle
// hook wherever the devices would wait for it. The child can die (close its end) or hang.
struct SplitDrive {
  enum class Child : std::uint8_t {
    kRunning,
    kHung,              // runs no more (a stopped process): the link times out
    kHangAfterPending,  // reports its next SYNC, then runs no more: the request times out
  };
  std::unique_ptr<DriveProcessNode> node;
  std::unique_ptr<SocketDriveLink> link;
  Child child = Child::kRunning;
  const std::optional<std::int64_t>* clock_ns = nullptr;  // real time: the caller's clock

  void run_child() {
    if (child == Child::kHung) return;
    if (child == Child::kHangAfterPending && node->drive().sync_pending()) return;
    node->step(clock_ns != nullptr && clock_ns->has_value() ? **clock_ns : 0);
  }

  // The link on fds, the drive on its endpoint: ready (its first report in). With a clock: real
  // time (the drive follows it between the devices' requests).
  static std::unique_ptr<SplitDrive> make(hal::CanTransport& endpoint, co::NodeId node, std::int32_t counts_per_rev,
                                          std::int64_t timeout_ns, const std::optional<std::int64_t>* clock_ns = nullptr) {
    auto split = std::make_unique<SplitDrive>();
    std::array<int, 2> fds{};
    EXPECT_EQ(make_drive_link_sockets(fds), "");
    split->clock_ns = clock_ns;
    split->node = std::make_unique<DriveProcessNode>(endpoint, node, canopen::rig_drive_units(counts_per_rev), fds[1],
                                                     clock_ns != nullptr);
    SocketDriveLinkOptions options;
    options.timeout_ns = timeout_ns;
    SplitDrive* self = split.get();
    options.idle = [self] { self->run_child(); };
    split->link = std::make_unique<SocketDriveLink>(fds[0], node, options);
    EXPECT_TRUE(split->link->await_ready());
    return split;
  }
};

inline Csv parse_csv(const std::string& text) {
  Csv csv;
  std::istringstream lines(text);
  std::string line;
  bool header = true;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string field;
    std::vector<double> row;
    while (std::getline(fields, field, ',')) {
      if (header) {
        csv.columns.push_back(field);
      } else {
        row.push_back(std::strtod(field.c_str(), nullptr));
      }
    }
    if (!header) csv.rows.push_back(row);
    header = false;
  }
  return csv;
}

class CanDevicesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scenario_ = paper();
    for (std::size_t i = 0; i < Bus::kEndpoints; ++i) ASSERT_EQ(bus_->open(i, true), CanStatus::kOk);
  }

  void create(CanDevicesOptions options = {}) {
    CanDevicesTransports transports{};
    for (std::size_t i = 0; i < transports.size(); ++i) transports[i] = &bus_->endpoint(i + 1);
    if (split_) {
      options.remote_drive = split_->link.get();
      transports[split_->link->node() - 1u] = nullptr;  // the far end has it
    }
    std::string error;
    devices_ = SimCanDevices::create(scenario_, transports, options, error);
    ASSERT_NE(devices_, nullptr) << error;
  }

  Bus::Endpoint& master() { return bus_->endpoint(kMasterEndpoint); }

  // The devices' service call of the mode: lockstep, or real time at clock_ns_.
  bool service_devices() { return clock_ns_ ? devices_->service_realtime(*clock_ns_) : devices_->service(); }

  // Everything the devices sent since the last call.
  std::vector<CanFrame> drain() {
    std::vector<CanFrame> frames;
    CanFrame f;
    while (master().receive(f) == CanStatus::kOk) frames.push_back(f);
    return frames;
  }

  void send(const CanFrame& frame) { ASSERT_EQ(master().send(frame), CanStatus::kOk); }

  // One expedited SDO download, answered at once (no SYNC: no simulated time passes).
  void sdo_write(co::NodeId node, co::ObjectAddress at, std::uint32_t value, std::uint8_t size) {
    send(co::sdo_download_request(node, at, value, size));
    EXPECT_FALSE(service_devices());
    bool answered = false;
    for (const CanFrame& f : drain()) {
      if (f.id != co::kSdoServerToClientBase + node) continue;
      const auto m = co::decode_sdo(f, false);
      ASSERT_TRUE(m.has_value());
      ASSERT_EQ(m->kind, co::SdoMessage::Kind::kDownloadResponse)
          << "node " << int{node} << " 0x" << std::hex << at.index << ":" << int{at.sub} << " abort 0x" << m->abort_code;
      EXPECT_EQ(m->object, at);
      answered = true;
    }
    EXPECT_TRUE(answered) << "node " << int{node} << " did not answer";
  }
  std::uint32_t sdo_read(co::NodeId node, co::ObjectAddress at) {
    send(co::sdo_upload_request(node, at));
    EXPECT_FALSE(service_devices());
    for (const CanFrame& f : drain()) {
      if (f.id != co::kSdoServerToClientBase + node) continue;
      const auto m = co::decode_sdo(f, false);
      if (m && m->kind == co::SdoMessage::Kind::kUploadResponse) return m->value;
    }
    ADD_FAILURE() << "no upload response from node " << int{node};
    return 0;
  }

  // PDO n as the layout says: invalid while mapped, then valid.
  void map_pdo(co::NodeId node, const rig::PdoLayout& pdo) {
    const std::uint32_t cob_id = pdo.cob_id(node);
    sdo_write(node, {pdo.comm_index(), 1}, cob_id | 0x8000'0000u, 4);
    sdo_write(node, {pdo.comm_index(), 2}, pdo.transmission_type, 1);
    sdo_write(node, {pdo.map_index(), 0}, 0, 1);
    for (std::size_t i = 0; i < pdo.count; ++i) {
      sdo_write(node, {pdo.map_index(), static_cast<std::uint8_t>(i + 1)}, pdo.objects[i].entry(), 4);
    }
    sdo_write(node, {pdo.map_index(), 0}, static_cast<std::uint32_t>(pdo.count), 1);
    sdo_write(node, {pdo.comm_index(), 1}, cob_id, 4);
  }

  // Power on, boot-ups, the configuration of rig_layout.hpp, NMT start.
  void configure_and_start() {
    devices_->power_on();
    const std::vector<CanFrame> boot = drain();
    ASSERT_EQ(boot.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(boot[i].id, co::kHeartbeatBase + rig::kDeviceNodes[i]);
      EXPECT_EQ(co::decode_heartbeat(boot[i]), co::NmtState::kBootUp);
    }
    for (const co::NodeId node : rig::kDeviceNodes) {
      sdo_write(node, {0x1017, 0}, rig::kHeartbeatProducerMs, 2);
      sdo_write(node, {0x1016, 1}, (std::uint32_t{rig::kMasterNode} << 16) | rig::kHeartbeatConsumerMs, 4);
      sdo_write(node, {rig::kSyncCounterOverflowIndex, 0}, rig::kSyncCounterOverflow, 1);
      const bool drive = node == rig::kDriveNodes[0] || node == rig::kDriveNodes[1];
      for (std::uint8_t n = 1; n <= 4; ++n) {
        if (n != 1) sdo_write(node, {static_cast<std::uint16_t>(0x1800 + n - 1), 1}, (co::kTpdoBase[n - 1] + node) | 0x8000'0000u, 4);
        if (n != 1 || !drive) sdo_write(node, {static_cast<std::uint16_t>(0x1400 + n - 1), 1}, (co::kRpdoBase[n - 1] + node) | 0x8000'0000u, 4);
      }
      if (drive) {
        map_pdo(node, rig::kDriveRpdo1);
        map_pdo(node, rig::kDriveTpdo1);
        sdo_write(node, {cia402::kModesOfOperationIndex, 0}, static_cast<std::uint32_t>(cia402::kCyclicSynchronousTorque), 1);
        sdo_write(node, {cia402::kMaxTorqueIndex, 0}, 2500, 2);
        units_.rated_torque_nm = static_cast<double>(sdo_read(node, {cia402::kRatedTorqueIndex, 0})) * 1e-3;
        units_.counts_per_rev = static_cast<std::int32_t>(sdo_read(node, {0x608F, 1}));
        units_.max_torque_permille = 2500;
      } else if (node == rig::kForceSensorNode) {
        map_pdo(node, rig::kForceTpdo1);
      } else {
        map_pdo(node, rig::kCameraTpdo1);
      }
    }
    send(co::nmt_frame(co::NmtCommand::kStart, 0));
    EXPECT_FALSE(service_devices());
    (void)drain();
    for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
      // A drive in its own process (split_) is the far end's; the devices hold a placeholder.
      const canopen::CanopenDevice* d = devices_->drive_is_remote(i) ? &split_->node->drive() : devices_->devices()[i];
      EXPECT_EQ(d->nmt_state(), co::NmtState::kOperational) << d->name();
    }
  }

  // SYNC with the next counter (or the one given; −1: no counter byte), then the devices.
  Cycle sync(int counter = 0) {
    CanFrame frame = co::sync_frame();
    if (counter >= 0) {
      counter_ = counter > 0 ? static_cast<std::uint8_t>(counter)
                             : static_cast<std::uint8_t>(counter_ % rig::kSyncCounterOverflow + 1);
      frame.length = 1;
      frame.data[0] = counter_;
    }
    EXPECT_EQ(master().send(frame), CanStatus::kOk);
    const std::uint64_t syncs_before = devices_->counters().syncs;
    Cycle cycle;
    cycle.handled = service_devices();
    cycle.frames = drain();
    cycle.device_ns = devices_->device_now_ns();
    const std::vector<SyncRecord>& records = devices_->records();
    const std::uint64_t syncs = devices_->counters().syncs;
    if (syncs > syncs_before && !records.empty() && records.back().sync_index == syncs - 1) cycle.record = records.back();
    return cycle;
  }

  // RPDO1 of a drive: controlword and target torque [‰], as the rig's master sends it (FD).
  void send_rpdo(std::size_t drive, std::uint16_t controlword, std::int16_t permille) {
    CanFrame f;
    f.id = rig::kDriveRpdo1.cob_id(rig::kDriveNodes[drive]);
    f.fd = true;
    f.bit_rate_switch = true;
    f.length = 4;
    co::put_le(&f.data[0], controlword, 2);
    co::put_le(&f.data[2], static_cast<std::uint16_t>(permille), 2);
    send(f);
  }
  // Both drives', as the master sends them every cycle.
  void send_rpdos(std::uint16_t controlword, std::int16_t permille1, std::int16_t permille2) {
    send_rpdo(0, controlword, permille1);
    send_rpdo(1, controlword, permille2);
  }
  void master_heartbeat() { send(co::heartbeat_frame(rig::kMasterNode, co::NmtState::kOperational)); }

  // The CiA 402 enable sequence, one controlword per cycle (the next SYNC is the first of them):
  // the brakes hold the joints over its three periods, and nothing is recorded. Its last SYNC
  // finds both drives in Operation Enabled: the run's t = 0, its first record (enabled_at_ns_:
  // the rig's time then).
  void enable() {
    for (const std::uint16_t cw : {cia402::kShutdown, cia402::kSwitchOn, cia402::kEnableOperation}) {
      const Cycle c = sync();
      ASSERT_TRUE(c.handled);
      EXPECT_FALSE(c.record.has_value()) << "recorded before the drives were enabled";
      send_rpdos(cw, 0, 0);
    }
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_TRUE(c.drive(i).has_value());
      EXPECT_EQ(cia402::decode_statusword(c.drive(i)->statusword), cia402::State::kOperationEnabled);
    }
    ASSERT_TRUE(c.record.has_value()) << "the first SYNC with both drives enabled is the run's first tick";
    EXPECT_EQ(c.record->t_ns, 0);
    enabled_at_ns_ = devices_->rig().now_ns();
  }

  // Drive index+1 in its "own process" (SplitDrive) for the next create().
  // real_time: the drive follows clock_ns_.
  void split(std::size_t index, std::int64_t timeout_ns = 2'000'000'000, bool real_time = false) {
    split_ = SplitDrive::make(bus_->endpoint(index + 1), rig::kDriveNodes[index],
                              static_cast<std::int32_t>(scenario_.encoder.counts_per_rev), timeout_ns,
                              real_time ? &clock_ns_ : nullptr);
  }

  setup::Scenario scenario_;
  std::unique_ptr<Bus> bus_ = std::make_unique<Bus>();
  std::unique_ptr<SplitDrive> split_;  // destroyed after the devices, before the bus
  std::unique_ptr<SimCanDevices> devices_;
  co::DriveUnits units_;
  std::uint8_t counter_ = 0;
  std::optional<std::int64_t> clock_ns_;  // real time: the caller's clock for service_devices()
  std::int64_t enabled_at_ns_ = -1;       // after enable(): the rig's time of the run's t = 0
};

}  // namespace vforce::sim::testing
