// The host simulator as the rig's CANopen devices (sim/can_devices.hpp), on the in-process
// virtual bus, driven by a scripted master that speaks raw CANopen on its own endpoint: it
// configures the nodes by SDO as hal/canopen/rig_layout.hpp says, starts them, enables the drives
// and runs cycles in lockstep. What is checked is what a real master would see on the wire.
// The joints are held by their brakes until both drives are in Operation Enabled, and the run's
// time axis (records, time series, x_d, λ_d, duration, faults) starts at the first SYNC that finds
// them so: a test that wants the plant to move, records or faults enables the drives first.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/hal/canopen/byte_order.hpp"
#include "vforce/hal/canopen/cia402.hpp"
#include "vforce/hal/canopen/drive_units.hpp"
#include "vforce/hal/canopen/emcy.hpp"
#include "vforce/hal/canopen/nmt.hpp"
#include "vforce/hal/canopen/rig_devices.hpp"
#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/hal/canopen/rig_master.hpp"
#include "vforce/hal/canopen/sdo.hpp"
#include "vforce/sim/can_devices.hpp"
#include "vforce/sim/remote_drive_link.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_rig.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {
namespace {

namespace co = hal::canopen;
namespace rig = hal::canopen::rig;
namespace cia402 = hal::canopen::cia402;
namespace fs = std::filesystem;
using hal::CanFrame;
using hal::CanStatus;

using Bus = hal::VirtualCanBus<5, 512>;
constexpr std::size_t kMasterEndpoint = 0;  // endpoints 1 … 4 carry nodes 1 … 4
constexpr std::int64_t kPeriodNs = 1'000'000;

std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

setup::Scenario paper() {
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

// A frame as text: what a candump log would show of it.
std::string frame_text(const CanFrame& f) {
  std::string text = std::to_string(f.id) + (f.fd ? "##" : "#") + (f.bit_rate_switch ? "b" : "") + (f.remote ? "R" : "");
  char byte[4];
  for (std::size_t i = 0; i < f.length; ++i) {
    std::snprintf(byte, sizeof byte, "%02X", f.data[i]);
    text += byte;
  }
  return text;
}

// The summary without the keys only a split run has.
std::string without_drive_process_keys(const std::string& json) {
  std::istringstream lines(json);
  std::string out;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("\"drive_process_") == std::string::npos) out += line + "\n";
  }
  return out;
}

Csv parse_csv(const std::string& text) {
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

TEST_F(CanDevicesTest, TheDevicesAreConfiguredAsTheRigLayoutSays) {
  create();
  configure_and_start();
  EXPECT_EQ(units_.rated_torque_nm, 20.0);  // 0x6076 = 20000 mNm
  EXPECT_EQ(units_.counts_per_rev, static_cast<std::int32_t>(scenario_.encoder.counts_per_rev));
  for (const canopen::CanopenDevice* d : devices_->devices()) {
    EXPECT_EQ(d->dictionary().get({0x1019, 0}), 240u) << d->name();
    EXPECT_EQ(d->dictionary().get({0x1017, 0}), 10u) << d->name();
    EXPECT_EQ(d->dictionary().get({0x1801, 1}) & 0x8000'0000u, 0x8000'0000u) << d->name() << ": TPDO2 is off";
  }
  EXPECT_EQ(devices_->drive(0).dictionary().get({0x1400, 1}), 0x201u);
  EXPECT_EQ(devices_->drive(1).dictionary().get({0x1800, 1}), 0x182u);
  EXPECT_EQ(devices_->camera().dictionary().get({0x1800, 2}), 254u);
  EXPECT_EQ(devices_->drive(0).dictionary().get({0x6060, 0}), 10u);
  EXPECT_EQ(devices_->drive(0).dictionary().get({0x6072, 0}), 2500u);
  // Configuration takes no simulated time, and sends no PDO.
  EXPECT_EQ(devices_->rig().now_ns(), 0);
  EXPECT_EQ(devices_->counters().syncs, 0u);
}

TEST_F(CanDevicesTest, ReservedSyncCounterOverflowValuesAreRefused) {
  create();
  devices_->power_on();
  (void)drain();
  send(co::sdo_download_request(1, {0x1019, 0}, 1, 1));
  EXPECT_FALSE(devices_->service());
  const std::vector<CanFrame> frames = drain();
  ASSERT_EQ(frames.size(), 1u);
  const auto m = co::decode_sdo(frames[0], false);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->kind, co::SdoMessage::Kind::kAbort);
  EXPECT_EQ(m->abort_code, static_cast<std::uint32_t>(co::SdoAbort::kInvalidValue));
  EXPECT_EQ(devices_->drive(0).dictionary().get({0x1019, 0}), 0u);
}

TEST_F(CanDevicesTest, ADrivesPositionIsTheRigsEncoderSampleInCounts) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  send_rpdos(cia402::kEnableOperation, 150, -80);  // move, so that position and velocity change
  for (int k = 0; k < 20; ++k) {
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    const EncoderReading& sample = devices_->rig().last_joints();
    EXPECT_EQ(sample.t_ns, devices_->rig().now_ns());
    for (std::size_t i = 0; i < 2; ++i) {
      const auto tpdo = c.drive(i);
      ASSERT_TRUE(tpdo.has_value());
      EXPECT_EQ(tpdo->position_counts, co::position_counts(sample.q_rad(static_cast<Eigen::Index>(i)), units_));
      EXPECT_EQ(tpdo->velocity_counts_s, co::velocity_counts_per_s(sample.dq_rad_s(static_cast<Eigen::Index>(i)), units_));
    }
    send_rpdos(cia402::kEnableOperation, 150, -80);
  }
  // The arm moved: the check above compared changing numbers.
  ASSERT_EQ(devices_->records().size(), 21u);
  EXPECT_NE(devices_->records().front().joints.q_rad, devices_->records().back().joints.q_rad);
}

