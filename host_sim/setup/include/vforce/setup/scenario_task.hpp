// The scenario → controller set-up: the paper's adaptive task configured from a scenario and an
// image path, through the task configuration and the weight blob the firmware receives
// (app::ConfiguredTask, as vforce-fw sets itself up from its files).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "vforce/app/configured_task.hpp"
#include "vforce/app/task_config.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/setup/controller_setup.hpp"
#include "vforce/setup/path_extent.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/setup/weight_fit.hpp"

namespace vforce::setup {

inline constexpr std::size_t kImagePathCapacity = app::kImagePathCapacity;

// What a task's refusal means in the scenario's keys ("" for kOk). outside: for
// kOutsideFixedPoint, the task file's key of the value beyond the format (nullptr: a weight).
[[nodiscard]] inline std::string setup_error_text(app::SetupStatus status, const control::ConfigCheck& check,
                                                  const char* outside = nullptr) {
  switch (status) {
    case app::SetupStatus::kOk: return "";
    case app::SetupStatus::kInvalidConfig:
      return std::string("controller.adaptive.") + check.key + ": " + check.reason;
    case app::SetupStatus::kBadWeights:
      return "controller.adaptive.bounds_*: the initial weights lie outside the projection bounds "
             "(or are not finite)";
    case app::SetupStatus::kBadPath:
      return "task.image_path_r1_range_m: the image path is empty, too long or not monotonic in u";
    case app::SetupStatus::kBadForceProfile:
      return "task.lambda_d_*: the force profile must not ask the tool to pull (offset >= amplitude)";
    case app::SetupStatus::kBadPeriod: return "task.control_period_s: must be > 0";
    case app::SetupStatus::kBadSampleLimits:
      return "sensors.force_sensor.range_n, plant.nominal.camera.image_size_px or "
             "supervision.max_joint_speed_rad_s: must be finite and > 0";
    case app::SetupStatus::kBadSupervision: return "supervision: a limit must be finite and > 0";
    case app::SetupStatus::kOutsideFixedPoint:
      return std::string("controller.scalar fixed: ") + (outside != nullptr ? outside : "an initial weight") +
             " is beyond the fixed-point range (|x| < 8.4e6)";
  }
  return "unknown setup error";
}

// The paper's adaptive task set up from a scenario, with its controller's initial weights kept for
// the weight summaries. The simulator ticks it on its rig, the CAN run on the CANopen devices.
template <typename Scalar, typename Signs = control::CorrectedSigns>
class ScenarioTask {
 public:
  using Task = typename app::ConfiguredTask<Scalar, Signs>::Task;
  using Weights = typename Task::Controller::Weights;

  // Fits the initial weights (to the nominal or the true model) and sets the task up from the
  // task configuration and the weight blob, as vforce-fw does from its files. Errors name the
  // scenario key.
  [[nodiscard]] std::string init(const Scenario& scenario,
                                 const std::vector<Eigen::Vector2d>& path_px) {
    if (std::string extent = path_extent_error(scenario, path_px); !extent.empty()) return extent;
    const WeightBlobResult weights = initial_weight_blob(scenario);
    if (!weights.error.empty()) return weights.error;
    const auto config = std::make_unique<app::TaskConfig>();
    task_config_from(scenario, path_px, *config);
    const app::ConfiguredTaskStatus status = configured_.init(*config, weights.blob.data(), weights.blob.size());
    if (status.weights != control::WeightBlobStatus::kOk) {
      return std::string("initial weights: ") + control::weight_blob_status_name(status.weights);
    }
    const std::array<Scalar, 4> norms = task().controller().weight_norms();
    for (std::size_t i = 0; i < 4; ++i) initial_norms_[i] = static_cast<double>(norms[i]);
    return setup_error_text(status.setup, task().controller().config_check(), configured_.outside_fixed_point());
  }

  // ‖W(now) − W(0)‖ / ‖W(0)‖ per network (m, x, f, d); 0/0 reads as 0.
  [[nodiscard]] std::array<double, 4> weight_drift() const {
    const Weights& now = task().controller().weights();
    const Weights& initial = configured_.initial_weights();
    // Fixed point squares in double: a weight's square need not fit the format (and would count
    // as a saturation).
    const auto sq = [](const auto& m) {
      if constexpr (control::kFixedPoint<Scalar>) {
        return m.eval().template cast<double>().squaredNorm();
      } else {
        return static_cast<double>(m.squaredNorm());
      }
    };
    std::array<double, 4> change{}, size{};
    for (std::size_t j = 0; j < now.w_m.size(); ++j) {
      change[0] += sq(now.w_m[j] - initial.w_m[j]);
      size[0] += sq(initial.w_m[j]);
    }
    for (std::size_t j = 0; j < now.w_x.size(); ++j) {
      change[1] += sq(now.w_x[j] - initial.w_x[j]);
      size[1] += sq(initial.w_x[j]);
    }
    change[2] = sq(now.w_f - initial.w_f);
    size[2] = sq(initial.w_f);
    change[3] = sq(now.w_d - initial.w_d);
    size[3] = sq(initial.w_d);
    std::array<double, 4> drift{};
    for (std::size_t i = 0; i < 4; ++i) {
      drift[i] = change[i] == 0.0 ? 0.0 : std::sqrt(change[i] / size[i]);
    }
    return drift;
  }
  // ‖W(now)‖ / ‖W(0)‖ per network (m, x, f, d); 0/0 reads as 1.
  [[nodiscard]] std::array<double, 4> weight_norm_ratio() const {
    const std::array<Scalar, 4> now = task().controller().weight_norms();
    std::array<double, 4> ratio{};
    for (std::size_t i = 0; i < 4; ++i) {
      const double before = initial_norms_[i];
      ratio[i] = before == 0.0 ? (now[i] == Scalar(0) ? 1.0 : std::numeric_limits<double>::infinity())
                               : static_cast<double>(now[i]) / before;
    }
    return ratio;
  }
  [[nodiscard]] std::uint64_t projection_hits() const {
    std::uint64_t total = 0;
    for (const std::uint64_t hits : task().controller().projection_hits()) total += hits;
    return total;
  }
  [[nodiscard]] const Task& task() const { return configured_.task(); }
  // The task itself, for a loop that ticks it through the devices (the simulator's rig, the CAN
  // cycle of app::RigCycle in vforce-fw, the no-heap test); the weight summaries above still apply.
  [[nodiscard]] Task& mutable_task() { return configured_.task(); }
  [[nodiscard]] const app::SupervisorConfig& supervision() const { return configured_.supervision(); }

 private:
  app::ConfiguredTask<Scalar, Signs> configured_;
  std::array<double, 4> initial_norms_{};
};

}  // namespace vforce::setup
