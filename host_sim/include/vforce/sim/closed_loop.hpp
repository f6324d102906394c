// The host simulator's closed loop, as templates: the lockstep loop over a task, and the paper's
// adaptive task set up from a scenario. sim_run.cpp instantiates them for the shipped controller;
// tests instantiate them with one of the law's signs flipped.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/joint_hold_pd.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/sim/controller_setup.hpp"
#include "vforce/sim/csv_writer.hpp"
#include "vforce/sim/path_extent.hpp"
#include "vforce/sim/sim_rig.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/tick_summary.hpp"
#include "vforce/sim/weight_fit.hpp"

namespace vforce::sim {

inline constexpr std::size_t kImagePathCapacity = 1024;  // points the firmware's path can hold

// One control tick as logged: what the task saw and decided.
struct TickRecord {
  Eigen::Vector2d tau_nm = Eigen::Vector2d::Zero();
  int status = 0;  // app::TickStatus, 0 = ok
  Eigen::Vector2d xd_px = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double lambda_d_n = std::numeric_limits<double>::quiet_NaN();
  double lambda_meas_n = std::numeric_limits<double>::quiet_NaN();
  double dforce_ns = 0.0;
  double rotation_angle_rad = 0.0;
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
};

// The interim joint PD that holds the start pose, as a task.
class HoldPdTask {
 public:
  HoldPdTask(const HoldPdGains& gains, const Eigen::Vector2d& q_hold_rad)
      : pd_({gains.kp_nm_rad[0], gains.kp_nm_rad[1]}, {gains.kd_nm_s_rad[0], gains.kd_nm_s_rad[1]}, q_hold_rad) {}

  TickRecord tick(SimRig& rig, std::int64_t /*t_ns*/) {
    TickRecord record;
    hal::JointSample<2> joints;
    if (rig.drives().read(joints) != hal::DeviceStatus::kOk) {
      record.status = static_cast<int>(app::TickStatus::kJointsUnavailable);
      (void)rig.drives().command_torque({0.0, 0.0});
      return record;
    }
    record.tau_nm = pd_.torque_nm({joints.q_rad[0], joints.q_rad[1]}, {joints.dq_rad_s[0], joints.dq_rad_s[1]});
    if (rig.drives().command_torque({record.tau_nm(0), record.tau_nm(1)}) != hal::DeviceStatus::kOk) {
      record.status = static_cast<int>(app::TickStatus::kCommandRefused);
    }
    return record;
  }

 private:
  control::JointHoldPd<double, 2> pd_;
};

// The adaptive task in the host simulator, with its controller's weights kept for the summary.
template <typename Scalar, typename Signs = control::CorrectedSigns>
class AdaptiveSimTask {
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
    const ArmParams& arm = scenario.nominal.arm;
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