TEST_F(CanDevicesTest, ThePlantAdvancesOnePeriodPerSyncAndNWhenTheCounterJumps) {
  create();
  configure_and_start();
  ASSERT_TRUE(sync().handled);  // the first SYNC is t_0 of the plant: nothing advanced
  EXPECT_EQ(devices_->rig().now_ns(), 0);
  EXPECT_EQ(devices_->counters().periods, 0u);
  // The enable sequence: three more SYNCs, one (held) period each; the last is the run's t = 0.
  ASSERT_NO_FATAL_FAILURE(enable());
  const std::int64_t t0 = devices_->rig().now_ns();
  EXPECT_EQ(t0, 4 * kPeriodNs) << "time goes on while the brakes hold the plant";
  for (int k = 1; k <= 5; ++k) {
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    ASSERT_TRUE(c.record.has_value());
    EXPECT_EQ(devices_->rig().now_ns(), t0 + k * kPeriodNs);
    EXPECT_EQ(c.record->t_ns, k * kPeriodNs);
    EXPECT_EQ(c.record->periods, 1u);
  }
  const std::int64_t before = devices_->rig().now_ns();
  const Cycle jump = sync(counter_ + 4);  // three SYNCs were lost on the way
  ASSERT_TRUE(jump.handled);
  ASSERT_TRUE(jump.record.has_value());
  EXPECT_EQ(devices_->rig().now_ns(), before + 4 * kPeriodNs);
  EXPECT_EQ(jump.record->periods, 4u);
  EXPECT_EQ(jump.record->t_ns, before - t0 + 4 * kPeriodNs);
  // Across the wrap: 239 → 240 → 2 is one period, then two.
  ASSERT_TRUE(sync(239).handled);
  const std::int64_t at_239 = devices_->rig().now_ns();
  const Cycle at_240 = sync(240);
  ASSERT_TRUE(at_240.handled);
  EXPECT_EQ(devices_->rig().now_ns(), at_239 + kPeriodNs);
  const Cycle at_2 = sync(2);
  ASSERT_TRUE(at_2.handled);
  EXPECT_EQ(devices_->rig().now_ns(), at_239 + 3 * kPeriodNs);
  ASSERT_TRUE(at_240.record && at_2.record);
  EXPECT_EQ(at_240.record->periods, 1u);
  EXPECT_EQ(at_2.record->periods, 2u);
  EXPECT_EQ(at_2.record->t_ns, at_239 + 3 * kPeriodNs - t0);
  // A duplicate advances nothing, and the devices repeat t_k's samples.
  const Cycle first = sync(3);
  const Cycle duplicate = sync(3);
  ASSERT_TRUE(duplicate.handled);
  ASSERT_TRUE(first.record && duplicate.record);
  EXPECT_EQ(duplicate.record->periods, 0u);
  EXPECT_EQ(duplicate.record->t_ns, first.record->t_ns);
  EXPECT_EQ(devices_->counters().repeated_syncs, 1u);
  ASSERT_TRUE(first.drive(0) && duplicate.drive(0));
  EXPECT_EQ(first.drive(0)->position_counts, duplicate.drive(0)->position_counts);
  // A SYNC without the counter byte: one period.
  const std::int64_t at_dup = devices_->rig().now_ns();
  ASSERT_TRUE(sync(-1).handled);
  EXPECT_EQ(devices_->rig().now_ns(), at_dup + kPeriodNs);
  // Every period counts, the held ones before the run included.
  EXPECT_EQ(devices_->counters().periods, static_cast<std::uint64_t>(devices_->rig().now_ns() / kPeriodNs));
  // A counter out of range (0x1019 is 240) is an error, taken as one period.
  ASSERT_TRUE(sync(250).handled);
  EXPECT_EQ(devices_->rig().now_ns(), at_dup + 2 * kPeriodNs);
  EXPECT_EQ(devices_->counters().counter_errors, 1u);
}

TEST_F(CanDevicesTest, ATorqueSentAfterSyncKActsOverTkToTkPlusOne) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());  // the run's t = 0: the brakes held the plant at its start pose
  // The same rig, advanced by hand from rest at its start pose (where the brakes held the plant
  // until the enabled instant): SYNC k+1 integrates [t_k, t_k+1] with the torque sent after SYNC
  // k; and the same rig with the torque one period late, which must differ.
  std::string error;
  const std::unique_ptr<SimRig> reference = SimRig::create(scenario_, error);
  const std::unique_ptr<SimRig> late = SimRig::create(scenario_, error);
  ASSERT_TRUE(reference && late) << error;
  EXPECT_EQ(devices_->rig().plant().state().q_rad, reference->plant().state().q_rad) << "held at the start pose";
  EXPECT_EQ(devices_->rig().plant().state().dq_rad_s, Eigen::Vector2d::Zero()) << "at rest";
  const std::array<std::array<std::int16_t, 2>, 6> torques{{{400, -150}, {-275, 90}, {37, 1200}, {0, 0}, {-999, 5}, {640, -640}}};
  Eigen::Vector2d previous = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < torques.size(); ++k) {
    send_rpdos(cia402::kEnableOperation, torques[k][0], torques[k][1]);
    const Eigen::Vector2d acting(co::torque_nm(torques[k][0], units_), co::torque_nm(torques[k][1], units_));
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    ASSERT_TRUE(c.record.has_value());
    reference->set_held_torque(acting);
    reference->advance();
    late->set_held_torque(previous);
    late->advance();
    previous = acting;

    const PlantState& s = devices_->rig().plant().state();
    EXPECT_EQ(devices_->rig().now_ns(), enabled_at_ns_ + reference->now_ns());
    EXPECT_EQ(c.record->t_ns, reference->now_ns()) << "the run's time is the reference's";
    for (Eigen::Index j = 0; j < 2; ++j) {
      EXPECT_EQ(s.q_rad(j), reference->plant().state().q_rad(j)) << "cycle " << k << " joint " << j;  // bit-identical
      EXPECT_EQ(s.dq_rad_s(j), reference->plant().state().dq_rad_s(j)) << "cycle " << k << " joint " << j;
      EXPECT_EQ(c.record->state.q_rad(j), s.q_rad(j));
    }
    EXPECT_NE(s.dq_rad_s, late->plant().state().dq_rad_s) << "cycle " << k << ": a torque one period late would not be noticed";
  }
  // Each row of the record has the torque that acted from its t_k on: the first row's, the one
  // sent after the enabled instant.
  const std::vector<SyncRecord>& r = devices_->records();
  ASSERT_EQ(r.size(), torques.size() + 1);
  for (std::size_t k = 0; k < torques.size(); ++k) {
    EXPECT_EQ(r[k].tau_nm(0), co::torque_nm(torques[k][0], units_)) << "row " << k;
    EXPECT_EQ(r[k].tau_nm(1), co::torque_nm(torques[k][1], units_)) << "row " << k;
  }
  EXPECT_TRUE(std::isnan(r.back().tau_nm(0))) << "the last row's torque is not known before the next SYNC";
  EXPECT_EQ(devices_->finish(), "");
  EXPECT_EQ(devices_->records().back().tau_nm(0), co::torque_nm(640, units_));
}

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

// A run of the scripted master with faults: the enable sequence, then `cycles` cycles of the run
// (cycles[k] at the run's k ms; the first is the enabled instant) with 100 ‰ on both drives, and
// heartbeats of the master every 10 ms of the run.
class CanDevicesFaultTest : public CanDevicesTest {
 protected:
  static constexpr std::uint64_t kEnableRpdos = 3;  // per drive, before the run

  std::vector<Cycle> run_with(std::vector<DeviceFault> faults, int cycles) {
    CanDevicesOptions options;
    options.faults = std::move(faults);
    create(options);
    configure_and_start();
    std::vector<Cycle> out;
    for (const std::uint16_t cw : {cia402::kShutdown, cia402::kSwitchOn, cia402::kEnableOperation}) {
      EXPECT_TRUE(sync().handled);
      send_rpdos(cw, 0, 0);
    }
    for (int k = 0; k < cycles; ++k) {
      if (k % 10 == 0) master_heartbeat();
      out.push_back(sync());
      EXPECT_TRUE(out.back().handled) << "cycle " << k;
      EXPECT_TRUE(out.back().record.has_value()) << "cycle " << k;
      if (out.back().record) {
        EXPECT_EQ(out.back().record->t_ns, k * kPeriodNs);
      }
      if (k == 0) enabled_at_ns_ = devices_->rig().now_ns();
      send_rpdos(cia402::kEnableOperation, 100, 100);
    }
    return out;
  }
};

