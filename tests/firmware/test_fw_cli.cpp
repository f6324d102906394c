// vforce-fw's command line and its two files: what it refuses, and how, before it touches a bus.
// The files are written by the host's vforce-config; each bad file is one a user could hand it
// (missing, a device, endless, huge, the other file, truncated, corrupted, a bad value with a good
// checksum). On the cross targets the same tests run the cross-built vforce-fw under QEMU user
// mode. (Its runs on a bus are the HIL tests: tests/hil/.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "vforce/app/task_config_file.hpp"
#include "vforce/control/blob_codec.hpp"

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code;
  std::string text;  // stdout and stderr
};

fs::path temp_dir() {
  static const fs::path dir = fs::temp_directory_path() / ("vforce-fw-cli-" + std::to_string(::getpid()));
  return dir;
}

Outcome run(const std::string& command) {
  const fs::path log = temp_dir() / "out.txt";
  const int status = std::system((command + " >" + log.string() + " 2>&1").c_str());
  std::ifstream in(log);
  std::ostringstream text;
  text << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

Outcome run_fw(const std::string& args) { return run(std::string(VFORCE_FW_COMMAND) + " " + args); }

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path write_bytes(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const fs::path path = temp_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// The first value of the task file (controller.alpha) replaced, the CRC made good again.
std::vector<std::uint8_t> with_alpha(std::vector<std::uint8_t> file, double alpha) {
  namespace codec = vforce::control::blob_codec;
  codec::write_u64(file.data() + vforce::app::kTaskFileHeaderSize, std::bit_cast<std::uint64_t>(alpha));
  codec::write_u32(file.data() + file.size() - 4, vforce::control::crc32_ieee(file.data(), file.size() - 4));
  return file;
}

class VforceFw : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::create_directories(temp_dir());
    const Outcome o = run(std::string(VFORCE_CONFIG_EXE) + " --scenario paper-robust --out " + temp_dir().string());
    ASSERT_EQ(o.exit_code, 0) << o.text;
  }
  static void TearDownTestSuite() { fs::remove_all(temp_dir()); }

  static std::string task() { return (temp_dir() / "task.bin").string(); }
  static std::string weights() { return (temp_dir() / "weights.bin").string(); }
  static std::string files() { return " --task " + task() + " --weights " + weights(); }
};

TEST_F(VforceFw, HelpDescribesTheOptionsAndExitsZero) {
  const Outcome o = run_fw("--help");
  EXPECT_EQ(o.exit_code, 0);
  for (const char* option : {"--can", "--task", "--weights", "--mode", "--bitrate", "--heartbeat-ms", "exit status"}) {
    EXPECT_NE(o.text.find(option), std::string::npos) << option;
  }
}

TEST_F(VforceFw, BadArgumentsAreClearErrorsWithExitTwo) {
  const std::pair<std::string, std::string> cases[] = {
      {files(), "--can is required"},
      {"--can vcan0 --weights " + weights(), "--task is required"},
      {"--can vcan0 --task " + task(), "--weights is required"},
      {"--can vcan0" + files() + " --mode fast", "--mode must be lockstep or realtime"},
      {"--can vcan0" + files() + " --stale-cycles 0", "--stale-cycles"},
      {"--can vcan0" + files() + " --frobnicate", "unknown argument '--frobnicate'"},
      {"--can vcan0 --can-socket 3" + files(), "not both"},
      {"--can-socket x" + files(), "--can-socket must be a descriptor number"},
      // Over the bus budget: 1 kHz needs 45 % of CAN FD 1/5 Mbit/s, but 108.95 % at 1/1.
      {"--can vcan0" + files() + " --data-bitrate 1000000", "bus load"},
      {"--can vcan0" + files() + " --heartbeat-ms 100 --heartbeat-timeout-ms 150", "heartbeat_consumer_ms"},
      // The log is kept in memory: bounded (it once reserved 1e9 rows, with or without --log).
      {"--can vcan0" + files() + " --duration-s 1e6 --log " + (temp_dir() / "log.csv").string(),
       "--log: the run has 1000000000 control ticks; the log holds at most 1000000"},
  };
  for (const auto& [args, expected] : cases) {
    const Outcome o = run_fw(args);
    EXPECT_EQ(o.exit_code, 2) << args << "\n" << o.text;
    EXPECT_NE(o.text.find(expected), std::string::npos) << args << "\n" << o.text;
  }
}

