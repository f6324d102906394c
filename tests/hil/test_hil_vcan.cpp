// Host-in-the-loop on a real SocketCAN bus (vcan0 in the QEMU guest, or a host's own vcan0): the
// firmware (vforce-fw), the simulated devices (vforce-sim devices) and candump as separate
// processes (tests/hil/hil_session.sh). Checked here, on the host, from what the session left:
//   - paper-robust in lockstep for 10 s meets the tracking bounds, and its time series is the in-process
//     CAN run's, byte for byte (same frames in the same order, same code, same floating point);
//   - the candump log passes the independent tshark check;
//   - the fault table's rows over vcan (each session's files stay in <build>/hil/<row>/): a drive's heartbeat stops, a drive dies, the devices'
//     process is killed, the firmware process is killed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "vforce/sim/can_run.hpp"
#include "vforce/setup/scenario.hpp"

namespace vforce::sim {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// A number after key in a summary.json ("key": 1.5) or a "key value" line file; NaN when absent.
// (No std::regex: GCC 12 warns inside it at -O1 with the sanitizers.)
double number_after(const std::string& text, const std::string& key) {
  for (const std::string& pattern : {"\"" + key + "\":", key + " "}) {
    std::size_t at = text.find(pattern);
    while (at != std::string::npos && at > 0 && pattern[0] != '"' && text[at - 1] != '\n') {
      at = text.find(pattern, at + 1);  // a "key value" line: the key starts a line
    }
    if (at == std::string::npos) continue;
    const char* begin = text.c_str() + at + pattern.size();
    char* end = nullptr;
    const double value = std::strtod(begin, &end);
    if (end != begin) return value;
  }
  return std::nan("");
}

struct Session {
  int vm_status = -1;
  fs::path out;
  std::string log;  // the VM's output
  std::string session;
  std::string fw_out;
  std::string devices_summary;
  [[nodiscard]] int fw_rc() const { return static_cast<int>(number_after(session, "fw_rc")); }
  [[nodiscard]] int devices_rc() const { return static_cast<int>(number_after(session, "devices_rc")); }
  [[nodiscard]] double fw_wall_s() const { return number_after(session, "fw_end") - number_after(session, "fw_start"); }
};

// The emulated machine is slow, and slower still when the host is busy (the sanitizer build, other
// jobs): the firmware waits longer for boot-ups and, in lockstep, for a cycle's PDOs than on a rig.
// Neither changes what a run computes; a timeout that strikes fails the row.
constexpr const char* kSlowMachine = " --boot-timeout-s 30 --sdo-timeout-s 5";
constexpr const char* kSlowLockstep = " --lockstep-timeout-s 3";

// Runs hil_session.sh in the guest (or natively where vcan0 exists).
Session run_session(const std::string& name, const std::string& mode, const std::string& devices_args,
                    std::string fw_args, const std::string& env = "") {
  fw_args += kSlowMachine;
  if (mode == "lockstep") fw_args += kSlowLockstep;
  Session s;
  // Kept as the test's artefacts (the candump log above all): <build>/hil/<name>/.
  s.out = fs::path(VFORCE_BINARY_DIR) / "hil" / name;
  fs::remove_all(s.out);
  fs::create_directories(s.out);
  std::string envs;
  std::stringstream env_list(env);
  for (std::string e; env_list >> e;) envs += " --env " + e;
  const std::string command = std::string("bash ") + VFORCE_SOURCE_DIR + "/toolchain/vm/run-in-vm.sh --native-if-possible --timeout 900 --out " +
                              s.out.string() + envs + " -- bash " + VFORCE_SOURCE_DIR + "/tests/hil/hil_session.sh " +
                              VFORCE_BINARY_DIR + " " + s.out.string() + " " + mode + " " + devices_args + " -- " + fw_args +
                              " > " + (s.out / "vm.txt").string() + " 2>&1";
  s.vm_status = std::system(command.c_str());
  s.log = read_text(s.out / "vm.txt");
  s.session = read_text(s.out / "session.txt");
  s.fw_out = read_text(s.out / "fw.out");
  s.devices_summary = read_text(s.out / "devices" / "summary.json");
  return s;
}

setup::Scenario bundled(const std::string& name) {
  const setup::ScenarioLoad load = setup::load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/" + name + ".yaml");
  EXPECT_TRUE(load.scenario.has_value()) << load.error;
  return *load.scenario;
}

TEST(HilVcan, PaperRobustInLockstepMeetsTheBoundsAndIsTheInProcessCanRunByteForByte) {
  // Devices serve 3 periods past the run: the firmware's orderly stop (one quick-stop cycle, two
  // confirming); their summary scores the 10 s run.
  const Session s = run_session("lockstep", "lockstep", "--duration-s 10.003", "");
  ASSERT_EQ(s.vm_status, 0) << s.log;
  EXPECT_EQ(s.fw_rc(), 0) << s.fw_out;
  EXPECT_EQ(s.devices_rc(), 0) << s.log;
  std::printf("  HIL lockstep 10 s in the VM: firmware wall %.1f s\n%s", s.fw_wall_s(), s.fw_out.c_str());

  const std::string& summary = s.devices_summary;
  EXPECT_LE(number_after(summary, "dx_max_last5_px"), 2.0) << summary;
  EXPECT_LE(number_after(summary, "dlambda_max_last5_n"), 0.5) << summary;
  EXPECT_GT(number_after(summary, "lambda_min_after_0_5s_n"), 0.0) << summary;
  EXPECT_EQ(number_after(summary, "steps"), 10000.0) << summary;
  std::printf("  HIL: dx_max_last5 %.4f px, dx_rms %.4f px, dlambda_max_last5 %.4f N, dlambda_rms_last5 %.4f N\n",
              number_after(summary, "dx_max_last5_px"), number_after(summary, "dx_rms_px"),
              number_after(summary, "dlambda_max_last5_n"), number_after(summary, "dlambda_rms_last5_n"));

  // The same run in-process, on the virtual bus.
  const fs::path reference = s.out / "in-process";
  fs::create_directories(reference);
  CanRunOptions options;
  options.timeseries_csv_path = (reference / "timeseries.csv").string();
  const CanRunResult in_process = run_can_lockstep(bundled("paper-robust"), options);
  ASSERT_EQ(in_process.error, "");
  const std::string hil_series = read_text(s.out / "devices" / "timeseries.csv");
  const std::string ref_series = read_text(reference / "timeseries.csv");
  ASSERT_FALSE(hil_series.empty());
  EXPECT_TRUE(hil_series == ref_series) << "the HIL time series differs from the in-process CAN run's ("
                                        << hil_series.size() << " vs " << ref_series.size() << " bytes)";

  // tshark's CANopen decoding of the candump log. In lockstep the log's times are wall-clock
  // times of an emulated machine, not the run's: the heartbeat periods are not judged by them.
  const std::string check = std::string(VFORCE_CANDUMP_CHECK_EXE) + " " + (s.out / "bus.log").string() + " --cycles " +
                            std::to_string(in_process.counters.cycles) + " --no-heartbeat-timing > " +
                            (s.out / "check.txt").string() + " 2>&1";
  const int check_status = std::system(check.c_str());
  const std::string report = read_text(s.out / "check.txt");
  EXPECT_EQ(check_status, 0) << report;
  std::printf("%s", report.c_str());
}

// Lockstep rows: the run's own time (simulated) decides; the devices' summary has the times at
// which each drive entered quick stop, in the run's time.
TEST(HilVcan, ADrivesHeartbeatStopsAndBothDrivesQuickStopWithinTheTimeout) {
  const Session s = run_session("hb-stop", "lockstep", "--duration-s 1.6 --fault hb-stop:1@1.0", "--duration-s 1.5");
  ASSERT_EQ(s.vm_status, 0) << s.log;
  EXPECT_EQ(s.fw_rc(), 5) << s.fw_out;
  EXPECT_NE(s.fw_out.find("heartbeat lost (node 1"), std::string::npos) << s.fw_out;
  const double stop1 = number_after(s.devices_summary, "quick_stop_t_s_drive1");
  const double stop2 = number_after(s.devices_summary, "quick_stop_t_s_drive2");
  ASSERT_TRUE(std::isfinite(stop1) && std::isfinite(stop2)) << s.devices_summary;
  const double all_stopped_s = std::max(stop1, stop2);
  // Detection at the 30 ms consumer timeout after the last heartbeat (≤ 10 ms before the fault),
  // then the quick stop in the same cycle: ≤ 30 ms + 2 periods after the fault.
  EXPECT_GT(all_stopped_s, 1.0);
  EXPECT_LE(all_stopped_s - 1.0, 0.030 + 0.002);
  std::printf("  over vcan: drive 1 heartbeat stops at 1.000 s -> both drives in quick stop at %.3f s (+%.1f ms)\n",
              all_stopped_s, (all_stopped_s - 1.0) * 1e3);
}

TEST(HilVcan, ADriveDiesAndTheOtherQuickStopsWithinThreeCycles) {
  const Session s = run_session("drive-dies", "lockstep", "--duration-s 1.6 --fault silent:2@1.0", "--duration-s 1.5");
  ASSERT_EQ(s.vm_status, 0) << s.log;
  EXPECT_EQ(s.fw_rc(), 5) << s.fw_out;
  EXPECT_NE(s.fw_out.find("PDO missing (node 2"), std::string::npos) << s.fw_out;
  const double stop1 = number_after(s.devices_summary, "quick_stop_t_s_drive1");
  ASSERT_TRUE(std::isfinite(stop1)) << s.devices_summary;
  // Stale after 3 missed cycles (1.000, 1.001, 1.002), the quick stop in that cycle.
  EXPECT_LE(stop1 - 1.0, 0.003 + 1e-9);
  std::printf("  over vcan: drive 2 dies at 1.000 s -> drive 1 in quick stop at %.3f s (+%.1f ms)\n", stop1,
              (stop1 - 1.0) * 1e3);
}

// A drive in its own process (vforce-sim devices --drive-process 2), SIGKILLed mid-run: the devices'
// process sees its link end and keeps the plant and the other nodes going; the master finds drive
// 2's PDO missing and stops drive 1.
TEST(HilVcan, ADriveProcessIsKilledAndTheOtherDriveQuickStopsWithinThreeCycles) {
  const Session s = run_session("drive-killed", "lockstep", "--duration-s 30 --drive-process 2", "--duration-s 20",
                                "VFORCE_KILL=drive2@5");
  ASSERT_EQ(s.vm_status, 0) << s.log;
  EXPECT_EQ(s.fw_rc(), 5) << s.fw_out;
  EXPECT_EQ(s.devices_rc(), 0) << read_text(s.out / "devices.out");
  EXPECT_NE(s.fw_out.find("PDO missing (node 2"), std::string::npos) << s.fw_out;
  const double lost = number_after(s.devices_summary, "drive_process_lost_t_s");
  const double stop1 = number_after(s.devices_summary, "quick_stop_t_s_drive1");
  ASSERT_TRUE(std::isfinite(lost) && std::isfinite(stop1)) << s.devices_summary;
  EXPECT_GE(stop1, lost);
  EXPECT_LE(stop1 - lost, 0.003 + 1e-9);  // 3 missed cycles, the quick stop in the third
  std::printf("  over vcan: drive 2's process killed at run time %.3f s -> drive 1 in quick stop at %.3f s (+%.1f ms)\n",
              lost, stop1, (stop1 - lost) * 1e3);
}

// The candump log's frames: time (guest wall clock), identifier, data.
struct LoggedFrame {
  double t_s = 0.0;
  unsigned id = 0;
  std::string data;
};
std::vector<LoggedFrame> read_log(const fs::path& path) {
  // "(1797064098.132681) vcan0 181##5<hex>" or "… 080#01"
  std::vector<LoggedFrame> frames;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.size() < 4 || line[0] != '(') continue;
    const std::size_t close = line.find(") ");
    const std::size_t space = line.find(' ', close + 2);
    const std::size_t hash = line.find('#', space);
    if (close == std::string::npos || space == std::string::npos || hash == std::string::npos) continue;
    LoggedFrame f;
    f.t_s = std::strtod(line.c_str() + 1, nullptr);
    f.id = static_cast<unsigned>(std::strtoul(line.substr(space + 1, hash - space - 1).c_str(), nullptr, 16));
    const std::size_t data = line[hash + 1] == '#' ? hash + 2 : hash + 1;
    f.data = line.substr(data);
    frames.push_back(f);
  }
  return frames;
}