TEST_F(CanDevicesFaultTest, AHeartbeatStopSilencesOnlyTheHeartbeats) {
  const std::vector<Cycle> cycles = run_with({{DeviceFaultKind::kHeartbeatStop, 3, 0.050}}, 101);
  ASSERT_EQ(cycles.size(), 101u);
  EXPECT_EQ(enabled_at_ns_, 3 * kPeriodNs);
  std::size_t before = 0, after = 0, others_after = 0, ft_pdos_after = 0;
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    // The nodes' heartbeats are on device time: every 10 ms since they were configured at 0.
    const bool due = cycles[k].device_ns % (10 * kPeriodNs) == 0;
    EXPECT_EQ(cycles[k].count(0x701), due ? 1u : 0u) << "cycle " << k;
    EXPECT_EQ(cycles[k].count(0x703), due && k < 50 ? 1u : 0u) << "cycle " << k;
    (k < 50 ? before : after) += cycles[k].count(0x703);
    if (k >= 50) others_after += cycles[k].count(0x701);
    if (k >= 50) ft_pdos_after += cycles[k].count(0x183);
  }
  EXPECT_EQ(before, 5u);  // at 10, 20, 30, 40, 50 ms of device time: the run's 7 … 47 ms
  EXPECT_EQ(after, 0u);
  EXPECT_EQ(others_after, 5u);  // 60 … 100 ms of device time
  EXPECT_EQ(ft_pdos_after, 51u) << "the node works otherwise";
  ASSERT_EQ(devices_->faults().size(), 1u);
  EXPECT_EQ(devices_->faults()[0].applied_ns, 50 * kPeriodNs);
}

TEST_F(CanDevicesFaultTest, ASilentNodeSendsNothingAndTheOthersGoOn) {
  const std::vector<Cycle> cycles = run_with({{DeviceFaultKind::kSilent, 2, 0.020}}, 60);
  ASSERT_EQ(cycles.size(), 60u);
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    if (k < 20) {
      EXPECT_TRUE(cycles[k].drive(1).has_value()) << "cycle " << k;
    }
    for (const CanFrame& f : cycles[k].frames) {
      if (k >= 20) {
        EXPECT_NE(f.id & 0x7Fu, 2u) << "cycle " << k << ": 0x" << std::hex << f.id;
      }
    }
    if (k >= 20) {
      EXPECT_TRUE(cycles[k].drive(0).has_value()) << "cycle " << k;
      EXPECT_TRUE(cycles[k].force().has_value()) << "cycle " << k;
    }
  }
  EXPECT_EQ(devices_->drive(1).applied_torque_nm(), 0.0) << "a dead drive applies no torque";
  EXPECT_NE(devices_->drive(0).applied_torque_nm(), 0.0);
  EXPECT_EQ(devices_->records().back().t_ns, 59 * kPeriodNs) << "the SYNCs go on without the silent node";
  EXPECT_EQ(devices_->rig().now_ns(), enabled_at_ns_ + 59 * kPeriodNs);
  send(co::sdo_upload_request(2, {0x1000, 0}));
  EXPECT_FALSE(devices_->service());
  EXPECT_TRUE(drain().empty());
  // It read its frames (a dead process's socket drains nowhere, but nothing is handled): no
  // RPDO since it went silent, while drive 1 took one per cycle.
  EXPECT_EQ(devices_->drive(1).counters().rpdos_received, kEnableRpdos + 20u);  // and after the run's SYNC 0 … 19 ms
  EXPECT_EQ(devices_->drive(0).counters().rpdos_received, kEnableRpdos + 60u);  // all, the last by the SDO's service()
}

TEST_F(CanDevicesFaultTest, ADriveFaultSendsAnEmcyAndStopsTheTorque) {
  const std::vector<Cycle> cycles = run_with({{DeviceFaultKind::kDriveFault, 1, 0.030}}, 40);
  ASSERT_EQ(cycles.size(), 40u);
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    const CanFrame* emcy = cycles[k].find(0x081);
    if (k == 30) {
      ASSERT_NE(emcy, nullptr);
      EXPECT_EQ(co::decode_emcy(*emcy)->error_code, 0x1000);
    } else {
      EXPECT_EQ(emcy, nullptr) << "cycle " << k;
    }
    ASSERT_TRUE(cycles[k].drive(0).has_value());
    ASSERT_TRUE(cycles[k].record.has_value());
    if (k >= 30) {
      EXPECT_EQ(cia402::decode_statusword(cycles[k].drive(0)->statusword), cia402::State::kFault);
    } else {
      EXPECT_EQ(cia402::decode_statusword(cycles[k].drive(0)->statusword), cia402::State::kOperationEnabled) << "cycle " << k;
    }
    // The fault is latched at 30 ms: the brakes hold from the period that starts there.
    if (k > 30) {
      EXPECT_EQ(cycles[k].record->state.dq_rad_s, Eigen::Vector2d::Zero()) << "cycle " << k;
      EXPECT_EQ(cycles[k].record->state.q_rad, cycles[30].record->state.q_rad) << "cycle " << k;
    }
  }
  EXPECT_NE(cycles[30].record->state.dq_rad_s, Eigen::Vector2d::Zero()) << "moving until the fault";
  EXPECT_EQ(devices_->drive(0).applied_torque_nm(), 0.0);
  EXPECT_EQ(devices_->drive(1).applied_torque_nm(), co::torque_nm(100, units_));
  EXPECT_EQ(devices_->drive(0).first_fault_ns(), enabled_at_ns_ + 30 * kPeriodNs);  // device time
  EXPECT_EQ(devices_->finish(), "");
  const std::string json = devices_->summary_json(0.0);
  EXPECT_NE(json.find("\"fault_t_s_drive1\": 0.03,"), std::string::npos) << json;  // the run's time
  EXPECT_NE(json.find("\"spec\": \"drive-fault:1@0.03\", \"applied_t_s\": 0.03}"), std::string::npos) << json;
}

TEST_F(CanDevicesFaultTest, TheCameraStopsDeliveringFrames) {
  const std::vector<Cycle> cycles = run_with({{DeviceFaultKind::kCameraStop, 0, 0.025}}, 40);
  ASSERT_EQ(cycles.size(), 40u);
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    EXPECT_EQ(cycles[k].camera().has_value(), k < 25) << "cycle " << k;
    ASSERT_TRUE(cycles[k].record.has_value());
    EXPECT_EQ(cycles[k].record->new_frame, k < 25) << "cycle " << k;
  }
  // A frame per period of the run up to 24 ms, then none: the newest stays that of 24 ms.
  ASSERT_TRUE(cycles[24].camera().has_value());
  EXPECT_EQ(cycles[24].record->feature.frame_counter, cycles[0].record->feature.frame_counter + 24);
  EXPECT_EQ(devices_->records().back().feature.frame_counter, cycles[24].camera()->frame_counter);
  EXPECT_EQ(devices_->summary().frames_delivered, cycles[24].camera()->frame_counter);
  // The counter is the camera's: it counts the frames of the held periods before the run too.
  EXPECT_EQ(devices_->summary().frames_delivered, 3u + 25u);
}

TEST_F(CanDevicesFaultTest, TheForceSensorSaturatesAndReadsZero) {
  scenario_.force_sensor.bias_n = {3.0, 4.0};
  const std::vector<Cycle> cycles =
      run_with({{DeviceFaultKind::kForceSaturate, 0, 0.010}, {DeviceFaultKind::kForceZero, 0, 0.020}}, 30);
  ASSERT_EQ(cycles.size(), 30u);
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    const auto ft = cycles[k].force();
    ASSERT_TRUE(ft.has_value());
    EXPECT_EQ(ft->status & 1u, k >= 10 ? 1u : 0u) << "cycle " << k;
    if (k < 20) {
      EXPECT_NE(ft->x_mn, 0) << "cycle " << k;
    } else {
      EXPECT_EQ(ft->x_mn, 0) << "cycle " << k;
      EXPECT_EQ(ft->y_mn, 0);
    }
  }
  EXPECT_NE(devices_->rig().last_force().force_sensor_n(0), 0.0) << "the rig's own sensor still reads";
  EXPECT_EQ(devices_->summary().force_saturated_ticks, 20u);
  ASSERT_EQ(devices_->faults().size(), 2u);
  EXPECT_EQ(devices_->faults()[0].applied_ns, 10 * kPeriodNs);
  EXPECT_EQ(devices_->faults()[1].applied_ns, 20 * kPeriodNs);
}

