// The host simulator's closed loop: at every control tick t_k = k·T it samples the sensors,
// runs the controller, and holds the torque while the plant advances to t_{k+1} in substeps.
// Timing model: the torque computed from the samples at t_k acts from t_k (no computation delay).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vforce/setup/scenario.hpp"

namespace vforce::sim {

class RangeProbe;

struct RunOptions {
  std::string timeseries_csv_path;  // empty: no time series
  std::string image_path_csv_path;  // empty: no image path
  RangeProbe* range_probe = nullptr;  // the double controller's steps, watched (range_probe.hpp)
};

struct RunSummary {
  std::string scenario;
  std::uint64_t steps = 0;
  double sim_time_s = 0.0;
  bool diverged = false;           // the state became non-finite or left the sane envelope
  // Tracking, judged on the truth (the tool's true image position, the true contact force).
  double dx_max_last5_px = 0.0;    // max ‖x − x_d‖ over the last 5 s
  double dx_rms_px = 0.0;          // RMS ‖x − x_d‖ over the run
  // Mean over the last 5 s of (x − x_d)·t̂, t̂ the direction x_d moves in: > 0 the tool leads x_d
  // along the path, < 0 it lags (ticks where x_d stands still are left out).
  double dx_lead_mean_last5_px = 0.0;
  double dlambda_max_last5_n = 0.0;  // max |λ − λ_d| over the last 5 s
  double dlambda_rms_last5_n = 0.0;
  double lambda_min_after_0_5s_n = 0.0;
  std::array<double, 4> weight_drift{};  // ‖W(T) − W(0)‖/‖W(0)‖ of Ŵ_m, Ŵ_x, Ŵ_f, Ŵ_d
  std::array<double, 4> weight_norm_ratio{};  // ‖W(T)‖/‖W(0)‖, same order (leakage shrinks it)
  std::array<double, 4> weight_norm_final{};  // ‖W(T)‖ (Ŵ_f starts at 0 with nominal weights)
  std::uint64_t projection_hits = 0;     // (network, tick) pairs in which the projection held a weight
  std::uint64_t saturation_events = 0;   // fixed point: results held at the format's bound, all ticks
  std::uint64_t faulted_ticks = 0;       // ticks the task commanded zero torque for a fault
  double contact_fraction = 0.0;   // of control ticks with the tool on the surface
  double max_abs_psi_in_contact_m = 0.0;
  double lambda_min_n = 0.0;
  double lambda_max_n = 0.0;
  std::uint64_t impacts = 0;
  std::uint64_t separations = 0;
  double tool_drift_max_m = 0.0;   // largest distance of the tool from its start point
  std::uint64_t frames_delivered = 0;
  std::uint64_t force_saturated_ticks = 0;
  std::uint64_t image_path_points = 0;
  // The peak counts of ticks with the measured |x − x_d| and |λ − λ_d| beyond the supervision's
  // limits (up per tick beyond, down per tick within: app/tracking_monitor.hpp; scenario key
  // supervision): the rig's supervisor stops at error_limit_periods.
  std::uint64_t image_error_count_peak = 0;
  std::uint64_t force_error_count_peak = 0;
  // How the run ended: the stop's reason (none: it ran to its end), its time and, when a fault was
  // injected, the time of the first one (run time, s). The in-process run never stops.
  std::optional<std::string> stop_reason;
  double stop_time_s = 0.0;
  std::optional<double> fault_time_s;
  // Per lap of a repeating task (task.xd_lap_*; empty without laps): lap i covers
  // [i·T_lap, (i+1)·T_lap), lap 1 from t = 0.5 s; only whole laps within the duration.
  std::vector<double> lap_dx_max_px;
  std::vector<double> lap_dx_rms_px;
  std::vector<double> lap_dlambda_max_n;
  std::vector<double> lap_dlambda_rms_n;
};

// The lap period of a repeating task [s]; 0 when the task has no laps.
[[nodiscard]] double lap_period_s(const setup::TaskParams& task);

struct RunResult {
  RunSummary summary;
  std::string error;  // empty on success; otherwise why the run could not start or write
};

// Runs one scenario to its duration (or until divergence). Errors: the start point is out of
// reach of the true arm; the controller cannot be set up (the message names the key); an output
// file cannot be written.
[[nodiscard]] RunResult run_scenario(const setup::Scenario& scenario, const RunOptions& options);

// The in-process run's time-series header line (the columns: timeseries.hpp).
[[nodiscard]] std::string timeseries_header();
// Writes the image path as u_px,v_px rows; empty path_csv: nothing. Returns an error or "".
[[nodiscard]] std::string write_image_path(const std::vector<Eigen::Vector2d>& path_px,
                                           const std::string& path_csv);

// The summary as a JSON object (wall_s is the caller's measurement; the loop has no clock).
[[nodiscard]] std::string summary_json(const RunSummary& summary, double wall_s);
// The summary as aligned "key value" lines for a terminal.
[[nodiscard]] std::string summary_text(const RunSummary& summary, double wall_s);

}  // namespace vforce::sim
