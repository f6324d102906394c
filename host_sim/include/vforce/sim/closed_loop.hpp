// The host simulator's closed loop, as templates: the lockstep loop over a task, and the tasks it
// runs on the simulator's rig (the hold PD; the scenario's adaptive task, set up by
// vforce/setup/scenario_task.hpp). sim_run.cpp instantiates them for the shipped controller; tests
// instantiate them with one of the law's signs flipped.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "vforce/app/tracking_monitor.hpp"
#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/joint_hold_pd.hpp"
#include "vforce/setup/scenario_task.hpp"
#include "vforce/sim/sim_rig.hpp"
#include "vforce/sim/range_probe.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/tick_summary.hpp"
#include "vforce/sim/timeseries.hpp"

namespace vforce::sim {

// One control tick as logged: what the task saw and decided.
struct TickRecord {
  Eigen::Vector2d tau_nm = Eigen::Vector2d::Zero();
  app::TickStatus status = app::TickStatus::kOk;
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
  HoldPdTask(const setup::HoldPdGains& gains, const Eigen::Vector2d& q_hold_rad)
      : pd_({gains.kp_nm_rad[0], gains.kp_nm_rad[1]}, {gains.kd_nm_s_rad[0], gains.kd_nm_s_rad[1]}, q_hold_rad) {}

  TickRecord tick(SimRig& rig, std::int64_t /*t_ns*/) {
    TickRecord record;
    hal::JointSample<2> joints;
    if (rig.drives().read(joints) != hal::DeviceStatus::kOk) {
      record.status = app::TickStatus::kJointsUnavailable;
      (void)rig.drives().command_torque({0.0, 0.0});
      return record;
    }
    record.tau_nm = pd_.torque_nm({joints.q_rad[0], joints.q_rad[1]}, {joints.dq_rad_s[0], joints.dq_rad_s[1]});
    if (rig.drives().command_torque({record.tau_nm(0), record.tau_nm(1)}) != hal::DeviceStatus::kOk) {
      record.status = app::TickStatus::kCommandRefused;
    }
    return record;
  }

 private:
  control::JointHoldPd<double, 2> pd_;
};

// The scenario's adaptive task ticked on the simulator's rig, its ticks as logged.
template <typename Scalar, typename Signs = control::CorrectedSigns>
class AdaptiveSimTask : public setup::ScenarioTask<Scalar, Signs> {
 public:
  using typename setup::ScenarioTask<Scalar, Signs>::Task;

  TickRecord tick(SimRig& rig, std::int64_t t_ns) {
    return tick_on(rig.drives(), rig.force_sensor(), rig.camera(), t_ns);
  }
  // The same tick on other devices (vforce-record taps the rig's to record what the task read).
  TickRecord tick_on(hal::JointDrives<2>& drives, hal::ForceSensor& force_sensor, hal::FeatureCamera& camera,
                     std::int64_t t_ns) {
    const typename Task::Report r = probe_ != nullptr
                                        ? this->mutable_task().tick(drives, force_sensor, camera, t_ns, *probe_)
                                        : this->mutable_task().tick(drives, force_sensor, camera, t_ns);
    if (r.status == app::TickStatus::kOk) {
      (void)tracking_.update(static_cast<double>(r.x_px(0) - r.xd_px(0)), static_cast<double>(r.x_px(1) - r.xd_px(1)),
                             static_cast<double>(r.lambda_n - r.lambda_d_n));
    }
    TickRecord record;
    record.tau_nm = r.output.tau_nm.template cast<double>();
    record.status = r.status;
    record.xd_px = r.xd_px.template cast<double>();
    record.lambda_d_n = static_cast<double>(r.lambda_d_n);
    record.lambda_meas_n = static_cast<double>(r.lambda_n);
    record.dforce_ns = static_cast<double>(r.output.diagnostics.dforce_ns);
    record.rotation_angle_rad = static_cast<double>(r.output.diagnostics.rotation_angle_rad());
    record.s = r.output.diagnostics.s.template cast<double>();
    return record;
  }
  // Lets a range probe watch every step (nullptr: none).
  void watch(RangeProbe* probe) { probe_ = probe; }
  // What the rig's supervisor would have made of the ticks so far (the in-process run never stops).
  [[nodiscard]] const app::TrackingMonitor& tracking() const { return tracking_; }

