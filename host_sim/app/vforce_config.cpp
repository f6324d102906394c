// vforce-config: writes the files vforce-fw is configured by for a scenario: the task file and
// the weight blob, both checked by setting a task up from them as the firmware does.
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include "vforce/app/task_config_file.hpp"
#include "vforce/setup/firmware_files.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/closed_loop.hpp"

namespace {

constexpr const char* kUsage = R"(usage: vforce-config --scenario S --out DIR

Writes the configuration of vforce-fw for the scenario S into the folder DIR (created if missing):
  task.bin     the task file (format VFTC version 1, CRC-32; firmware/include/vforce/app/
               task_config_file.hpp): the controller's gains and limits, its scalar type, the
               desired image path as the scenario's camera sees the surface (task.image_path_*),
               u_d(t) along it, λ_d(t), the nominal surface normal's parameters, the control period
               and the run's duration
  weights.bin  the initial weights fitted to the model controller.initial_weights names (format
               VFWT version 1, CRC-32; firmware/include/vforce/control/weight_blob.hpp)
Both are read back and a task is set up from them as vforce-fw does before they count as written.
On the board: vforce-fw --can can0 --task task.bin --weights weights.bin.

options:
  --scenario S   a bundled scenario name (e.g. paper-robust) or a path to a .yaml file
  --out DIR      the folder to write into
  --help         this text

exit status: 0 on success; 2 on a bad argument, a bad scenario, a task the firmware would refuse,
or a failed write.
)";

int usage_error(const std::string& message) {
  std::fprintf(stderr, "vforce-config: %s\n(see vforce-config --help)\n", message.c_str());
  return 2;
}

int error(const std::string& message) {
  std::fprintf(stderr, "vforce-config: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  namespace setup = vforce::setup;
  std::string scenario_name;
  std::string out_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return !out.empty();
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--scenario") {
      if (!value(scenario_name)) return usage_error("--scenario needs a name or a path");
    } else if (arg == "--out") {
      if (!value(out_dir)) return usage_error("--out needs a folder");
    } else {
      return usage_error("unknown argument '" + std::string(arg) + "'");
    }
  }
  if (scenario_name.empty()) return usage_error("--scenario is required");
  if (out_dir.empty()) return usage_error("--out is required");

  const std::string path = setup::scenario_file_path(scenario_name, VFORCE_SCENARIO_DIR);
  const setup::ScenarioLoad load = setup::load_scenario_file(path, VFORCE_SCENARIO_DIR);
  if (!load.scenario) return error(path + ": " + load.error);
  for (const std::string& note : load.notes)
    std::fprintf(stderr, "vforce-config: note: %s\n", note.c_str());
  const setup::Scenario& scenario = *load.scenario;

  // The desired image path as the scenario's camera sees the surface (as the simulator forms it).
  vforce::sim::RunResult prepared;
  std::vector<Eigen::Vector2d> path_px;
  if (!vforce::sim::prepare_rig(scenario, vforce::sim::RunOptions{}, prepared, path_px)) {
    return error(path + ": " + prepared.error);
  }
  const setup::FirmwareFiles files = setup::firmware_files_for(scenario, path_px);
  if (!files.error.empty()) return error(path + ": " + files.error);

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return error("cannot create " + out_dir + ": " + ec.message());
  const std::string task_path = (fs::path(out_dir) / "task.bin").string();
  const std::string weights_path = (fs::path(out_dir) / "weights.bin").string();
  std::string write_error;
  if (!setup::write_binary_file(task_path, files.task_file, write_error) ||
      !setup::write_binary_file(weights_path, files.weight_blob, write_error)) {
    return error(write_error);
  }
  std::printf("vforce-config: scenario %s: wrote %s (%zu bytes, %zu path points, %s controller) and %s (%zu bytes)\n",
              scenario.name.c_str(), task_path.c_str(), files.task_file.size(), path_px.size(),
              vforce::app::controller_scalar_name(scenario.controller.scalar), weights_path.c_str(),
              files.weight_blob.size());
  return 0;
}
