// The files vforce-fw is configured by, made from a scenario: the task file (app::TaskConfig:
// the controller's configuration, the desired image path, the profiles, the period) and the
// weight blob (the initial weights fitted to the nominal model). Checked by setting a task up from
// the encoded bytes exactly as vforce-fw will, so a file that is written is one the firmware takes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "vforce/setup/scenario.hpp"

namespace vforce::setup {

struct FirmwareFiles {
  std::vector<std::uint8_t> task_file;    // format: app/task_config_file.hpp
  std::vector<std::uint8_t> weight_blob;  // format: control/weight_blob.hpp
  std::string error;                      // empty on success; else names the scenario key
};

// The scenario's files for the image path its camera sees (path_px, in path order).
[[nodiscard]] FirmwareFiles firmware_files_for(const Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px);

// Writes bytes to path (created or truncated). False with error set when it cannot.
[[nodiscard]] bool write_binary_file(const std::string& path, const std::vector<std::uint8_t>& bytes, std::string& error);

}  // namespace vforce::setup
