#include "vforce/setup/firmware_files.hpp"

#include <fstream>
#include <memory>

#include "vforce/app/configured_task.hpp"
#include "vforce/app/task_config_file.hpp"
#include "vforce/setup/controller_setup.hpp"
#include "vforce/setup/path_extent.hpp"
#include "vforce/setup/scenario_task.hpp"

namespace vforce::setup {
namespace {

// Sets a task up from the files' bytes as vforce-fw does; "" when it takes them.
template <typename Scalar>
std::string check_as_the_firmware(const FirmwareFiles& files) {
  const auto decoded = std::make_unique<app::TaskConfig>();
  const app::TaskFileCheck read = app::decode_task_file(files.task_file.data(), files.task_file.size(), *decoded);
  if (!read.ok()) return std::string("the task file does not decode: ") + app::to_string(read.status);
  const auto task = std::make_unique<app::ConfiguredTask<Scalar>>();
  const app::ConfiguredTaskStatus status = task->init(*decoded, files.weight_blob.data(), files.weight_blob.size());
  if (status.weights != control::WeightBlobStatus::kOk) {
    return std::string("initial weights: ") + control::weight_blob_status_name(status.weights);
  }
  return setup_error_text(status.setup, task->task().controller().config_check());
}

}  // namespace

FirmwareFiles firmware_files_for(const Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px) {
  FirmwareFiles files;
  if (scenario.controller.kind != ControllerKind::kAdaptive) {
    files.error = "controller.kind: the firmware runs the adaptive controller only";
    return files;
  }
  if (path_px.size() > app::kImagePathCapacity) {
    files.error = "task.image_path_spacing_m: the image path has " + std::to_string(path_px.size()) +
                  " points; the firmware holds at most " + std::to_string(app::kImagePathCapacity);
    return files;
  }
  files.error = path_extent_error(scenario, path_px);
  if (!files.error.empty()) return files;
  WeightBlobResult weights = initial_weight_blob(scenario);
  if (!weights.error.empty()) {
    files.error = weights.error;
    return files;
  }
  files.weight_blob = std::move(weights.blob);
  const auto config = std::make_unique<app::TaskConfig>();
  task_config_from(scenario, path_px, *config);
  files.task_file.resize(app::task_file_max_size(*config));
  const std::size_t size = app::encode_task_file(*config, files.task_file.data(), files.task_file.size());
  if (size == 0) {
    files.error = "task.image_path_*: the image path must have 2 to " + std::to_string(app::kImagePathCapacity) + " points";
    return files;
  }
  files.task_file.resize(size);
  files.error = app::with_controller_scalar(config->scalar, [&](auto scalar) {
    return check_as_the_firmware<typename decltype(scalar)::type>(files);
  });
  return files;
}

bool write_binary_file(const std::string& path, const std::vector<std::uint8_t>& bytes, std::string& error) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) {
    error = "cannot open " + path + " for writing";
    return false;
  }
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file) {
    error = "write failed: " + path;
    return false;
  }
  return true;
}

}  // namespace vforce::setup