  TickRecord tick(SimRig& rig, std::int64_t t_ns) {
    return tick_on(rig.drives(), rig.force_sensor(), rig.camera(), t_ns);
  }
  // The same tick on other devices (vforce-record taps the rig's to record what the task read).
  TickRecord tick_on(hal::JointDrives<2>& drives, hal::ForceSensor& force_sensor, hal::FeatureCamera& camera,
                     std::int64_t t_ns) {
    const typename Task::Report r = task_.tick(drives, force_sensor, camera, t_ns);
    TickRecord record;
    record.tau_nm = r.output.tau_nm.template cast<double>();
    record.status = static_cast<int>(r.status);
    record.xd_px = r.xd_px.template cast<double>();
    record.lambda_d_n = static_cast<double>(r.lambda_d_n);
    record.lambda_meas_n = static_cast<double>(r.lambda_n);
    record.dforce_ns = static_cast<double>(r.output.diagnostics.dforce_ns);
    record.rotation_angle_rad = static_cast<double>(r.output.diagnostics.rotation_angle_rad());
    record.s = r.output.diagnostics.s.template cast<double>();
    return record;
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
  // The task itself, for a loop that ticks it through other devices (the CAN cycle of
  // app::RigCycle in vforce-fw and the no-heap test); the weight summaries above still apply.
  [[nodiscard]] Task& mutable_task() { return task_; }

 private:

  Task task_{};
  Weights initial_{};
  std::array<double, 4> initial_norms_{};
  std::vector<Eigen::Matrix<Scalar, 2, 1>> path_;
};

// The lockstep loop: at every tick t_k = k·T the task reads the rig's devices and commands a
// torque, which acts from t_k while the rig integrates to t_{k+1}.
template <class Task>
RunResult run_loop(const Scenario& scenario, SimRig& rig, Task& task, const RunOptions& options,
                   RunResult result) {
  RunSummary& summary = result.summary;
  const TaskParams& plan = scenario.task;
  CsvWriter csv;
  if (!options.timeseries_csv_path.empty() && !csv.open(options.timeseries_csv_path, timeseries_header())) {
    result.error = "cannot write " + options.timeseries_csv_path;
    return result;
  }
  const auto steps = static_cast<std::uint64_t>(std::llround(plan.duration_s / plan.control_period_s));
  TickSummariser summariser(summary, plan.duration_s, lap_period_s(plan));

  for (std::uint64_t k = 0; k <= steps; ++k) {
    const std::int64_t t_ns = rig.now_ns();
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    const PlantState& state = rig.plant().state();
    if (plant_diverged(state.q_rad, state.dq_rad_s)) {
      summary.diverged = true;
      break;
    }
    const TickRecord r = task.tick(rig, t_ns);

    const Plant& plant = rig.plant();
    const Eigen::Vector2d tool_m = plant.tool_position_m();
    const double lambda_n = plant.lambda_n();
    const JointSample& joints = rig.last_joints();
    const ForceSample& force = rig.last_force();
    const FeatureSample& feature = rig.last_feature();
    TickTruth truth;
    truth.t_s = t_s;
    truth.tool_m = tool_m;
    truth.start_m = rig.start_point_m();
    truth.x_true_px = rig.camera_model().project(tool_m);
    truth.xd_px = r.xd_px;
    truth.lambda_n = lambda_n;
    truth.lambda_d_n = r.lambda_d_n;
    truth.in_contact = plant.in_contact();
    truth.psi_m = plant.psi();
    truth.force_saturated = force.saturated;
    truth.frames_delivered = feature.frame_counter;
    truth.faulted = r.status != 0;
    const TickErrors errors = summariser.add(truth);
    const Eigen::Vector2d& dx_px = errors.dx_px;

    csv.row({t_s, state.q_rad(0), state.q_rad(1), state.dq_rad_s(0), state.dq_rad_s(1), r.tau_nm(0),
             r.tau_nm(1), tool_m(0), tool_m(1), plant.psi(), plant.in_contact() ? 1.0 : 0.0, lambda_n,
             joints.q_rad(0), joints.q_rad(1), joints.dq_rad_s(0), joints.dq_rad_s(1), force.force_sensor_n(0),
             force.force_sensor_n(1), force.saturated ? 1.0 : 0.0, feature.x_px(0), feature.x_px(1),
             static_cast<double>(feature.frame_counter), static_cast<double>(feature.exposure_ns) * 1e-9,
             feature.visible ? 1.0 : 0.0, r.xd_px(0), r.xd_px(1), dx_px(0), dx_px(1), r.lambda_d_n,
             r.lambda_meas_n, r.dforce_ns, r.rotation_angle_rad, r.s(0), r.s(1), static_cast<double>(r.status)});
    summary.steps = k;
    summary.sim_time_s = t_s;
    if (k == steps) break;
    rig.advance();
  }

  summariser.finish(rig.plant().impacts(), rig.plant().separations());
  if (!csv.close()) result.error = "write failed: " + options.timeseries_csv_path;
  return result;
}

// The rig of the scenario and the desired image path its camera sees (written to the options'
// image path file). Null, with result.error set, when either fails.
inline std::unique_ptr<SimRig> prepare_rig(const Scenario& scenario, const RunOptions& options, RunResult& result,
                                           std::vector<Eigen::Vector2d>& path_px) {
  result.summary.scenario = scenario.name;
  std::unique_ptr<SimRig> rig = SimRig::create(scenario, result.error);
  if (!rig) return nullptr;
  path_px = image_path_px(rig->camera_model(), scenario.truth.surface, scenario.task.image_path_r1_range_m,
                          scenario.task.image_path_spacing_m);
  result.summary.image_path_points = path_px.size();
  result.error = write_image_path(path_px, options.image_path_csv_path);
  return result.error.empty() ? std::move(rig) : nullptr;
}

// Runs the scenario's adaptive task.
template <typename Scalar, typename Signs = control::CorrectedSigns>
RunResult run_adaptive(const Scenario& scenario, const RunOptions& options) {
  RunResult result;
  std::vector<Eigen::Vector2d> path_px;
  std::unique_ptr<SimRig> rig = prepare_rig(scenario, options, result, path_px);
  if (!rig) return result;
  AdaptiveSimTask<Scalar, Signs> task;
  result.error = task.init(scenario, path_px);
  if (!result.error.empty()) return result;
  result = run_loop(scenario, *rig, task, options, result);
  result.summary.weight_drift = task.weight_drift();
  result.summary.weight_norm_ratio = task.weight_norm_ratio();
  const auto norms = task.task().controller().weight_norms();
  for (std::size_t i = 0; i < 4; ++i) result.summary.weight_norm_final[i] = static_cast<double>(norms[i]);
  result.summary.projection_hits = task.projection_hits();
  return result;
}

}  // namespace vforce::sim
