#include "vforce/sim/tick_recorder.hpp"

#include <cmath>

namespace vforce::sim {
namespace {

// The time series' row of a SYNC (its torque, dx and dλ as the record has them).
TimeseriesRow row_of(const SyncRecord& r, std::int64_t run_origin_ns) {
  TimeseriesRow row;
  row.t_s = static_cast<double>(r.t_ns) * 1e-9;
  row.state = r.state;
  row.tau_nm = r.tau_nm;
  row.tool_m = r.tool_m;
  row.psi_m = r.psi_m;
  row.in_contact = r.in_contact;
  row.lambda_n = r.lambda_n;
  row.joints = r.joints;
  row.force = r.force;
  row.feature = r.feature;
  // The exposure on the run's time axis, as t_s (a frame exposed before the run: negative).
  row.exposure_s =
      r.feature.frame_counter == 0 ? 0.0 : static_cast<double>(r.feature.exposure_ns - run_origin_ns) * 1e-9;
  row.new_frame = r.new_frame;
  row.xd_px = r.xd_px;
  row.lambda_d_n = r.lambda_d_n;
  row.dx_px = r.dx_px;
  row.dlambda_n = r.dlambda_n;
  row.sync_counter = r.sync_counter;
  row.sync_periods = r.periods;
  for (std::size_t i = 0; i < 2; ++i) row.drive_statusword[i] = hal::canopen::cia402::encode_statusword(r.drive_states[i]);
  return row;
}

}  // namespace

TickRecorder::TickRecorder(const std::string& scenario_name, std::size_t image_path_points, double score_duration_s,
                           double lap_period_s, std::int64_t period_ns, bool keep_records)
    : summariser_(summary_, score_duration_s, lap_period_s),
      score_until_ns_(static_cast<std::int64_t>(std::llround(score_duration_s * 1e9))),
      period_ns_(period_ns),
      keep_records_(keep_records) {
  summary_.scenario = scenario_name;
  summary_.image_path_points = image_path_points;
}

bool TickRecorder::open(const std::string& timeseries_csv_path) {
  timeseries_csv_path_ = timeseries_csv_path;
  return timeseries_.open(timeseries_csv_path);
}

void TickRecorder::record(SyncRecord r, const SimRig& rig, std::int64_t run_origin_ns) {
  TimeseriesRow row = row_of(r, run_origin_ns);
  const TickTruth truth = tick_truth(row, rig);
  if (r.t_ns <= score_until_ns_) {
    const TickErrors errors = summariser_.add(truth);
    r.dx_px = errors.dx_px;
    r.dlambda_n = errors.dlambda_n;
    summary_.steps = static_cast<std::uint64_t>(r.t_ns / period_ns_);
    summary_.sim_time_s = row.t_s;
  } else {  // served and recorded, not scored (e.g. the master's orderly stop after the run)
    r.dx_px = truth.x_true_px - truth.xd_px;
    r.dlambda_n = truth.lambda_n - truth.lambda_d_n;
  }
  row.dx_px = r.dx_px;
  row.dlambda_n = r.dlambda_n;
  if (!keep_records_) records_.clear();
  records_.push_back(r);
  open_row_ = OpenRow{r.sync_index, row};
}

void TickRecorder::close_open_row(const Eigen::Vector2d& tau_nm) {
  if (!open_row_) return;
  open_row_->row.tau_nm = tau_nm;
  if (!records_.empty() && records_.back().sync_index == open_row_->sync_index) records_.back().tau_nm = tau_nm;
  timeseries_.write(open_row_->row);
  open_row_.reset();
}

std::string TickRecorder::finish(const Eigen::Vector2d& tau_nm, std::uint64_t impacts, std::uint64_t separations) {
  close_open_row(tau_nm);
  summariser_.finish(impacts, separations);
  return timeseries_.close() ? "" : "write failed: " + timeseries_csv_path_;
}

}  // namespace vforce::sim
