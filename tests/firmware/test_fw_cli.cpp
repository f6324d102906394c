// vforce-fw's command line: what it refuses, and how, before it touches a bus. (Its runs on a bus
// are the HIL tests: tests/hil/test_hil_vcan.cpp.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code;
  std::string text;  // stdout and stderr
};

Outcome run_fw(const std::string& args) {
  const fs::path log = fs::temp_directory_path() / ("vforce-fw-cli-" + std::to_string(::getpid()) + ".txt");
  const int status = std::system((std::string(VFORCE_FW_EXE) + " " + args + " >" + log.string() + " 2>&1").c_str());
  std::ifstream in(log);
  std::ostringstream text;
  text << in.rdbuf();
  fs::remove(log);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

const std::string kPath = std::string(" --path ") + VFORCE_TEST_PATH_CSV;

TEST(VforceFw, HelpDescribesTheOptionsAndExitsZero) {
  const Outcome o = run_fw("--help");
  EXPECT_EQ(o.exit_code, 0);
  for (const char* option : {"--can", "--config", "--path", "--mode", "--bitrate", "--heartbeat-ms", "exit status"}) {
    EXPECT_NE(o.text.find(option), std::string::npos) << option;
  }
}

TEST(VforceFw, BadArgumentsAreClearErrorsWithExitTwo) {
  const std::pair<std::string, std::string> cases[] = {
      {"--config paper-robust" + kPath, "--can is required"},
      {"--can vcan0" + kPath, "--config is required"},
      {"--can vcan0 --config paper-robust", "--path is required"},
      {"--can vcan0 --config paper-robust" + kPath + " --mode fast", "--mode must be lockstep or realtime"},
      {"--can vcan0 --config paper-robust" + kPath + " --stale-cycles 0", "--stale-cycles"},
      {"--can vcan0 --config paper-robust" + kPath + " --frobnicate", "unknown argument '--frobnicate'"},
      {"--can vcan0 --config no-such-scenario" + kPath, "no-such-scenario"},
      {"--can vcan0 --config paper-robust --path /nonexistent.csv", "cannot read /nonexistent.csv"},
      // Over the bus budget: 1 kHz needs 45 % of CAN FD 1/5 Mbit/s, but 108.95 % at 1/1.
      {"--can vcan0 --config paper-robust" + kPath + " --data-bitrate 1000000", "bus load"},
      {"--can vcan0 --config paper-robust" + kPath + " --heartbeat-ms 100 --heartbeat-timeout-ms 150",
       "heartbeat_consumer_ms"},
  };
  for (const auto& [args, expected] : cases) {
    const Outcome o = run_fw(args);
    EXPECT_EQ(o.exit_code, 2) << args << "\n" << o.text;
    EXPECT_NE(o.text.find(expected), std::string::npos) << args << "\n" << o.text;
  }
}

TEST(VforceFw, AnInterfaceThatCannotBeOpenedExitsThree) {
  const Outcome o = run_fw("--can vforce-no-such-if0 --config paper-robust" + kPath);
  EXPECT_EQ(o.exit_code, 3) << o.text;
  EXPECT_NE(o.text.find("cannot open vforce-no-such-if0"), std::string::npos) << o.text;
}

}  // namespace