  [[nodiscard]] std::string init(const setup::Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px) {
    std::string error = setup::ScenarioTask<Scalar, Signs>::init(scenario, path_px);
    tracking_ = app::TrackingMonitor(this->supervision().tracking());
    return error;
  }

 private:
  app::TrackingMonitor tracking_;
  RangeProbe* probe_ = nullptr;
};

// The lockstep loop: at every tick t_k = k·T the task reads the rig's devices and commands a
// torque, which acts from t_k while the rig integrates to t_{k+1}.
template <class Task>
RunResult run_loop(const setup::Scenario& scenario, SimRig& rig, Task& task, const RunOptions& options,
                   RunResult result) {
  RunSummary& summary = result.summary;
  const setup::TaskParams& plan = scenario.task;
  TimeseriesWriter timeseries(TimeseriesRun::kInProcess);
  if (!options.timeseries_csv_path.empty() && !timeseries.open(options.timeseries_csv_path)) {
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

    TimeseriesRow row;
    row.t_s = t_s;
    fill_from_plant(row, rig.plant());
    row.tau_nm = r.tau_nm;
    row.joints = rig.last_joints();
    row.force = rig.last_force();
    row.feature = rig.last_feature();
    row.exposure_s = static_cast<double>(row.feature.exposure_ns) * 1e-9;
    row.xd_px = r.xd_px;
    row.lambda_d_n = r.lambda_d_n;
    row.lambda_meas_n = r.lambda_meas_n;
    row.dforce_ns = r.dforce_ns;
    row.rotation_angle_rad = r.rotation_angle_rad;
    row.s = r.s;
    row.tick_status = r.status;
    const TickErrors errors = summariser.add(tick_truth(row, rig));
    row.dx_px = errors.dx_px;
    row.dlambda_n = errors.dlambda_n;
    timeseries.write(row);
    summary.steps = k;
    summary.sim_time_s = t_s;
    if (k == steps) break;
    rig.advance();
  }

  summariser.finish(rig.plant().impacts(), rig.plant().separations());
  if (!timeseries.close()) result.error = "write failed: " + options.timeseries_csv_path;
  return result;
}

// The rig of the scenario and the desired image path its camera sees (written to the options'
// image path file). Null, with result.error set, when either fails.
inline std::unique_ptr<SimRig> prepare_rig(const setup::Scenario& scenario, const RunOptions& options, RunResult& result,
                                           std::vector<Eigen::Vector2d>& path_px) {
  result.summary.scenario = scenario.name;
  std::unique_ptr<SimRig> rig = SimRig::create(scenario, result.error);
  if (!rig) return nullptr;
  path_px = model::image_path_px(rig->camera_model(), scenario.truth.surface, scenario.task.image_path_r1_range_m,
                          scenario.task.image_path_spacing_m);
  result.summary.image_path_points = path_px.size();
  result.error = write_image_path(path_px, options.image_path_csv_path);
  return result.error.empty() ? std::move(rig) : nullptr;
}

// Runs the scenario's adaptive task.
template <typename Scalar, typename Signs = control::CorrectedSigns>
RunResult run_adaptive(const setup::Scenario& scenario, const RunOptions& options) {
  RunResult result;
  std::vector<Eigen::Vector2d> path_px;
  std::unique_ptr<SimRig> rig = prepare_rig(scenario, options, result, path_px);
  if (!rig) return result;
  AdaptiveSimTask<Scalar, Signs> task;
  task.watch(options.range_probe);
  result.error = task.init(scenario, path_px);
  if (!result.error.empty()) return result;
  const std::uint32_t saturated_before = fixed::saturation_events();
  result = run_loop(scenario, *rig, task, options, result);
  result.summary.saturation_events = fixed::saturation_events() - saturated_before;
  result.summary.weight_drift = task.weight_drift();
  result.summary.weight_norm_ratio = task.weight_norm_ratio();
  const auto norms = task.task().controller().weight_norms();
  for (std::size_t i = 0; i < 4; ++i) result.summary.weight_norm_final[i] = static_cast<double>(norms[i]);
  result.summary.projection_hits = task.projection_hits();
  result.summary.image_error_count_peak = task.tracking().peak_image_count();
  result.summary.force_error_count_peak = task.tracking().peak_force_count();
  return result;
}

}  // namespace vforce::sim
