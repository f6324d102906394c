// vforce-sim's command line: the sub-command and its options, parsed and cross-checked.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/sim/can_devices.hpp"

namespace vforce::sim::cli {

// canrun's exit status when a fault stopped the run (vforce-fw's too).
inline constexpr int kExitFaultStop = 5;

struct Arguments {
  bool sweep = false;
  bool compare = false;
  std::vector<std::string> scenarios;  // every --scenario, in order (compare runs them all)
  bool devices = false;
  bool canrun = false;
  bool fault_table = false;
  bool ranges = false;  // the fixed-point range analysis
  double frame_loss = 0.0;
  std::uint64_t loss_seed = 1;
  std::uint32_t garbage_every = 0;
  bool realtime = false;
  double master_dies_at_s = -1.0;
  double master_bus_off_at_s = -1.0;
  std::string can_interface;
  vforce::sim::CanDevicesMode mode = vforce::sim::CanDevicesMode::kLockstep;
  double duration_s = 0.0;  // 0: the scenario's
  double idle_timeout_s = 5.0;
  std::vector<vforce::sim::DeviceFault> faults;
  unsigned drive_process = 0;  // devices: 1 or 2, the drive that runs in a child process; 0 none
  bool has_devices_option = false;
  std::string scenario = "paper";
  std::string out_dir;
  std::string summary_json_path;
  bool figures = true;
  bool freeze_weights = false;
  std::optional<app::ControllerScalar> scalar;  // --scalar: instead of the scenario's
  std::uint32_t draws = 0;
  std::uint64_t seed = 0;
  bool has_seed = false;
  bool quiet = false;
};

// Parses argv into args. Returns 0 to go on, -1 when --help was printed, 2 on a usage error (the
// message is printed, naming the argument).
[[nodiscard]] int parse_arguments(int argc, char** argv, Arguments& args);

// Prints "vforce-sim: message" and where the usage is; returns the usage exit status, 2.
int usage_error(const std::string& message);

}  // namespace vforce::sim::cli