TEST_F(VforceFw, BadFilesAreClearErrorsWithExitTwo) {
  const std::vector<std::uint8_t> good_task = read_bytes(task());
  const std::vector<std::uint8_t> good_weights = read_bytes(weights());
  ASSERT_GT(good_task.size(), vforce::app::kTaskFileHeaderSize);
  std::vector<std::uint8_t> flipped = good_task;
  flipped[flipped.size() / 2] ^= 0x10;
  std::vector<std::uint8_t> truncated(good_task.begin(), good_task.end() - 9);
  std::vector<std::uint8_t> longer = good_task;
  longer.push_back(0);
  std::vector<std::uint8_t> weights_flipped = good_weights;
  weights_flipped[100] ^= 0x01;
  const std::string huge = write_bytes("huge.bin", std::vector<std::uint8_t>(1 << 20, 0x55)).string();

  const std::string w = " --weights " + weights();
  const std::pair<std::string, std::string> cases[] = {
      {"--task /nonexistent.bin" + w, "--task: cannot open /nonexistent.bin"},
      {"--task " + temp_dir().string() + w, "not a regular file"},
      {"--task /dev/zero" + w, "not a regular file"},  // endless
      {"--task " + huge + w, "1048576 bytes; at most"},
      {"--task " + weights() + w, "bad magic"},
      {"--task " + write_bytes("truncated.bin", truncated).string() + w, "too short"},
      {"--task " + write_bytes("longer.bin", longer).string() + w, "trailing bytes"},
      {"--task " + write_bytes("flipped.bin", flipped).string() + w, "CRC-32 mismatch"},
      {"--task " + write_bytes("nan.bin", with_alpha(good_task, std::numeric_limits<double>::quiet_NaN())).string() + w,
       "not finite (controller.alpha)"},
      {"--task " + write_bytes("negative.bin", with_alpha(good_task, -0.6)).string() + w,
       "--task: controller.alpha: must be finite and > 0"},
      {"--task " + task() + " --weights " + task(), "--weights:"},
      {"--task " + task() + " --weights " + write_bytes("wflip.bin", weights_flipped).string(),
       "--weights: CRC-32 mismatch"},
  };
  for (const auto& [args, expected] : cases) {
    const Outcome o = run_fw("--can vcan0 " + args);
    EXPECT_EQ(o.exit_code, 2) << args << "\n" << o.text;
    EXPECT_NE(o.text.find(expected), std::string::npos) << args << "\n" << o.text;
  }
}

TEST_F(VforceFw, GoodFilesAreReadAndAnInterfaceThatCannotBeOpenedExitsThree) {
  const Outcome o = run_fw("--can vforce-no-such-if0" + files());
  EXPECT_EQ(o.exit_code, 3) << o.text;
  EXPECT_NE(o.text.find("300 path points, double controller, period 0.001 s, duration 10 s"), std::string::npos)
      << o.text;
  EXPECT_NE(o.text.find("cannot open vforce-no-such-if0"), std::string::npos) << o.text;
  // The longest run the arguments accept, without --log, starts (and stops at the interface).
  const Outcome longest = run_fw("--can vforce-no-such-if0 --duration-s 1e6" + files());
  EXPECT_EQ(longest.exit_code, 3) << longest.text;
  // An inherited descriptor that is no CAN socket (standard input, here /dev/null).
  const Outcome not_can = run_fw("--can-socket 0" + files() + " </dev/null");
  EXPECT_EQ(not_can.exit_code, 3) << not_can.text;
  EXPECT_NE(not_can.text.find("cannot open descriptor 0"), std::string::npos) << not_can.text;
}

}  // namespace