TEST(HilVcan, TheDevicesProcessIsKilledAndTheMasterStopsWithinThreeCycles) {
  const Session s = run_session("devices-killed", "lockstep", "--duration-s 30", "--duration-s 20", "VFORCE_KILL=devices@4");
  ASSERT_EQ(s.vm_status, 0) << s.log;
  EXPECT_EQ(s.fw_rc(), 5) << s.fw_out;
  EXPECT_NE(s.fw_out.find("PDO missing"), std::string::npos) << s.fw_out;
  // In lockstep a cycle is a SYNC: count the SYNCs from the devices' last frame to the master's
  // quick stop (RPDO1 with controlword 0x0002).
  const std::vector<LoggedFrame> frames = read_log(s.out / "bus.log");
  std::size_t last_device = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if ((frames[i].id >= 0x181 && frames[i].id <= 0x184) || (frames[i].id >= 0x701 && frames[i].id <= 0x704)) last_device = i;
  }
  std::size_t syncs = 0, quick_stop = 0;
  for (std::size_t i = last_device + 1; i < frames.size(); ++i) {
    if (frames[i].id == 0x080) ++syncs;
    if ((frames[i].id == 0x201 || frames[i].id == 0x202) && frames[i].data.rfind("50200", 0) == 0) {
      quick_stop = i;
      break;
    }
  }
  ASSERT_GT(quick_stop, 0u) << "no quick stop after the devices died";
  EXPECT_LE(syncs, 3u);
  std::printf("  over vcan: devices killed -> the master's quick stop %zu SYNC(s) after their last frame\n", syncs);
}

