// The record of each handled SYNC of a run over CAN: kept (SyncRecord), scored by the same
// TickSummariser as the in-process run, and written to the time series. A SYNC's row has the
// torque the drives applied from it on, so it is written when the next SYNC comes (or at finish()).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "vforce/hal/canopen/cia402.hpp"
#include "vforce/sim/plant.hpp"
#include "vforce/sim/sensors.hpp"
#include "vforce/sim/sim_rig.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/tick_summary.hpp"
#include "vforce/sim/timeseries.hpp"

namespace vforce::sim {

// One handled SYNC.
struct SyncRecord {
  std::uint64_t sync_index = 0;  // 0: the first SYNC handled
  std::int64_t t_ns = 0;         // the run's time of t_k: since the first SYNC with both drives enabled
  int sync_counter = -1;         // the SYNC's counter byte, −1 for a SYNC without one
  std::uint32_t periods = 0;     // plant periods advanced since the previous SYNC (0 for the first)
  PlantState state;              // the true plant at t_k
  Eigen::Vector2d tool_m = Eigen::Vector2d::Zero();
  double psi_m = 0.0;
  bool in_contact = false;
  double lambda_n = 0.0;
  // The torque the drives applied from t_k until the next SYNC; NaN until that is known (the
  // next SYNC, or finish()).
  Eigen::Vector2d tau_nm = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  EncoderReading joints;  // the drives' sample of t_k (the rig's encoders)
  ForceReading force;      // the F/T sensor's sample of t_k, faults applied
  CameraFrame feature;     // the newest frame given to the camera (faults applied; none: counter 0)
  bool new_frame = false; // the camera was given it at this SYNC
  std::array<hal::canopen::cia402::State, 2> drive_states{};  // as latched at t_k
  Eigen::Vector2d xd_px = Eigen::Vector2d::Zero();
  double lambda_d_n = 0.0;
  Eigen::Vector2d dx_px = Eigen::Vector2d::Zero();  // true image position − x_d
  double dlambda_n = 0.0;                           // true λ − λ_d
};

class TickRecorder {
 public:
  // Scores [0, score_duration_s] of the run (ticks after it are recorded, not scored).
  // keep_records: records() keeps every SYNC; false: only the latest.
  TickRecorder(const std::string& scenario_name, std::size_t image_path_points, double score_duration_s,
               double lap_period_s, std::int64_t period_ns, bool keep_records);
  TickRecorder(const TickRecorder&) = delete;
  TickRecorder& operator=(const TickRecorder&) = delete;

  // Opens the time series; false when it cannot be created.
  [[nodiscard]] bool open(const std::string& timeseries_csv_path);
  // Records r (its errors filled in), taken on rig; run_origin_ns: the rig time of the run's
  // t = 0 (the frames' exposures go on the run's axis).
  void record(SyncRecord r, const SimRig& rig, std::int64_t run_origin_ns);
  // The latest SYNC's row gets the torque applied from it on (tau_nm), and is written.
  void close_open_row(const Eigen::Vector2d& tau_nm);
  // Ends the run: the last row (tau_nm), the summary's ratios and contact events, the time series
  // closed. Returns an error (a write failed), or "".
  [[nodiscard]] std::string finish(const Eigen::Vector2d& tau_nm, std::uint64_t impacts, std::uint64_t separations);

  void mark_diverged() { summary_.diverged = true; }
  [[nodiscard]] const RunSummary& summary() const { return summary_; }
  [[nodiscard]] const std::vector<SyncRecord>& records() const { return records_; }

 private:
  struct OpenRow {
    std::uint64_t sync_index;
    TimeseriesRow row;
  };

  RunSummary summary_;
  TickSummariser summariser_;
  std::int64_t score_until_ns_;
  std::int64_t period_ns_;
  bool keep_records_;
  std::vector<SyncRecord> records_;
  std::optional<OpenRow> open_row_;  // the latest tick, its torque not yet known
  TimeseriesWriter timeseries_{TimeseriesRun::kCan};
  std::string timeseries_csv_path_;
};

}  // namespace vforce::sim