TEST_F(CanDevicesTest, ADrivesQuickStopOnTheMastersLostHeartbeatIsInTheSummary) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  ASSERT_EQ(enabled_at_ns_, 3 * kPeriodNs);
  for (int k = 0; k < 100; ++k) {
    if (k % 10 == 0 && devices_->rig().now_ns() < 50 * kPeriodNs) master_heartbeat();
    ASSERT_TRUE(sync().handled);
    send_rpdos(cia402::kEnableOperation, 50, 50);
  }
  // Last heartbeat handled at device time 43 ms (sent before the SYNC of 44 ms); lost once > 30 ms
  // later: at 74 ms, the run's 71 ms.
  const auto stop = devices_->drive(0).first_quick_stop_ns();
  ASSERT_TRUE(stop.has_value());
  EXPECT_EQ(*stop, 74 * kPeriodNs);
  EXPECT_TRUE(devices_->drive(0).master_lost());
  EXPECT_EQ(devices_->drive(0).applied_torque_nm(), 0.0);
  // Out of Operation Enabled, the drives hold the joints.
  ASSERT_FALSE(devices_->records().empty());
  EXPECT_EQ(devices_->records().back().state.dq_rad_s, Eigen::Vector2d::Zero());
  EXPECT_EQ(devices_->finish(), "");
  EXPECT_NE(devices_->summary_json(0.0).find("\"quick_stop_t_s_drive1\": 0.071,"), std::string::npos)
      << devices_->summary_json(0.0);
}

