// The scenario → controller set-up: the paper's adaptive task configured from a scenario and an
// image path, its initial weights fitted and passed through the weight blob as the firmware
// receives them. Used by the host simulator and by vforce-fw alike.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/setup/controller_setup.hpp"
#include "vforce/setup/path_extent.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/setup/weight_fit.hpp"

namespace vforce::setup {

inline constexpr std::size_t kImagePathCapacity = 1024;  // points the firmware's path can hold

// The paper's adaptive task set up from a scenario, with its controller's initial weights kept for
// the weight summaries. The simulator ticks it on its rig, vforce-fw on the CANopen devices.
template <typename Scalar, typename Signs = control::CorrectedSigns>
class ScenarioTask {
 public:
  using Task = app::VisionForceTask<Scalar, kPaperNeurons, kImagePathCapacity, Signs>;
  using Weights = typename Task::Controller::Weights;

  // Fits the initial weights (to the nominal or the true model), passes them through the weight
  // blob as the firmware would receive them, and sets the task up. Errors name the scenario key.
  [[nodiscard]] std::string init(const Scenario& scenario,
                                 const std::vector<Eigen::Vector2d>& path_px) {
    if (std::string extent = path_extent_error(scenario, path_px); !extent.empty()) return extent;
    const WeightBlobResult weights = initial_weight_blob(scenario);
    if (!weights.error.empty()) return weights.error;
    const control::WeightBlobStatus blob_status =
        control::load_weight_blob(weights.blob.data(), weights.blob.size(), initial_);
    if (blob_status != control::WeightBlobStatus::kOk) {
      return std::string("initial weights: ") + control::weight_blob_status_name(blob_status);
    }

    path_.clear();
    for (const Eigen::Vector2d& p : path_px) path_.emplace_back(Scalar(p(0)), Scalar(p(1)));

    typename Task::Setup setup;
    setup.config = adaptive_config_from<Scalar>(scenario);
    setup.initial_weights = &initial_;
    setup.path_px = path_.data();
    setup.path_points = path_.size();
    setup.speed_profile = speed_profile_from<Scalar>(scenario);
    setup.force_profile = control::ForceProfile<Scalar>(Scalar(scenario.task.lambda_d_offset_n),
                                                        Scalar(scenario.task.lambda_d_amplitude_n),
                                                        Scalar(scenario.task.lambda_d_omega_rad_s));
    const model::ArmParams& arm = scenario.nominal.arm;
    setup.normal_estimate = control::PlanarNominalNormal<Scalar>(
        Scalar(arm.link1_length_m), Scalar(arm.link2_length_m), Scalar(scenario.nominal.surface.a_1_m),
        Scalar(scenario.nominal.surface.b_rad));
    setup.period_s = Scalar(scenario.task.control_period_s);

    const app::SetupStatus status = task_.init(setup);
    const std::array<Scalar, 4> norms = task_.controller().weight_norms();
    for (std::size_t i = 0; i < 4; ++i) initial_norms_[i] = static_cast<double>(norms[i]);
    switch (status) {
      case app::SetupStatus::kOk: return "";
      case app::SetupStatus::kInvalidConfig:
        return std::string("controller.adaptive.") + task_.controller().config_check().key + ": " +
               task_.controller().config_check().reason;
      case app::SetupStatus::kBadWeights:
        return "controller.adaptive.bounds_*: the initial weights lie outside the projection bounds "
               "(or are not finite)";
      case app::SetupStatus::kBadPath:
        return "task.image_path_r1_range_m: the image path is empty, too long or not monotonic in u";
      case app::SetupStatus::kBadForceProfile:
        return "task.lambda_d_*: the force profile must not ask the tool to pull (offset >= amplitude)";
      case app::SetupStatus::kBadPeriod: return "task.control_period_s: must be > 0";
    }
    return "unknown setup error";
  }

  // ‖W(now) − W(0)‖ / ‖W(0)‖ per network (m, x, f, d); 0/0 reads as 0.
  [[nodiscard]] std::array<double, 4> weight_drift() const {
    const Weights& now = task_.controller().weights();
    const auto sq = [](const auto& m) { return static_cast<double>(m.squaredNorm()); };
    std::array<double, 4> change{}, size{};
    for (std::size_t j = 0; j < now.w_m.size(); ++j) {
      change[0] += sq(now.w_m[j] - initial_.w_m[j]);
      size[0] += sq(initial_.w_m[j]);
    }
    for (std::size_t j = 0; j < now.w_x.size(); ++j) {
      change[1] += sq(now.w_x[j] - initial_.w_x[j]);
      size[1] += sq(initial_.w_x[j]);
    }
    change[2] = sq(now.w_f - initial_.w_f);
    size[2] = sq(initial_.w_f);
    change[3] = sq(now.w_d - initial_.w_d);
    size[3] = sq(initial_.w_d);
    std::array<double, 4> drift{};
    for (std::size_t i = 0; i < 4; ++i) {
      drift[i] = change[i] == 0.0 ? 0.0 : std::sqrt(change[i] / size[i]);
    }
    return drift;
  }
  // ‖W(now)‖ / ‖W(0)‖ per network (m, x, f, d); 0/0 reads as 1.
  [[nodiscard]] std::array<double, 4> weight_norm_ratio() const {
    const std::array<Scalar, 4> now = task_.controller().weight_norms();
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
    for (const std::uint64_t hits : task_.controller().projection_hits()) total += hits;
    return total;
  }
  [[nodiscard]] const Task& task() const { return task_; }
  // The task itself, for a loop that ticks it through the devices (the simulator's rig, the CAN
  // cycle of app::RigCycle in vforce-fw, the no-heap test); the weight summaries above still apply.
  [[nodiscard]] Task& mutable_task() { return task_; }

 private:
  Task task_{};
  Weights initial_{};
  std::array<double, 4> initial_norms_{};
  std::vector<Eigen::Matrix<Scalar, 2, 1>> path_;
};

}  // namespace vforce::setup
