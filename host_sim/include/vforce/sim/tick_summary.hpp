// How a run is judged, one control tick at a time: the accumulation behind RunSummary (sim_run.hpp).
// One implementation for the in-process loop (closed_loop.hpp's run_loop) and the CAN devices
// (can_devices.hpp), so that a run over the bus and a run in-process are scored the same way.
// Errors are judged on the truth: the tool's true image position and the true contact force.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "vforce/sim/sim_rig.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/timeseries.hpp"

namespace vforce::sim {

// No arm of the rig's size gets this fast unless the simulation diverged.
inline constexpr double kDivergedJointSpeedRadS = 1e3;

// The plant state left the sane envelope (non-finite, or a joint faster than the bound above):
// the run is over.
[[nodiscard]] inline bool plant_diverged(const Eigen::Vector2d& q_rad, const Eigen::Vector2d& dq_rad_s) {
  return !q_rad.allFinite() || !dq_rad_s.allFinite() || dq_rad_s.cwiseAbs().maxCoeff() > kDivergedJointSpeedRadS;
}

// What one tick at t_k is judged on.
struct TickTruth {
  double t_s = 0.0;
  Eigen::Vector2d tool_m = Eigen::Vector2d::Zero();     // the plant's true tool position
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();    // where the tool started (for the drift)
  Eigen::Vector2d x_true_px = Eigen::Vector2d::Zero();  // the true camera's projection of tool_m
  Eigen::Vector2d xd_px = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double lambda_n = 0.0;  // the plant's contact force
  double lambda_d_n = std::numeric_limits<double>::quiet_NaN();
  bool in_contact = false;
  double psi_m = 0.0;
  bool force_saturated = false;        // the force reading the controller got was flagged
  std::uint64_t frames_delivered = 0;  // the newest frame's counter
  bool faulted = false;                // the task commanded zero torque for a fault
};

// What the tick logged as row on rig is judged on (faulted: a tick_status other than ok, which
// only the in-process run has: over CAN the task runs in the master).
[[nodiscard]] inline TickTruth tick_truth(const TimeseriesRow& row, const SimRig& rig) {
  TickTruth truth;
  truth.t_s = row.t_s;
  truth.tool_m = row.tool_m;
  truth.start_m = rig.start_point_m();
  truth.x_true_px = rig.camera_model().project(row.tool_m);
  truth.xd_px = row.xd_px;
  truth.lambda_n = row.lambda_n;
  truth.lambda_d_n = row.lambda_d_n;
  truth.in_contact = row.in_contact;
  truth.psi_m = row.psi_m;
  truth.force_saturated = row.force.saturated;
  truth.frames_delivered = row.feature.frame_counter;
  truth.faulted = row.tick_status != app::TickStatus::kOk;
  return truth;
}

// The errors of a tick, for the time series. NaN where there is no desired value (a task that
// has none, e.g. the joint PD).
struct TickErrors {
  Eigen::Vector2d dx_px = Eigen::Vector2d::Zero();
  double dlambda_n = 0.0;
};

class TickSummariser {
 public:
  // Resets the extrema of summary; the "last 5 s" window starts at duration_s − 5. With
  // lap_period_s > 0, also the per-lap figures of every whole lap within duration_s.
  TickSummariser(RunSummary& summary, double duration_s, double lap_period_s = 0.0)
      : summary_(summary), last5_from_s_(duration_s - 5.0), lap_period_s_(lap_period_s) {
    summary_.lambda_min_n = std::numeric_limits<double>::infinity();
    summary_.lambda_max_n = -std::numeric_limits<double>::infinity();
    summary_.lambda_min_after_0_5s_n = std::numeric_limits<double>::infinity();
    // A lap ending within a nanosecond of the duration counts as whole.
    const auto laps = lap_period_s > 0.0
                          ? static_cast<std::size_t>(std::floor(duration_s / lap_period_s + 1e-9))
                          : 0;
    laps_.assign(laps, LapSums{});
  }
  TickSummariser(const TickSummariser&) = delete;
  TickSummariser& operator=(const TickSummariser&) = delete;

