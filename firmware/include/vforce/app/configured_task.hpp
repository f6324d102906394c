// The paper's task set up from what the firmware is given: a TaskConfig (values as configured,
// rounded here to Scalar) and the initial weights as a weight blob. It owns what the task points
// at (the path in Scalar, the initial weights), so one object is the whole set-up. vforce-fw
// builds it from its two files; the host simulator from a scenario through the same bytes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "vforce/app/paper_task.hpp"
#include "vforce/app/task_config.hpp"
#include "vforce/control/adaptive_config_fields.hpp"
#include "vforce/control/weight_blob.hpp"

namespace vforce::app {

// Why a set-up failed: the weight blob did not load, or (blob fine) the task refused.
struct ConfiguredTaskStatus {
  control::WeightBlobStatus weights = control::WeightBlobStatus::kOk;
  SetupStatus setup = SetupStatus::kOk;
  [[nodiscard]] bool ok() const { return weights == control::WeightBlobStatus::kOk && setup == SetupStatus::kOk; }
};

template <typename Scalar, typename Signs = control::CorrectedSigns>
class ConfiguredTask {
 public:
  using Task = PaperTask<Scalar, Signs>;
  using Weights = typename Task::Controller::Weights;
  using Vec2 = typename Task::Vec2;

  // Errors: the blob's status (weight_blob.hpp), else the task's (SetupStatus; for kInvalidConfig
  // task().controller().config_check() names the field). On error the task refuses to tick.
  [[nodiscard]] ConfiguredTaskStatus init(const TaskConfig& config, const std::uint8_t* weight_blob,
                                          std::size_t weight_blob_size) {
    ConfiguredTaskStatus status;
    // In fixed point a value beyond the format would be held at its bound: counted, and refused.
    const std::uint32_t saturated_before = saturation_events();
    status.weights = control::load_weight_blob(weight_blob, weight_blob_size, initial_);
    if (status.weights != control::WeightBlobStatus::kOk) {
      status.setup = SetupStatus::kBadWeights;
      return status;
    }
    // A path longer than the capacity is passed as none, which the task refuses (kBadPath).
    const std::size_t points = config.path_points <= path_.size() ? config.path_points : 0;
    for (std::size_t i = 0; i < points; ++i) {
      path_[i] = Vec2(Scalar(config.path_px[i](0)), Scalar(config.path_px[i](1)));
    }
    typename Task::Setup setup;
    setup.config = control::config_cast<Scalar>(config.controller);
    setup.initial_weights = &initial_;
    setup.path_px = path_.data();
    setup.path_points = points;
    set_task_params(config.task, setup);
    status.setup = task_.init(setup);
    if (status.setup == SetupStatus::kOk && saturation_events() != saturated_before) {
      status.setup = SetupStatus::kOutsideFixedPoint;
    }
    outside_ = status.setup == SetupStatus::kOutsideFixedPoint ? first_field_outside(config) : nullptr;
    if (status.setup == SetupStatus::kOk && check(config.supervision) != nullptr) status.setup = SetupStatus::kBadSupervision;
    supervision_ = config.supervision;
    return status;
  }

  [[nodiscard]] static std::uint32_t saturation_events() {
    if constexpr (control::kFixedPoint<Scalar>) return fixed::saturation_events();
    return 0;
  }

  // For kOutsideFixedPoint: the task file's key of the first value beyond the format
  // ("controller" fields as controller.<key>, else task.<key>), or nullptr when it is an initial
  // weight.
  [[nodiscard]] const char* outside_fixed_point() const { return outside_; }

  [[nodiscard]] Task& task() { return task_; }
  [[nodiscard]] const Task& task() const { return task_; }
  [[nodiscard]] const Weights& initial_weights() const { return initial_; }
  // What the rig's cycle (rig_cycle.hpp) is to stop on.
  [[nodiscard]] const SupervisorConfig& supervision() const { return supervision_; }

 private:
  [[nodiscard]] static const char* first_field_outside(const TaskConfig& config) {
    if constexpr (control::kFixedPoint<Scalar>) {
      const char* found = nullptr;
      const auto limit = static_cast<double>(std::numeric_limits<Scalar>::max());
      visit_task_config_fields(config, config, [&](const char*, const char* key, const auto& value, const auto&) {
        using Value = std::remove_cvref_t<decltype(value)>;
        bool outside = false;
        if constexpr (std::is_floating_point_v<Value>) {
          outside = !(value > -limit && value < limit);
        } else if constexpr (std::is_base_of_v<Eigen::MatrixBase<Value>, Value>) {
          outside = !(value.cwiseAbs().maxCoeff() < limit);
        }
        if (outside && found == nullptr) found = key;
      });
      return found;
    } else {
      static_cast<void>(config);
      return nullptr;
    }
  }

  Task task_{};
  const char* outside_ = nullptr;
  Weights initial_{};
  SupervisorConfig supervision_{};
  std::array<Vec2, kImagePathCapacity> path_{};
};

}  // namespace vforce::app
