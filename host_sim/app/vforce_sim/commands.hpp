// vforce-sim's sub-commands, each in its own file. Each returns the process's exit status (see
// the usage text in arguments.cpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "arguments.hpp"
#include "vforce/setup/scenario.hpp"

namespace vforce::sim::cli {

// run: the scenario in the host simulator, its time series, summary and figures.
int run_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir);
// sweep: the scenario on random true plants.
int sweep_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir);
// canrun: the scenario over CANopen in one process.
int canrun_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir);
// faults: the reliability table.
int faults_command(const Arguments& args, const setup::Scenario& scenario);
// compare: scenarios under the printed, the improved and no adaptive law.
int compare_command(const Arguments& args);
// ranges: the fixed-point range analysis (the double controller's values against the format).
int ranges_command(const Arguments& args);
// devices: the rig's CANopen devices on a SocketCAN interface.
int devices_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir);

// Loads each scenario (a bundled name or a path), saying on stderr why one did not load (and its
// notes, unless quiet); false then.
[[nodiscard]] bool load_scenarios(const std::vector<std::string>& names, bool quiet,
                                  std::vector<setup::Scenario>& scenarios);
// Writes text to path; false when it could not.
[[nodiscard]] bool write_text(const std::string& path, const std::string& text);
// Writes the summary into out_dir/summary.json and --summary-json's file; false (and says so on
// stderr) when it could not.
[[nodiscard]] bool write_summary(const Arguments& args, const std::filesystem::path& out_dir, const std::string& json);

}  // namespace vforce::sim::cli
