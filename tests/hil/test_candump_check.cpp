// vforce-candump-check must pass a good CANopen session and fail each kind of bad one. The
// sessions are synthetic `candump -L` logs, written as the kernel's candump writes them (CAN FD
// lines `ID##<flags><data>` with flags 5: BRS | FDF, as Linux 6.1 logs them), decoded by the real
// tshark: it must be installed (toolchain/deps.sh test); if it is not, these tests fail.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

// One frame of the log: when (µs from the start), what (candump's ID#DATA or ID##<flags>DATA) and a
// tag naming it, so that a test can take it out or change it.
struct Line {
  std::int64_t t_us = 0;
  std::string frame;
  std::string tag;
};

struct SessionSpec {
  int cycles = 250;              // past the SYNC counter's overflow (240)
  std::int64_t cycle_us = 1000;  // 1 kHz
  int camera_every = 1;          // the camera's frame rate = control rate / camera_every
  bool fd_sync = false;          // SYNC as a CAN FD frame
  bool start_each_node = false;  // NMT start to each device instead of to all
};

constexpr std::int64_t kNmtStartUs = 20'000;
constexpr std::int64_t kFirstSyncUs = 21'000;
constexpr std::int64_t kHeartbeatUs = 10'000;

std::string hex_bytes(const std::vector<unsigned>& bytes) {
  std::string text;
  std::array<char, 4> byte{};
  for (const unsigned b : bytes) {
    std::snprintf(byte.data(), byte.size(), "%02X", b & 0xFFu);
    text += byte.data();
  }
  return text;
}

std::string classic(unsigned id, const std::vector<unsigned>& bytes) {
  std::array<char, 8> text{};
  std::snprintf(text.data(), text.size(), "%03X#", id);
  return text.data() + hex_bytes(bytes);
}

std::string fd(unsigned id, const std::vector<unsigned>& bytes) {
  std::array<char, 8> text{};
  std::snprintf(text.data(), text.size(), "%03X##5", id);
  return text.data() + hex_bytes(bytes);
}

// A plausible session of the rig: boot-ups, the master's SDO configuration (heartbeat producer
// times, the SYNC counter overflow, and for the drives 0x6060 = 10), the NMT start, then the
// cycles: SYNC, the TPDO1 of every device, the RPDO1 to each drive; heartbeats of every node (and
// the master) every 10 ms throughout.
std::vector<Line> session(const SessionSpec& spec = {}) {
  std::vector<Line> lines;
  const std::vector<unsigned> devices = {1, 2, 3, 4};
  for (const unsigned node : devices)
    lines.push_back({100 + 10 * node, classic(0x700 + node, {0x00}), "bootup"});
  std::int64_t t = 1000;
  const auto sdo = [&](unsigned node, std::vector<unsigned> request, std::vector<unsigned> response,
                       const std::string& tag) {
    lines.push_back({t, classic(0x600 + node, request), tag});
    lines.push_back({t + 150, classic(0x580 + node, response), tag});
    t += 300;
  };
  for (const unsigned node : devices) {
    sdo(node, {0x2B, 0x17, 0x10, 0x00, 0x0A, 0x00, 0x00, 0x00},
        {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}, "sdo1017");
    sdo(node, {0x2F, 0x19, 0x10, 0x00, 0xF0, 0x00, 0x00, 0x00},
        {0x60, 0x19, 0x10, 0x00, 0, 0, 0, 0}, "sdo1019");
    if (node <= 2) {
      sdo(node, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00},
          {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}, "sdo6060:" + std::to_string(node));
    }
  }
  if (spec.start_each_node) {
    for (const unsigned node : devices)
      lines.push_back({kNmtStartUs + node, classic(0x000, {0x01, node}), "nmt"});
  } else {
    lines.push_back({kNmtStartUs, classic(0x000, {0x01, 0x00}), "nmt"});
  }
  std::int64_t end = kFirstSyncUs;
  for (int c = 1; c <= spec.cycles; ++c) {
    const std::int64_t t0 = kFirstSyncUs + (c - 1) * spec.cycle_us;
    const auto tag = [c](unsigned cob_id) {
      return "pdo:" + std::to_string(cob_id) + ":" + std::to_string(c);
    };
    const auto counter = static_cast<unsigned>((c - 1) % 240 + 1);
    lines.push_back({t0, spec.fd_sync ? fd(0x080, {counter}) : classic(0x080, {counter}),
                     "sync:" + std::to_string(c)});
    const auto u = static_cast<unsigned>(c);
    for (const unsigned node : {1u, 2u}) {  // statusword, position, velocity, 2 bytes of padding
      lines.push_back({t0 + 100 + 20 * node,
                       fd(0x180 + node, {0x37, 0x12, u, u >> 8, 0, 0, 0x10, 0, 0, 0, 0, 0}),
                       tag(0x180 + node)});
    }
    lines.push_back({t0 + 160,
                     fd(0x183, {0xE8, 0x03, 0, 0, 0x18, 0xFC, 0xFF, 0xFF, 0x00, u, u >> 8, 0}),
                     tag(0x183)});
    if ((c - 1) % spec.camera_every == 0) {
      lines.push_back({t0 + 180,
                       fd(0x184, {0, 0x82, 0, 0, 0, 0x50, 0, 0, u, u >> 8, 0, 0, 0xE8, 0x03, 0, 0}),
                       tag(0x184)});
    }
    for (const unsigned node : {1u, 2u}) {  // controlword 0x000F, torque
      lines.push_back(
          {t0 + 400 + 20 * node, fd(0x200 + node, {0x0F, 0x00, u, 0x00}), tag(0x200 + node)});
    }
    end = t0 + spec.cycle_us;
  }
  for (const unsigned node : {1u, 2u, 3u, 4u, 0x7Fu}) {
    for (std::int64_t h = 5000 + 37 * node; h < end; h += kHeartbeatUs) {
      const unsigned state = h < kNmtStartUs ? 0x7F : 0x05;
      lines.push_back({h, classic(0x700 + node, {state}), "hb:" + std::to_string(node)});
    }
  }
  return lines;
}

