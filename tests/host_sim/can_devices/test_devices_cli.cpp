// vforce-sim devices as a user runs it, as far as it goes without a CAN interface in the kernel.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "can_devices_fixture.hpp"

namespace vforce::sim {
namespace {

using namespace testing;  // read_file: can_devices_fixture.hpp

// vforce-sim with args: its exit status, and what it wrote to stderr in err.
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
