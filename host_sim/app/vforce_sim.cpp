// vforce-sim: runs a scenario in the host simulator, writes its time series and prints a summary;
// or (sweep) on random plants; or (devices) runs the simulator as the rig's CANopen devices on a
// SocketCAN interface; or (canrun) over CANopen in one process; or (compare) runs scenarios under
// the printed, the improved and no adaptive law, side by side; or (ranges) the fixed-point range
// analysis. One file per sub-command here.
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "vforce/setup/scenario.hpp"
#include "vforce/sim/timeseries.hpp"
#include "vforce_sim/commands.hpp"

int main(int argc, char** argv) {
  namespace cli = vforce::sim::cli;
  cli::Arguments args;
  if (const int parsed = cli::parse_arguments(argc, argv, args); parsed != 0) return parsed == -1 ? 0 : parsed;
  if (args.compare) return cli::compare_command(args);
  if (args.ranges) return cli::ranges_command(args);

  const std::string path = vforce::setup::scenario_file_path(args.scenario, VFORCE_SCENARIO_DIR);
  const vforce::setup::ScenarioLoad load =
      vforce::setup::load_scenario_file(path, VFORCE_SCENARIO_DIR);
  if (!load.scenario) {
    std::fprintf(stderr, "vforce-sim: %s: %s\n", path.c_str(), load.error.c_str());
    return 2;
  }
  if (!args.quiet) {
    for (const std::string& note : load.notes)
      std::fprintf(stderr, "vforce-sim: note: %s\n", note.c_str());
  }
  // Refused before anything is written: run, canrun and devices write a row per control period.
  const double duration_s =
      args.devices && args.duration_s > 0.0 ? args.duration_s : load.scenario->task.duration_s;
  if (const std::string rows =
          vforce::sim::timeseries_rows_error(duration_s, load.scenario->task.control_period_s);
      !args.sweep && !rows.empty()) {
    std::fprintf(stderr, "vforce-sim: %s: %s\n", path.c_str(), rows.c_str());
    return 2;
  }
  vforce::setup::Scenario scenario =
      args.freeze_weights ? vforce::setup::with_frozen_weights(*load.scenario) : *load.scenario;
  if (args.scalar) {
    scenario.controller.scalar = *args.scalar;
    scenario.name += std::string("-") + vforce::app::controller_scalar_name(*args.scalar);
  }

  if (args.fault_table) return cli::faults_command(args, scenario);
  const char* suffix = args.sweep ? "-sweep" : (args.devices ? "-devices" : (args.canrun ? "-can" : ""));
  const std::filesystem::path out_dir = args.out_dir.empty() ? std::filesystem::path("results") / (scenario.name + suffix)
                                                             : std::filesystem::path(args.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return cli::usage_error("cannot create " + out_dir.string() + ": " + ec.message());
  if (args.devices) return cli::devices_command(args, scenario, out_dir);
  if (args.canrun) return cli::canrun_command(args, scenario, out_dir);
  return args.sweep ? cli::sweep_command(args, scenario, out_dir) : cli::run_command(args, scenario, out_dir);
}