void drop(std::vector<Line>& lines, const std::string& tag) {
  const auto before = lines.size();
  std::erase_if(lines, [&](const Line& line) { return line.tag == tag; });
  ASSERT_LT(lines.size(), before) << "no line tagged " << tag;
}

struct Result {
  int status = -1;
  std::string output;
};

class CandumpCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vforce-candump-check-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    log_ = dir_ /
           (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".log");
  }
  // The log is kept when the test failed, or always with VFORCE_CANDUMP_KEEP_LOGS set (e.g. to
  // replay a session with canplayer on a real vcan0).
  void TearDown() override {
    if (HasFailure() || std::getenv("VFORCE_CANDUMP_KEEP_LOGS") != nullptr) return;
    fs::remove(log_);
    std::error_code ignored;
    fs::remove(dir_, ignored);  // (only once empty)
  }

  Result check(std::vector<Line> lines, const std::string& args = "--cycles 250") {
    std::stable_sort(lines.begin(), lines.end(),
                     [](const Line& a, const Line& b) { return a.t_us < b.t_us; });
    {
      std::ofstream out(log_);
      for (const auto& line : lines) {
        const std::int64_t us = 1'700'000'000'000'000 + line.t_us;
        std::array<char, 40> stamp{};
        std::snprintf(stamp.data(), stamp.size(), "(%lld.%06lld)",
                      static_cast<long long>(us / 1'000'000),
                      static_cast<long long>(us % 1'000'000));
        out << stamp.data() << " vcan0 " << line.frame << '\n';
      }
    }
    return run(std::string("'") + VFORCE_CANDUMP_CHECK_EXE + "' '" + log_.string() + "' " + args);
  }

  static Result run(const std::string& command) {
    Result result;
    FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
    if (pipe == nullptr) return result;
    std::array<char, 4096> buffer{};
    std::size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
      result.output.append(buffer.data(), n);
    const int status = ::pclose(pipe);
    result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return result;
  }

  fs::path dir_;
  fs::path log_;
};

#define EXPECT_CONTAINS(haystack, needle)                                                        \
  EXPECT_NE((haystack).find(needle), std::string::npos) << "expected '" << (needle) << "' in:\n" \
                                                        << (haystack)

// The decoder itself: without it every test here fails, and this one says why.
TEST_F(CandumpCheck, TsharkIsInstalled) {
  const Result result = run("tshark --version");
  ASSERT_EQ(result.status, 0)
      << "tshark is not installed or does not run (install the Debian package tshark: bash "
         "toolchain/deps.sh test):\n"
      << result.output;
  EXPECT_CONTAINS(result.output, "TShark");
}

