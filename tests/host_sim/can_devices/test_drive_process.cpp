// A drive in its own process (--drive-process; vforce/sim/remote_drive_link.hpp): the split rig
// gives the unsplit run bit for bit, in lockstep and in real time, with the scripted master and with
// the rig's own; a hung or dead drive process is lost and the rest runs on.
#include <gtest/gtest.h>

#include <unistd.h>

#include <thread>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "can_devices_fixture.hpp"
#include "vforce/hal/canopen/rig_devices.hpp"
#include "vforce/hal/canopen/rig_master.hpp"

namespace vforce::sim {
namespace {

using namespace testing;  // the scripted master: can_devices_fixture.hpp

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

}  // namespace
}  // namespace vforce::sim