// The master's death needs real time: in lockstep the devices' clock is the SYNC. The emulated
// machine cannot keep a 1 ms (or 4 ms) cycle, so this row runs hil-realtime (10 ms) with
// heartbeats of 100 ms and a 300 ms timeout, so that the guest's own scheduling gaps are not
// taken for a death. The drives must be in quick stop (their EMCY 0x8130, sent on the master's
// heartbeat loss) within that timeout of the master's last heartbeat. (The guest cannot keep even
// this loop in time: its stalls of tens of ms let the plant run on with a stale torque, and the
// supervisor may stop the run before the kill. --stay-after-stop keeps the firmware alive then,
// as on a board, so the kill always strikes a live master.)
TEST(HilVcan, TheFirmwareProcessIsKilledAndTheDrivesQuickStopWithinTheHeartbeatTimeout) {
#if defined(__SANITIZE_ADDRESS__)
  // Under the sanitizers the emulated machine stalls the real-time loop beyond any heartbeat
  // timeout a rig would use (seen: the drives lost the master while it was alive), so this row
  // measures nothing there. The release build runs it.
  GTEST_SKIP() << "real-time row: release build only (sanitizer build too slow for real time in the guest)";
#endif
  const Session s = run_session("fw-killed", "realtime", "--duration-s 60",
                                "--duration-s 50 --heartbeat-ms 100 --heartbeat-timeout-ms 300 --stale-cycles 20 "
                                "--stay-after-stop",
                                "VFORCE_SCENARIO=hil-realtime VFORCE_KILL=fw@6");
  ASSERT_EQ(s.vm_status, 0) << s.log;
  EXPECT_EQ(number_after(s.session, "fw_rc"), 137.0) << s.fw_out;  // SIGKILLed, not ended by itself
  ASSERT_NE(number_after(s.session, "killed_at"), 0.0);
  const std::vector<LoggedFrame> frames = read_log(s.out / "bus.log");
  double last_master_hb = -1.0, emcy1 = -1.0, emcy2 = -1.0;
  for (const LoggedFrame& f : frames) {
    if (f.id == 0x77F) last_master_hb = f.t_s;
  }
  for (const LoggedFrame& f : frames) {  // the drives' heartbeat-loss EMCY after the master's end
    if (f.t_s <= last_master_hb) continue;
    if (f.id == 0x081 && f.data.rfind("3081", 0) == 0 && emcy1 < 0.0) emcy1 = f.t_s;
    if (f.id == 0x082 && f.data.rfind("3081", 0) == 0 && emcy2 < 0.0) emcy2 = f.t_s;
  }
  ASSERT_GT(last_master_hb, 0.0);
  ASSERT_GT(emcy1, last_master_hb) << "drive 1 sent no heartbeat-loss EMCY after the master died";
  ASSERT_GT(emcy2, last_master_hb) << "drive 2 sent no heartbeat-loss EMCY after the master died";
  const double reaction_s = std::max(emcy1, emcy2) - last_master_hb;
  EXPECT_LE(reaction_s, 0.300 + 0.010);  // the timeout, and one step of the devices' loop
  std::printf("  over vcan: firmware killed -> both drives quick-stopped %.1f ms after its last heartbeat "
              "(timeout 300 ms)\n", reaction_s * 1e3);
}

}  // namespace
}  // namespace vforce::sim