TEST_F(CandumpCheck, GoodSessionPasses) {
  const Result result = check(session());
  EXPECT_EQ(result.status, 0) << result.output;
  EXPECT_CONTAINS(result.output, "candump-check: 7 passed, 0 failed");
  EXPECT_CONTAINS(result.output, "SYNC 250 (after the NMT start 250)");
  EXPECT_CONTAINS(result.output, "counter in sequence 1…240 (wraps: 1)");
  for (const char* pdo :
       {"PDO 0x181: 250 (data 12 bytes)", "PDO 0x182: 250", "PDO 0x183: 250",
        "PDO 0x184: 250 (data 16 bytes)", "PDO 0x201: 250 (data 4 bytes)", "PDO 0x202: 250"}) {
    EXPECT_CONTAINS(result.output, pdo);
  }
  for (const char* heartbeat : {"heartbeat 0x701 (node 1): 27", "heartbeat 0x704 (node 4): 27",
                                "heartbeat 0x77F (node 127): 27"}) {
    EXPECT_CONTAINS(result.output, heartbeat);
  }
  EXPECT_CONTAINS(result.output, "EMCY 0");
  EXPECT_CONTAINS(result.output, "node 2: 0x6060:00 = 10, expedited");
}

TEST_F(CandumpCheck, VariantsThatAreStillGoodPass) {
  SessionSpec spec;
  spec.fd_sync = true;
  spec.start_each_node = true;
  const Result result = check(session(spec));
  EXPECT_EQ(result.status, 0) << result.output;
  EXPECT_CONTAINS(result.output, "start of node 4");
}

TEST_F(CandumpCheck, MissingModeOfOperationWriteToOneDriveFails) {
  auto lines = session();
  drop(lines, "sdo6060:2");
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL sdo-6060");
  EXPECT_CONTAINS(result.output, "no SDO download of 0x6060:00 to node 2");
  EXPECT_CONTAINS(result.output, "node 1: 0x6060:00 = 10, expedited");
  EXPECT_CONTAINS(result.output, "candump-check: 6 passed, 1 failed");
}

TEST_F(CandumpCheck, WrongModeOfOperationFails) {
  auto lines = session();
  for (auto& line : lines) {
    if (line.tag == "sdo6060:1" && line.frame.starts_with("601#"))
      line.frame = "601#2F60600008000000";
  }
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "0x6060:00 written with 8 (1 bytes), expected 10");
}

TEST_F(CandumpCheck, AbortedModeOfOperationWriteFails) {
  auto lines = session();
  for (auto& line : lines) {
    if (line.tag == "sdo6060:2" && line.frame.starts_with("582#"))
      line.frame = "582#8060600030000906";
  }
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "aborted by the drive");
  EXPECT_CONTAINS(result.output, "0x06090030");
}