  // Accumulates one tick (steps and sim_time_s are the caller's).
  TickErrors add(const TickTruth& tick) {
    RunSummary& s = summary_;
    ++ticks_;
    if (tick.faulted) ++s.faulted_ticks;
    TickErrors errors;
    errors.dx_px = tick.x_true_px - tick.xd_px;
    errors.dlambda_n = tick.lambda_n - tick.lambda_d_n;
    if (std::isfinite(errors.dx_px.norm())) {
      dx_sq_sum_ += errors.dx_px.squaredNorm();
      if (tick.t_s >= last5_from_s_) s.dx_max_last5_px = std::max(s.dx_max_last5_px, errors.dx_px.norm());
      // x_d's direction from its last step; a step under a micro-pixel (a turn of the laps, or
      // no motion) has none.
      const Eigen::Vector2d xd_step_px = tick.xd_px - previous_xd_px_;
      if (tick.t_s >= last5_from_s_ && xd_step_px.allFinite() && xd_step_px.norm() > 1e-6) {
        dx_lead_sum_px_ += errors.dx_px.dot(xd_step_px.normalized());
        ++dx_lead_ticks_;
      }
    }
    previous_xd_px_ = tick.xd_px;
    if (std::isfinite(errors.dlambda_n) && tick.t_s >= last5_from_s_) {
      s.dlambda_max_last5_n = std::max(s.dlambda_max_last5_n, std::abs(errors.dlambda_n));
      dlambda_sq_sum_last5_ += errors.dlambda_n * errors.dlambda_n;
      ++ticks_last5_;
    }
    if (tick.in_contact) {
      ++contact_ticks_;
      s.max_abs_psi_in_contact_m = std::max(s.max_abs_psi_in_contact_m, std::abs(tick.psi_m));
    }
    s.lambda_min_n = std::min(s.lambda_min_n, tick.lambda_n);
    s.lambda_max_n = std::max(s.lambda_max_n, tick.lambda_n);
    if (tick.t_s >= 0.5) s.lambda_min_after_0_5s_n = std::min(s.lambda_min_after_0_5s_n, tick.lambda_n);
    s.tool_drift_max_m = std::max(s.tool_drift_max_m, (tick.tool_m - tick.start_m).norm());
    if (tick.force_saturated) ++s.force_saturated_ticks;
    s.frames_delivered = tick.frames_delivered;
    add_to_lap(tick.t_s, errors);
    return errors;
  }

  // The ratios over the ticks added (a run without any counts as one tick: the RMS are 0) and the
  // plant's contact events.
  void finish(std::uint64_t impacts, std::uint64_t separations) {
    RunSummary& s = summary_;
    const double ticks = static_cast<double>(ticks_ > 0 ? ticks_ : 1);
    s.contact_fraction = static_cast<double>(contact_ticks_) / ticks;
    s.dx_rms_px = std::sqrt(dx_sq_sum_ / ticks);
    s.dx_lead_mean_last5_px =
        dx_lead_ticks_ > 0 ? dx_lead_sum_px_ / static_cast<double>(dx_lead_ticks_) : 0.0;
    s.dlambda_rms_last5_n = ticks_last5_ > 0 ? std::sqrt(dlambda_sq_sum_last5_ / static_cast<double>(ticks_last5_)) : 0.0;
    s.impacts = impacts;
    s.separations = separations;
    s.lap_dx_max_px.clear();
    s.lap_dx_rms_px.clear();
    s.lap_dlambda_max_n.clear();
    s.lap_dlambda_rms_n.clear();
    for (const LapSums& lap : laps_) {
      const double ticks_in_lap = static_cast<double>(lap.ticks > 0 ? lap.ticks : 1);
      s.lap_dx_max_px.push_back(lap.dx_max_px);
      s.lap_dx_rms_px.push_back(std::sqrt(lap.dx_sq_sum / ticks_in_lap));
      s.lap_dlambda_max_n.push_back(lap.dlambda_max_n);
      s.lap_dlambda_rms_n.push_back(std::sqrt(lap.dlambda_sq_sum / ticks_in_lap));
    }
  }

  [[nodiscard]] std::uint64_t ticks() const { return ticks_; }

 private:
  struct LapSums {
    double dx_max_px = 0.0;
    double dx_sq_sum = 0.0;
    double dlambda_max_n = 0.0;
    double dlambda_sq_sum = 0.0;
    std::uint64_t ticks = 0;
  };

  void add_to_lap(double t_s, const TickErrors& errors) {
    if (laps_.empty() || t_s < 0.5) return;  // the press builds up in the first half second
    const auto lap = static_cast<std::size_t>(std::floor(t_s / lap_period_s_));
    if (lap >= laps_.size()) return;
    // A non-finite error (no x_d) counts as an unbounded one: it must not vanish from the lap.
    const double dx_px = std::isfinite(errors.dx_px.norm())
                             ? errors.dx_px.norm()
                             : std::numeric_limits<double>::infinity();
    const double dlambda_n = std::isfinite(errors.dlambda_n)
                                 ? std::abs(errors.dlambda_n)
                                 : std::numeric_limits<double>::infinity();
    LapSums& sums = laps_[lap];
    sums.dx_max_px = std::max(sums.dx_max_px, dx_px);
    sums.dx_sq_sum += dx_px * dx_px;
    sums.dlambda_max_n = std::max(sums.dlambda_max_n, dlambda_n);
    sums.dlambda_sq_sum += dlambda_n * dlambda_n;
    ++sums.ticks;
  }

  RunSummary& summary_;
  double last5_from_s_;
  double lap_period_s_;
  std::vector<LapSums> laps_;
  double dx_sq_sum_ = 0.0;
  Eigen::Vector2d previous_xd_px_ =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double dx_lead_sum_px_ = 0.0;
  std::uint64_t dx_lead_ticks_ = 0;
  double dlambda_sq_sum_last5_ = 0.0;
  std::uint64_t ticks_ = 0;
  std::uint64_t ticks_last5_ = 0;
  std::uint64_t contact_ticks_ = 0;
};

}  // namespace vforce::sim