TEST_F(CanDevicesTest, MalformedFramesAreCountedNeverACrash) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  const std::int64_t before = devices_->rig().now_ns();
  CanFrame long_sync = co::sync_frame();
  long_sync.length = 2;
  send(long_sync);
  EXPECT_FALSE(devices_->service()) << "a SYNC of two bytes is no SYNC";
  EXPECT_EQ(devices_->rig().now_ns(), before);
  for (const canopen::CanopenDevice* d : devices_->devices()) EXPECT_EQ(d->counters().malformed_frames, 1u) << d->name();

  CanFrame short_rpdo;
  short_rpdo.id = 0x201;
  short_rpdo.length = 3;
  send(short_rpdo);
  CanFrame long_fd_rpdo;
  long_fd_rpdo.id = 0x202;
  long_fd_rpdo.fd = true;
  long_fd_rpdo.length = 8;
  send(long_fd_rpdo);
  EXPECT_FALSE(devices_->service());
  std::vector<std::uint16_t> emcy;
  for (const CanFrame& f : drain()) {
    if (const auto e = co::decode_emcy(f)) emcy.push_back(e->error_code);
  }
  EXPECT_EQ(emcy, (std::vector<std::uint16_t>{0x8210, 0x8210}));
  EXPECT_EQ(devices_->drive(0).counters().malformed_frames, 2u);
  EXPECT_EQ(devices_->drive(1).counters().malformed_frames, 2u);
  EXPECT_EQ(devices_->drive(0).state(), cia402::State::kOperationEnabled);

  // Noise: every kind of valid frame with random identifiers and bytes (NMT and SDO included:
  // the nodes may be stopped or reconfigured, never crash), then the rig still runs.
  hal::SplitMix64 rng(42);
  for (int i = 0; i < 5000; ++i) {
    CanFrame f;
    f.extended = rng.next_below(8) == 0;
    f.id = static_cast<std::uint32_t>(rng.next_below(f.extended ? 0x2000'0000u : 0x800u));
    f.fd = rng.next_below(2) == 0;
    f.bit_rate_switch = f.fd && rng.next_below(2) == 0;
    f.remote = !f.fd && rng.next_below(10) == 0;
    static constexpr std::array<std::uint8_t, 16> kFd{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    f.length = f.fd ? kFd[rng.next_below(kFd.size())] : static_cast<std::uint8_t>(rng.next_below(9));
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng.next());
    // Keep the nodes operational for the end check (no NMT), and SYNCs are tested above: a random
    // counter would jump the plant by up to 239 periods of random torque.
    if (!f.extended && (f.id == co::kNmtCobId || f.id == co::kSyncCobId)) continue;
    send(f);
    if (i % 7 == 0) (void)devices_->service();
    (void)drain();
  }
  (void)devices_->service();
  (void)drain();
  const std::int64_t t = devices_->rig().now_ns();
  EXPECT_TRUE(sync().handled);
  EXPECT_GT(devices_->rig().now_ns(), t);
}

TEST_F(CanDevicesTest, TwoRunsAreBitIdenticalAndWriteTheirFiles) {
  const fs::path dir = fs::temp_directory_path() / ("vforce_can_devices_files_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> series;
  std::vector<std::string> summaries;
  for (int run = 0; run < 2; ++run) {
    devices_.reset();  // before its bus
    bus_ = std::make_unique<Bus>();
    for (std::size_t i = 0; i < Bus::kEndpoints; ++i) ASSERT_EQ(bus_->open(i, true), CanStatus::kOk);
    counter_ = 0;
    CanDevicesOptions options;
    options.timeseries_csv_path = (dir / ("timeseries" + std::to_string(run) + ".csv")).string();
    options.image_path_csv_path = (dir / "image_path.csv").string();
    options.faults = {{DeviceFaultKind::kCameraHide, 0, 0.1}};
    create(options);
    configure_and_start();
    ASSERT_NO_FATAL_FAILURE(enable());
    for (int k = 0; k < 200; ++k) {
      if (k % 10 == 0) master_heartbeat();
      const Cycle c = sync();
      ASSERT_TRUE(c.handled);
      ASSERT_TRUE(c.drive(0) && c.drive(1));
      // A joint PD on the measured position, in drive units (what the firmware's hold task does).
      std::array<std::int16_t, 2> permille{};
      for (std::size_t i = 0; i < 2; ++i) {
        const double q = co::position_rad(c.drive(i)->position_counts, units_);
        const double dq = co::velocity_rad_s(c.drive(i)->velocity_counts_s, units_);
        const double q0 = devices_->rig().start_q_rad()(static_cast<Eigen::Index>(i));
        permille[i] = co::torque_command(200.0 * (q0 - q) - 20.0 * dq, units_).permille;
      }
      send_rpdos(cia402::kEnableOperation, permille[0], permille[1]);
    }
    ASSERT_EQ(devices_->finish(), "");
    series.push_back(read_file(options.timeseries_csv_path));
    summaries.push_back(devices_->summary_json(1.0));
  }
  EXPECT_EQ(series[0], series[1]);
  EXPECT_EQ(summaries[0], summaries[1]);
  EXPECT_EQ(series[0].rfind(SimCanDevices::timeseries_header() + "\n", 0), 0u);
  // The run's rows only: from the enabled instant (the 4th SYNC) on, 1 + 200, and the header.
  EXPECT_EQ(std::count(series[0].begin(), series[0].end(), '\n'), 1 + 200 + 1);
  EXPECT_EQ(series[0].find("nan"), std::string::npos) << "every row has its torque";

  // The image path is the in-process run's.
  RunOptions in_process;
  in_process.image_path_csv_path = (dir / "in_process_path.csv").string();
  ASSERT_EQ(run_scenario(scenario_, in_process).error, "");
  EXPECT_EQ(read_file(dir / "image_path.csv"), read_file(dir / "in_process_path.csv"));

  const std::string json = devices_->summary_json(1.0);
  for (const char* key : {"\"steps\": 200,", "\"sim_time_s\": 0.2,", "\"syncs_handled\": 204,", "\"plant_periods\": 203,", "\"diverged\": false", "\"dx_rms_px\"",
                          "\"lambda_min_after_0_5s_n\"", "\"malformed_frames_camera\": 0", "\"quick_stop_t_s_drive2\": null",
                          "\"spec\": \"camera-hide@0.1\", \"applied_t_s\": 0.1", "\"image_path_points\": 300"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " in\n" << json;
  }
  fs::remove_all(dir);
}

TEST_F(CanDevicesTest, TheSummaryIsTheSummarisersOverTheRecords) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  for (int k = 0; k < 30; ++k) {
    ASSERT_TRUE(sync().handled);
    send_rpdos(cia402::kEnableOperation, 300, 200);
  }
  ASSERT_EQ(devices_->finish(), "");
  const std::vector<SyncRecord>& r = devices_->records();
  ASSERT_EQ(r.size(), 31u);  // the enabled instant, then 30
  double sq = 0.0, lambda_max = -1.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const SyncRecord& rec = r[i];
    EXPECT_EQ(rec.t_ns, static_cast<std::int64_t>(i) * kPeriodNs);
    sq += rec.dx_px.squaredNorm();
    lambda_max = std::max(lambda_max, rec.lambda_n);
    // x_d(t) as the task forms it: u_d = start pixel + rate·t.
    EXPECT_DOUBLE_EQ(rec.xd_px(0), scenario_.task.start_pixel_px[0] + scenario_.task.xd_rate_px_s * static_cast<double>(rec.t_ns) * 1e-9);
    EXPECT_DOUBLE_EQ(rec.lambda_d_n, scenario_.task.lambda_d_offset_n +
                                         scenario_.task.lambda_d_amplitude_n *
                                             std::sin(scenario_.task.lambda_d_omega_rad_s * static_cast<double>(rec.t_ns) * 1e-9));
  }
  EXPECT_DOUBLE_EQ(devices_->summary().dx_rms_px, std::sqrt(sq / static_cast<double>(r.size())));
  EXPECT_EQ(devices_->summary().lambda_max_n, lambda_max);
  EXPECT_EQ(devices_->summary().steps, 30u);
}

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

TEST(DeviceFaultSpec, ParsesEveryKindAndRefusesBadSpecs) {
  for (const char* spec : {"hb-stop:1@2", "silent:4@0.5", "drive-fault:2@0", "camera-stop@1.25", "camera-hide@3",
                           "ft-saturate@2", "ft-zero@10"}) {
    const DeviceFaultParse p = parse_device_fault(spec);
    ASSERT_TRUE(p.fault.has_value()) << spec << ": " << p.error;
    EXPECT_EQ(to_string(*p.fault), spec);
  }
  const DeviceFaultParse hb = parse_device_fault("hb-stop:3@2.5");
  ASSERT_TRUE(hb.fault.has_value());
  EXPECT_EQ(hb.fault->kind, DeviceFaultKind::kHeartbeatStop);
  EXPECT_EQ(hb.fault->node, 3);
  EXPECT_EQ(hb.fault->at_s, 2.5);
  for (const char* bad : {"", "hb-stop", "hb-stop@1", "hb-stop:0@1", "hb-stop:5@1", "hb-stop:x@1", "drive-fault:3@1",
                          "camera-stop:1@1", "camera-stop@", "camera-stop@-1", "camera-stop@1s", "camera-stop@nan",
                          "explode@1"}) {
    const DeviceFaultParse p = parse_device_fault(bad);
    EXPECT_FALSE(p.fault.has_value()) << bad;
    EXPECT_NE(p.error.find(std::string("'") + bad + "'"), std::string::npos) << p.error;
  }
}

// The CLI's devices subcommand, as far as it goes without a CAN interface in the kernel.
int run_cli(const std::string& args, std::string& err) {
  const fs::path err_path = fs::temp_directory_path() / ("vforce_can_devices_cli_err_" + std::to_string(getpid()) + ".txt");
  const std::string command = std::string(VFORCE_SIM_EXE) + " " + args + " >/dev/null 2>" + err_path.string();
  const int status = std::system(command.c_str());
  err = read_file(err_path);
  fs::remove(err_path);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(VforceSimDevices, BadArgumentsAreClearErrors) {
  const fs::path out = fs::temp_directory_path() / ("vforce_can_devices_cli_" + std::to_string(getpid()));
  std::string err;
  EXPECT_EQ(run_cli("devices --out " + out.string(), err), 2);
  EXPECT_NE(err.find("--can"), std::string::npos) << err;
  EXPECT_EQ(run_cli("devices --can vcan0 --fault hb-stop:9@1 --out " + out.string(), err), 2);
  EXPECT_NE(err.find("'hb-stop:9@1'"), std::string::npos) << err;
  EXPECT_EQ(run_cli("devices --can vcan0 --mode fast --out " + out.string(), err), 2);
  EXPECT_NE(err.find("lockstep or realtime"), std::string::npos) << err;
  EXPECT_EQ(run_cli("--fault ft-zero@1 --out " + out.string(), err), 2);
  EXPECT_NE(err.find("--fault"), std::string::npos) << err;
  EXPECT_NE(err.find("for devices"), std::string::npos) << err;  // "… is for devices and canrun"
  // An interface that does not exist (or a kernel without CAN): a clear error, not a crash.
  EXPECT_EQ(run_cli("devices --can vforce-no-such-if --out " + out.string(), err), 2);
  EXPECT_NE(err.find("cannot open vforce-no-such-if"), std::string::npos) << err;
  fs::remove_all(out);
}

TEST(VforceSimDevices, HelpDescribesTheSubcommand) {
  const fs::path out = fs::temp_directory_path() / ("vforce_can_devices_help_" + std::to_string(getpid()) + ".txt");
  const std::string command = std::string(VFORCE_SIM_EXE) + " --help >" + out.string();
  ASSERT_EQ(std::system(command.c_str()), 0);
  const std::string help = read_file(out);
  fs::remove(out);
  for (const char* word : {"vforce-sim devices --can IF", "--fault SPEC", "hb-stop:N@T", "--idle-timeout-s", "realtime",
                           "--drive-process N", "drive N process: pid P"}) {
    EXPECT_NE(help.find(word), std::string::npos) << word;
  }
}

// How fast lockstep runs in-process: a joint PD master for one simulated second. Measured, printed,
// never asserted (speed depends on the machine).
TEST_F(CanDevicesTest, LockstepSpeedInProcess) {
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  const auto start = std::chrono::steady_clock::now();
  constexpr int kCycles = 1000;
  for (int k = 0; k < kCycles; ++k) {
    if (k % 10 == 0) master_heartbeat();
    const Cycle c = sync();
    ASSERT_TRUE(c.handled);
    ASSERT_TRUE(c.drive(0) && c.drive(1));
    std::array<std::int16_t, 2> permille{};
    for (std::size_t i = 0; i < 2; ++i) {
      const double q = co::position_rad(c.drive(i)->position_counts, units_);
      const double dq = co::velocity_rad_s(c.drive(i)->velocity_counts_s, units_);
      permille[i] = co::torque_command(200.0 * (devices_->rig().start_q_rad()(static_cast<Eigen::Index>(i)) - q) - 20.0 * dq, units_).permille;
    }
    send_rpdos(cia402::kEnableOperation, permille[0], permille[1]);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(devices_->diverged());
  EXPECT_LT(devices_->summary().tool_drift_max_m, 0.05) << "the PD holds the start pose";
  RecordProperty("wall_s_per_simulated_s", std::to_string(wall_s));
  std::printf("lockstep in-process: %.4f s wall per simulated second (%.1f us per SYNC)\n", wall_s,
              wall_s / kCycles * 1e6);
}

// --- a drive in its own process (--drive-process; sim/remote_drive_link.hpp) ---------------------

// The scripted master's run with a joint PD on the measured positions (as TwoRunsAreBitIdentical),
// the devices unsplit or with drive `remote` + 1 behind a link: the time series, the summary, and
// every frame the master received from the run's first cycle on.
struct Trace {
  std::string series;
  std::string summary;
  std::vector<std::string> frames;
};

class CanDevicesSplitTest : public CanDevicesTest {
 protected:
  // pipelined: the master sends its RPDOs right behind the SYNC (computed from the TPDOs of the
  // cycle before), so that they wait in the devices' queues while the SYNC is handled; and the
  // last 20 cycles send the quick stop.
  Trace scripted_run(std::optional<std::size_t> remote, const std::vector<DeviceFault>& faults, int cycles,
                     bool pipelined = false) {
    Trace trace;
    const fs::path dir = fs::temp_directory_path() / ("vforce_can_devices_split_" + std::to_string(getpid()));
    fs::create_directories(dir);
    devices_.reset();
    split_.reset();
    bus_ = std::make_unique<Bus>();
    for (std::size_t i = 0; i < Bus::kEndpoints; ++i) EXPECT_EQ(bus_->open(i, true), CanStatus::kOk);
    counter_ = 0;
    if (remote) split(*remote);
    CanDevicesOptions options;
    options.timeseries_csv_path = (dir / "timeseries.csv").string();
    options.faults = faults;
    create(options);
    if (devices_ == nullptr) return trace;
    configure_and_start();  // the boot-ups in node order, and every SDO answered
    enable();
    std::array<DriveTpdo, 2> last{};
    std::array<std::int16_t, 2> permille{};
    for (int k = 0; k < cycles; ++k) {
      if (k % 10 == 0) master_heartbeat();
      const std::uint16_t controlword = pipelined && k >= cycles - 20 ? cia402::kQuickStop : cia402::kEnableOperation;
      Cycle c;
      if (pipelined) {
        CanFrame frame = co::sync_frame();
        counter_ = static_cast<std::uint8_t>(counter_ % rig::kSyncCounterOverflow + 1);
        frame.length = 1;
        frame.data[0] = counter_;
        send(frame);
        send_rpdos(controlword, permille[0], permille[1]);
        c.handled = devices_->service();
        c.frames = drain();
      } else {
        c = sync();
      }
      EXPECT_TRUE(c.handled) << "cycle " << k;
      for (const CanFrame& f : c.frames) trace.frames.push_back(frame_text(f));
      for (std::size_t i = 0; i < 2; ++i) {
        if (const auto d = c.drive(i)) last[i] = *d;
        const double q = co::position_rad(last[i].position_counts, units_);
        const double dq = co::velocity_rad_s(last[i].velocity_counts_s, units_);
        const double q0 = devices_->rig().start_q_rad()(static_cast<Eigen::Index>(i));
        permille[i] = co::torque_command(200.0 * (q0 - q) - 20.0 * dq, units_).permille;
      }
      if (!pipelined) send_rpdos(controlword, permille[0], permille[1]);
    }
    EXPECT_EQ(devices_->finish(), "");
    trace.series = read_file(options.timeseries_csv_path);
    trace.summary = devices_->summary_json(1.0);
    fs::remove_all(dir);
    return trace;
  }
};

TEST_F(CanDevicesSplitTest, ADriveInItsOwnProcessGivesTheUnsplitRunBitForBit) {
  struct Case {
    std::size_t remote;
    std::vector<DeviceFault> faults;
    bool pipelined = false;
  };
  const std::vector<Case> cases = {
      {1, {}},
      {0, {}},
      {1, {{DeviceFaultKind::kHeartbeatStop, 2, 0.05}, {DeviceFaultKind::kCameraHide, 0, 0.1}}},
      {1, {{DeviceFaultKind::kDriveFault, 2, 0.12}}},
      {0, {{DeviceFaultKind::kSilent, 1, 0.08}}},
      {1, {{DeviceFaultKind::kSilent, 1, 0.08}}},  // the local drive dies, the remote one goes on
      // The drive's next frames (a torque, the quick stop) already wait when its SYNC is handled:
      // the tick records its state as of the SYNC, and the torque acts from the next period.
      {1, {}, true},
      {0, {}, true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("drive " + std::to_string(c.remote + 1) + " remote, " + std::to_string(c.faults.size()) + " fault(s)" +
                 (c.faults.empty() ? "" : ", first " + to_string(c.faults[0])) + (c.pipelined ? ", pipelined" : ""));
    const Trace unsplit = scripted_run(std::nullopt, c.faults, 300, c.pipelined);
    const Trace split = scripted_run(c.remote, c.faults, 300, c.pipelined);
    ASSERT_FALSE(unsplit.series.empty());
    EXPECT_EQ(std::count(unsplit.series.begin(), unsplit.series.end(), '\n'), 1 + 301);
    EXPECT_TRUE(split.series == unsplit.series) << "the time series differ";
    EXPECT_EQ(split.frames, unsplit.frames) << "the master saw other frames, or in another order";
    EXPECT_EQ(without_drive_process_keys(split.summary), unsplit.summary);
    EXPECT_NE(split.summary.find("\"drive_process_node\": " + std::to_string(c.remote + 1) + ","), std::string::npos) << split.summary;
    EXPECT_NE(split.summary.find("\"drive_process_lost_t_s\": null"), std::string::npos) << split.summary;
    EXPECT_EQ(unsplit.summary.find("drive_process"), std::string::npos);
    const Csv csv = parse_csv(split.series);
    const std::size_t q1 = csv.column("q1_rad");
    EXPECT_NE(csv.rows.front()[q1], csv.rows.back()[q1]) << "the plant moved: the comparison compared something";
  }
}

// Real time: the same calls at the same clock give the same plant with the drive split (its
// torque, reported when it changes, drives the plant between SYNCs); the frames' order may differ
// (the far end runs its heartbeats on its own clock).
TEST_F(CanDevicesSplitTest, InRealTimeTheSplitRigFollowsTheClockAsTheUnsplitOne) {
  std::vector<std::string> series;
  const fs::path dir = fs::temp_directory_path() / ("vforce_can_devices_split_rt_" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const bool split_run : {false, true}) {
    devices_.reset();
    split_.reset();
    bus_ = std::make_unique<Bus>();
    for (std::size_t i = 0; i < Bus::kEndpoints; ++i) ASSERT_EQ(bus_->open(i, true), CanStatus::kOk);
    counter_ = 0;
    clock_ns_ = 1'000'000'000;
    if (split_run) split(1, 2'000'000'000, true);
    CanDevicesOptions options;
    options.mode = CanDevicesMode::kRealtime;
    options.timeseries_csv_path = (dir / "timeseries.csv").string();
    create(options);
    configure_and_start();
    std::array<DriveTpdo, 2> last{};
    for (int k = 0; k < 300; ++k) {
      const std::int64_t t = 2'000'000'000 + k * kPeriodNs;
      if (k % 10 == 0) {
        clock_ns_ = t - 100'000;
        master_heartbeat();
        (void)service_devices();
        (void)drain();
      }
      clock_ns_ = t + 50'000;  // the SYNC 50 µs into the plant's period
      const Cycle c = sync();
      ASSERT_TRUE(c.handled) << "cycle " << k;
      clock_ns_ = t + 500'000;
      std::array<std::int16_t, 2> permille{};
      for (std::size_t i = 0; i < 2; ++i) {
        if (const auto d = c.drive(i)) last[i] = *d;
        const double q = co::position_rad(last[i].position_counts, units_);
        const double dq = co::velocity_rad_s(last[i].velocity_counts_s, units_);
        permille[i] = co::torque_command(200.0 * (devices_->rig().start_q_rad()(static_cast<Eigen::Index>(i)) - q) - 20.0 * dq,
                                         units_).permille;
      }
      const std::uint16_t cw = k == 0 ? cia402::kShutdown : (k == 1 ? cia402::kSwitchOn : cia402::kEnableOperation);
      send_rpdos(cw, permille[0], permille[1]);
      (void)service_devices();
      (void)drain();
    }
    ASSERT_EQ(devices_->finish(), "");
    EXPECT_EQ(devices_->counters().realtime_overruns, 0u);
    series.push_back(read_file(options.timeseries_csv_path));
  }
  fs::remove_all(dir);
  ASSERT_EQ(std::count(series[0].begin(), series[0].end(), '\n'), 1 + 297) << "from the SYNC that found both enabled (the 4th)";
  EXPECT_TRUE(series[1] == series[0]) << "the time series differ";
  const Csv csv = parse_csv(series[1]);
  EXPECT_NE(csv.rows.front()[csv.column("q2_rad")], csv.rows.back()[csv.column("q2_rad")]) << "the plant moved";
}

TEST_F(CanDevicesSplitTest, AHungDriveProcessIsLostAfterTheTimeoutAndTheSyncsGoOn) {
  split(1, 50'000'000);  // 50 ms
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(sync().handled);
    send_rpdos(cia402::kEnableOperation, 100, 100);
  }
  EXPECT_NE(devices_->drive_view(1).applied_torque_nm, 0.0);
  split_->child = SplitDrive::Child::kHung;
  Cycle c = sync();
  EXPECT_FALSE(c.handled) << "the barrier waits for the drive's report";
  EXPECT_TRUE(split_->link->alive());
  const auto start = std::chrono::steady_clock::now();
  while (!c.handled && std::chrono::steady_clock::now() - start < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    c.handled = devices_->service();
    for (const CanFrame& f : drain()) c.frames.push_back(f);
  }
  ASSERT_TRUE(c.handled) << "the SYNC is served once the link is lost";
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(waited_s, 0.045);
  EXPECT_FALSE(split_->link->alive());
  EXPECT_NE(split_->link->lost_reason().find("no report"), std::string::npos) << split_->link->lost_reason();
  EXPECT_FALSE(c.drive(1).has_value());
  EXPECT_TRUE(c.drive(0) && c.force()) << "the others answer the SYNC";
  EXPECT_EQ(devices_->remote_drive_lost_ns(), 5 * kPeriodNs) << "found lost before the SYNC of 6 ms was handled";
  EXPECT_EQ(devices_->drive_view(1).applied_torque_nm, 0.0);
  for (int k = 0; k < 10; ++k) {
    send_rpdos(cia402::kEnableOperation, 100, 100);
    ASSERT_TRUE(sync().handled) << "not waited for any more";
  }
}

TEST_F(CanDevicesSplitTest, ADriveProcessThatHangsInItsSyncIsLostAndTheSyncCompletes) {
  split(0, 50'000'000);
  create();
  configure_and_start();
  ASSERT_NO_FATAL_FAILURE(enable());
  send_rpdos(cia402::kEnableOperation, 100, 100);
  ASSERT_TRUE(sync().handled);
  send_rpdos(cia402::kEnableOperation, 100, 100);
  split_->child = SplitDrive::Child::kHangAfterPending;
  const Cycle c = sync();  // the request to complete its SYNC times out: 50 ms in this call
  ASSERT_TRUE(c.handled);
  EXPECT_FALSE(split_->link->alive());
  EXPECT_NE(split_->link->lost_reason().find("no answer"), std::string::npos) << split_->link->lost_reason();
  EXPECT_FALSE(c.drive(0).has_value());
  EXPECT_TRUE(c.drive(1) && c.force());
  ASSERT_TRUE(c.record.has_value());
  // The torque it reported with its SYNC acted over the period; none from now on.
  EXPECT_EQ(devices_->records()[devices_->records().size() - 2].tau_nm(0), co::torque_nm(100, units_));
  EXPECT_EQ(devices_->drive_view(0).applied_torque_nm, 0.0);
  send_rpdos(cia402::kEnableOperation, 100, 100);
  EXPECT_TRUE(sync().handled);
}

// With the rig's own master (the firmware's: start-up by SDO, the CiA 402 enable, the cycle,
// the supervision) on the virtual bus: a joint PD for `cycles` cycles; the devices unsplit or with
// drive `remote` + 1 behind a link, whose child dies (closes its end) before cycle `kill_at`.
struct RigMasterRun {
  std::string series;
  std::vector<std::string> log;  // every frame on the bus, in order (a listener's)
  co::MasterFaultInfo fault;
  std::int64_t first_cycle_ns = 0;
  std::int64_t period_ns = 0;
  std::uint64_t syncs = 0;
  std::vector<SyncRecord> records;
  std::optional<std::int64_t> lost_ns;
  std::optional<std::int64_t> drive1_quick_stop_ns;  // device time
  std::int64_t enabled_at_ns = 0;                    // the rig's time of the run's t = 0
  std::string summary;
};

RigMasterRun run_rig_master(std::optional<std::size_t> remote, int cycles, int kill_at = -1) {
  using MasterBus = hal::VirtualCanBus<6, 1024>;
  constexpr std::size_t kListener = 5;
  RigMasterRun run;
  const setup::Scenario scenario = paper();
  const fs::path csv = fs::temp_directory_path() / ("vforce_can_devices_rig_master_" + std::to_string(getpid()) + ".csv");
  auto bus = std::make_unique<MasterBus>();
  for (std::size_t i = 0; i < MasterBus::kEndpoints; ++i) EXPECT_EQ(bus->open(i, true), CanStatus::kOk);
  std::unique_ptr<SplitDrive> split;
  CanDevicesTransports transports{&bus->endpoint(1), &bus->endpoint(2), &bus->endpoint(3), &bus->endpoint(4)};
  CanDevicesOptions options;
  options.timeseries_csv_path = csv.string();
  if (remote) {
    split = SplitDrive::make(bus->endpoint(*remote + 1), rig::kDriveNodes[*remote],
                             static_cast<std::int32_t>(scenario.encoder.counts_per_rev), 2'000'000'000);
    transports[*remote] = nullptr;
    options.remote_drive = split->link.get();
  }
  std::string error;
  std::unique_ptr<SimCanDevices> devices = SimCanDevices::create(scenario, transports, options, error);
  EXPECT_NE(devices, nullptr) << error;
  if (!devices) return run;
  auto master = std::make_unique<co::RigMaster>(bus->endpoint(0));
  co::RigJointDrives drives(*master);
  const auto listen = [&] {
    CanFrame f;
    while (bus->endpoint(kListener).receive(f) == CanStatus::kOk) run.log.push_back(frame_text(f));
  };
  co::MasterConfig config;
  run.period_ns = config.period_ns;
  std::int64_t now_ns = 0;
  devices->power_on();
  EXPECT_TRUE(master->start(config, now_ns));
  for (int round = 0; round < 20000 && !master->cycles_running() && master->phase() != co::MasterPhase::kStopped; ++round) {
    (void)devices->service();
    master->poll(now_ns);
    listen();
    now_ns += 100'000;
  }
  EXPECT_TRUE(master->cycles_running()) << co::to_string(master->fault().fault);
  run.first_cycle_ns = now_ns;
  const Eigen::Vector2d q0 = devices->rig().start_q_rad();
  for (int k = 0; k < cycles; ++k) {
    const std::int64_t t_ns = now_ns + k * config.period_ns;
    if (k == kill_at && split) split->node->close();  // the drive's process dies
    master->begin_cycle(t_ns);
    (void)devices->service();
    master->poll(t_ns);
    master->close_inputs(t_ns);
    hal::JointSample<2> joints;
    if (master->phase() == co::MasterPhase::kOperational && drives.read(joints) == hal::DeviceStatus::kOk) {
      std::array<double, 2> tau{};
      for (std::size_t i = 0; i < 2; ++i) {
        tau[i] = 200.0 * (q0(static_cast<Eigen::Index>(i)) - joints.q_rad[i]) - 20.0 * joints.dq_rad_s[i];
      }
      (void)drives.command_torque(tau);
    }
    master->finish_cycle(t_ns);
    (void)devices->service();
    listen();
  }
  EXPECT_EQ(devices->finish(), "");
  run.series = read_file(csv);
  fs::remove(csv);
  run.fault = master->fault();
  run.syncs = devices->counters().syncs;
  run.records = devices->records();
  run.lost_ns = devices->remote_drive_lost_ns();
  run.drive1_quick_stop_ns = devices->drive_view(0).first_quick_stop_ns;
  run.summary = devices->summary_json(1.0);
  devices.reset();
  return run;
}

TEST(CanDevicesSplit, TheRigMasterRunsASplitRigAsTheUnsplitOneBitForBit) {
  const RigMasterRun unsplit = run_rig_master(std::nullopt, 400);
  ASSERT_FALSE(unsplit.series.empty());
  EXPECT_EQ(unsplit.fault.fault, co::MasterFault::kNone) << co::to_string(unsplit.fault.fault);
  EXPECT_GT(unsplit.records.size(), 380u) << "the run went through the enable sequence into operation";
  for (const std::size_t remote : {std::size_t{1}, std::size_t{0}}) {
    SCOPED_TRACE("drive " + std::to_string(remote + 1) + " remote");
    const RigMasterRun split = run_rig_master(remote, 400);
    EXPECT_EQ(split.fault.fault, co::MasterFault::kNone) << co::to_string(split.fault.fault);
    EXPECT_TRUE(split.series == unsplit.series) << "the time series differ";
    EXPECT_EQ(split.log.size(), unsplit.log.size());
    EXPECT_TRUE(split.log == unsplit.log) << "the bus carried other frames, or in another order";
    EXPECT_EQ(without_drive_process_keys(split.summary), unsplit.summary);
  }
}

TEST(CanDevicesSplit, WhenTheDriveProcessDiesTheRestRunsOnAndTheMasterStopsTheOtherDrive) {
  constexpr int kKillAt = 200;
  const RigMasterRun run = run_rig_master(std::size_t{1}, 260, kKillAt);
  ASSERT_TRUE(run.lost_ns.has_value()) << "the link's end of file was noticed";
  // The master: drive 2's TPDO missing for stale_cycles (3) cycles, then the quick stop.
  EXPECT_EQ(run.fault.fault, co::MasterFault::kPdoStale) << co::to_string(run.fault.fault);
  EXPECT_EQ(run.fault.node, 2);
  const std::int64_t killed_ns = run.first_cycle_ns + kKillAt * run.period_ns;  // the master's clock
  EXPECT_EQ(run.fault.t_ns, killed_ns + 2 * run.period_ns) << "stale in the third cycle without it";
  ASSERT_TRUE(run.drive1_quick_stop_ns.has_value()) << "drive 1 was stopped";
  // The devices served every SYNC, waiting for nobody: the master's cycles all came through.
  EXPECT_GE(run.syncs, 260u);
  ASSERT_FALSE(run.records.empty());
  // From the lost instant on, the dead drive applies no torque; drive 1 its commands until the stop.
  bool saw_after = false;
  for (const SyncRecord& r : run.records) {
    if (r.t_ns < *run.lost_ns) continue;
    saw_after = true;
    EXPECT_EQ(r.tau_nm(1), 0.0) << "t = " << r.t_ns;
  }
  EXPECT_TRUE(saw_after);
  bool drive1_torque_after = false;
  for (const SyncRecord& r : run.records) {
    if (r.t_ns >= *run.lost_ns && r.tau_nm(0) != 0.0) drive1_torque_after = true;
  }
  EXPECT_TRUE(drive1_torque_after) << "drive 1 acts until the master stops it";
  EXPECT_EQ(run.records.back().drive_states[0], cia402::State::kQuickStopActive);
  EXPECT_EQ(run.records.back().state.dq_rad_s, Eigen::Vector2d::Zero()) << "held by the brakes after the stop";
  EXPECT_NE(run.summary.find("\"drive_process_lost_t_s\": " + std::to_string(*run.lost_ns / 1'000'000 / 1000) + "."),
            std::string::npos)
      << run.summary;
  EXPECT_NE(run.summary.find("end of file"), std::string::npos) << run.summary;
  EXPECT_EQ(run.summary.find("\"quick_stop_t_s_drive1\": null"), std::string::npos) << run.summary;
  std::printf("drive 2 process dies before cycle %d: link lost at run time %.3f s, master stale fault at cycle +%lld, "
              "drive 1 in quick stop\n",
              kKillAt, static_cast<double>(*run.lost_ns) * 1e-9,
              static_cast<long long>((run.fault.t_ns - killed_ns) / run.period_ns));
}

TEST(VforceSimDevices, DriveProcessNeedsADriveNode) {
  const fs::path out = fs::temp_directory_path() / ("vforce_can_devices_cli_dp_" + std::to_string(getpid()));
  std::string err;
  EXPECT_EQ(run_cli("devices --can vcan0 --drive-process 3 --out " + out.string(), err), 2);
  EXPECT_NE(err.find("--drive-process needs a drive node"), std::string::npos) << err;
  EXPECT_EQ(run_cli("--drive-process 1 --out " + out.string(), err), 2);
  EXPECT_NE(err.find("for devices"), std::string::npos) << err;
  // Without CAN in the kernel the child cannot open its socket: a clear error, and no child left.
  EXPECT_EQ(run_cli("devices --can vforce-no-such-if --drive-process 2 --out " + out.string(), err), 2);
  EXPECT_NE(err.find("drive 2 process: cannot open vforce-no-such-if"), std::string::npos) << err;
  EXPECT_NE(err.find("did not start"), std::string::npos) << err;
  fs::remove_all(out);
}

}  // namespace
}  // namespace vforce::sim