TEST_F(CandumpCheck, EmcyFails) {
  auto lines = session();
  lines.push_back(
      {kFirstSyncUs + 99'500, classic(0x082, {0x10, 0x00, 0x01, 0, 0, 0, 0, 0}), "emcy"});
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL emcy");
  EXPECT_CONTAINS(result.output, "EMCY from node 2 at frame");
  EXPECT_CONTAINS(result.output, "(error code 0x0010)");
  EXPECT_CONTAINS(result.output, "EMCY 1");
}

TEST_F(CandumpCheck, MissingPdoInOneCycleFails) {
  auto lines = session();
  drop(lines, "pdo:" + std::to_string(0x183) + ":17");
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL pdo");
  EXPECT_CONTAINS(result.output, "1 of 250 operational cycles");
  EXPECT_CONTAINS(result.output, "cycle 17 (SYNC frame");
  EXPECT_CONTAINS(result.output, "counter 17): 0x183 seen 0 times");
}

TEST_F(CandumpCheck, DuplicatePdoInOneCycleFails) {
  auto lines = session();
  lines.push_back({kFirstSyncUs + 4 * 1000 + 600, fd(0x201, {0x0F, 0x00, 0x00, 0x00}), "extra"});
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "cycle 5 (SYNC frame");
  EXPECT_CONTAINS(result.output, "0x201 seen 2 times");
}

TEST_F(CandumpCheck, CameraAtALowerRateNeedsItsRate) {
  SessionSpec spec;
  spec.camera_every = 3;
  const Result slow = check(session(spec), "--cycles 250 --camera-every 3");
  EXPECT_EQ(slow.status, 0) << slow.output;
  EXPECT_CONTAINS(
      slow.output,
      "0x184 in 84 of 250 cycles, longest run without: 2 (at least one every 3 required)");
  const Result every_cycle = check(session(spec));
  EXPECT_EQ(every_cycle.status, 1) << every_cycle.output;
  EXPECT_CONTAINS(every_cycle.output, "the first gap: cycle 2 (SYNC");
}

TEST_F(CandumpCheck, LostSyncFails) {
  auto lines = session();
  drop(lines, "sync:100");
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL sync");
  EXPECT_CONTAINS(result.output, "249 SYNCs, expected 250");
  EXPECT_CONTAINS(result.output, "SYNC counter 101, expected 100");
  EXPECT_CONTAINS(result.output, "FAIL pdo");  // cycle 99 now holds two of each
}

TEST_F(CandumpCheck, SyncCountIsAssertedWithinTheSlack) {
  const auto lines = session();
  const Result strict = check(lines, "--cycles 251");
  EXPECT_EQ(strict.status, 1) << strict.output;
  EXPECT_CONTAINS(strict.output, "250 SYNCs, expected 251 (the control cycles)");
  const Result slack = check(lines, "--cycles 251 --cycles-slack 1");
  EXPECT_EQ(slack.status, 0) << slack.output;
}

TEST_F(CandumpCheck, HeartbeatGapFails) {
  auto lines = session();
  std::erase_if(lines, [](const Line& line) {
    return line.tag == "hb:3" && line.t_us > 60'000 && line.t_us < 100'000;
  });
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL heartbeat");
  EXPECT_CONTAINS(result.output, "node 3 (0x703):");
  EXPECT_CONTAINS(
      result.output,
      "longest gap over the operational span 50.000 ms (longer than the 30.000 ms allowed)");
}

TEST_F(CandumpCheck, WrongHeartbeatPeriodFails) {
  const Result result = check(session(), "--cycles 250 --heartbeat-ms 25");
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output,
                  "mean interval 10.000 ms, longest gap over the operational span 10.000 ms "
                  "(the producer period is 25.000 ms: mean outside 12.500 ms…37.500 ms)");
  const Result loose = check(session(), "--cycles 250 --heartbeat-ms 25 --heartbeat-tolerance 0.7");
  EXPECT_EQ(loose.status, 0) << loose.output;
}

TEST_F(CandumpCheck, DeviceThatStaysPreOperationalFails) {
  auto lines = session();
  for (auto& line : lines) {
    if (line.tag == "hb:4") line.frame = "704#7F";
  }
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "node 4 (0x704): 27 heartbeats");
  EXPECT_CONTAINS(result.output, "never reported operational (0x05) after the NMT start");
}

TEST_F(CandumpCheck, MissingNmtStartFails) {
  auto lines = session();
  drop(lines, "nmt");
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL nmt-start");
  EXPECT_CONTAINS(result.output,
                  "no NMT start (command 0x01) reached node(s) 1,2,3,4 (no NMT start at all)");
  EXPECT_CONTAINS(result.output, "no operational cycle");
}

// tshark stops at the first line its candump reader cannot parse, e.g. a CAN FD frame of 11 bytes
// (not a CAN FD length): a truncated decode must not pass.
TEST_F(CandumpCheck, LogTsharkCannotReadFails) {
  auto lines = session();
  lines.push_back({kFirstSyncUs + 50'500, "181##5112233445566778899AABB", "bad"});
  const Result result = check(lines);
  EXPECT_EQ(result.status, 1) << result.output;
  EXPECT_CONTAINS(result.output, "FAIL decode");
  EXPECT_CONTAINS(result.output, "tshark exited with 2");
  EXPECT_CONTAINS(result.output, "damaged or corrupt");
  EXPECT_CONTAINS(result.output,
                  "the first line it could not read is probably line 418: (1700000000.071500) "
                  "vcan0 181##5112233445566778899AABB");
}

TEST_F(CandumpCheck, MissingTsharkIsAnError) {
  const Result result = check(session(), "--cycles 250 --tshark /nonexistent/tshark");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_CONTAINS(result.output, "'/nonexistent/tshark' not found or not runnable");
  EXPECT_CONTAINS(result.output, "toolchain/deps.sh test");
}

TEST_F(CandumpCheck, MissingLogIsAnError) {
  const Result result =
      run(std::string("'") + VFORCE_CANDUMP_CHECK_EXE + "' /nonexistent/candump.log");
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_CONTAINS(result.output, "cannot read the log");
}

}  // namespace
