#include "vforce/sim/sim_run.hpp"

#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "vforce/setup/csv_writer.hpp"
#include "vforce/sim/closed_loop.hpp"
#include "vforce/sim/json_text.hpp"
#include "vforce/sim/timeseries.hpp"

namespace vforce::sim {

std::string timeseries_header() { return timeseries_header(TimeseriesRun::kInProcess); }

double lap_period_s(const setup::TaskParams& task) {
  return setup::has_laps(task) ? task.xd_lap_period_s : 0.0;
}

std::string write_image_path(const std::vector<Eigen::Vector2d>& path_px, const std::string& path_csv) {
  if (path_csv.empty()) return "";
  setup::CsvWriter csv;
  if (!csv.open(path_csv, "u_px,v_px")) return "cannot write " + path_csv;
  for (const Eigen::Vector2d& p : path_px) csv.row({p(0), p(1)});
  return csv.close() ? "" : "write failed: " + path_csv;
}

RunResult run_scenario(const setup::Scenario& scenario, const RunOptions& options) {
  if (scenario.controller.kind == setup::ControllerKind::kAdaptive) {
    return app::with_controller_scalar(scenario.controller.scalar, [&](auto scalar) {
      return run_adaptive<typename decltype(scalar)::type>(scenario, options);
    });
  }
  RunResult result;
  std::vector<Eigen::Vector2d> path_px;
  std::unique_ptr<SimRig> rig = prepare_rig(scenario, options, result, path_px);
  if (!rig) return result;
  HoldPdTask task(scenario.controller.hold_pd, rig->start_q_rad());
  return run_loop(scenario, *rig, task, options, result);
}

namespace {

struct Field {
  std::string key;
  double value;
  bool is_bool;
};

std::vector<Field> fields_of(const RunSummary& s, double wall_s) {
  const auto u = [](std::uint64_t v) { return static_cast<double>(v); };
  return {{"steps", u(s.steps), false},
          {"sim_time_s", s.sim_time_s, false},
          {"wall_s", wall_s, false},
          {"sim_speed_x", wall_s > 0.0 ? s.sim_time_s / wall_s : 0.0, false},
          {"diverged", s.diverged ? 1.0 : 0.0, true},
          {"dx_max_last5_px", s.dx_max_last5_px, false},
          {"dx_rms_px", s.dx_rms_px, false},
          {"dx_lead_mean_last5_px", s.dx_lead_mean_last5_px, false},
          {"dlambda_max_last5_n", s.dlambda_max_last5_n, false},
          {"dlambda_rms_last5_n", s.dlambda_rms_last5_n, false},
          {"lambda_min_after_0_5s_n", s.lambda_min_after_0_5s_n, false},
          {"weight_drift_m", s.weight_drift[0], false},
          {"weight_drift_x", s.weight_drift[1], false},
          {"weight_drift_f", s.weight_drift[2], false},
          {"weight_drift_d", s.weight_drift[3], false},
          {"weight_norm_m", s.weight_norm_final[0], false},
          {"weight_norm_x", s.weight_norm_final[1], false},
          {"weight_norm_f", s.weight_norm_final[2], false},
          {"weight_norm_d", s.weight_norm_final[3], false},
          {"projection_hits", u(s.projection_hits), false},
          {"saturation_events", u(s.saturation_events), false},
          {"faulted_ticks", u(s.faulted_ticks), false},
          {"contact_fraction", s.contact_fraction, false},
          {"max_abs_psi_in_contact_m", s.max_abs_psi_in_contact_m, false},
          {"lambda_min_n", s.lambda_min_n, false},
          {"lambda_max_n", s.lambda_max_n, false},
          {"impacts", u(s.impacts), false},
          {"separations", u(s.separations), false},
          {"tool_drift_max_m", s.tool_drift_max_m, false},
          {"frames_delivered", u(s.frames_delivered), false},
          {"force_saturated_ticks", u(s.force_saturated_ticks), false},
          {"image_path_points", u(s.image_path_points), false},
          {"image_err_count_peak", u(s.image_error_count_peak), false},
          {"force_err_count_peak", u(s.force_error_count_peak), false}};
}


std::string value_text(const Field& f) {
  return f.is_bool ? (f.value != 0.0 ? "true" : "false") : json_number(f.value);
}

}  // namespace

namespace {

struct ListField {
  std::string key;
  const std::vector<double>* values;
};

std::vector<ListField> lists_of(const RunSummary& s) {
  return {{"lap_dx_max_px", &s.lap_dx_max_px},
          {"lap_dx_rms_px", &s.lap_dx_rms_px},
          {"lap_dlambda_max_n", &s.lap_dlambda_max_n},
          {"lap_dlambda_rms_n", &s.lap_dlambda_rms_n}};
}

std::string list_text(const ListField& f) { return json_number_list(*f.values); }

}  // namespace

// How the run ended, as JSON values (null: no stop, no fault).
std::vector<std::pair<std::string, std::string>> ending_of(const RunSummary& s) {
  return {{"stop_reason", s.stop_reason ? json_string(*s.stop_reason) : "null"},
          {"stop_time_s", s.stop_reason ? json_number(s.stop_time_s) : "null"},
          {"fault_time_s", s.fault_time_s ? json_number(*s.fault_time_s) : "null"}};
}

std::string summary_json(const RunSummary& summary, double wall_s) {
  std::string json = "{\n  \"scenario\": " + json_string(summary.scenario);
  for (const Field& f : fields_of(summary, wall_s)) json += ",\n  \"" + f.key + "\": " + value_text(f);
  for (const auto& [key, value] : ending_of(summary)) json += ",\n  \"" + key + "\": " + value;
  for (const ListField& f : lists_of(summary)) json += ",\n  \"" + f.key + "\": " + list_text(f);
  return json + "\n}\n";
}

std::string summary_text(const RunSummary& summary, double wall_s) {
  std::string text = "scenario                  " + summary.scenario + "\n";
  const auto line = [&text](const std::string& key, const std::string& value) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%-26s", key.c_str());
    text += buffer + value + "\n";
  };
  for (const Field& f : fields_of(summary, wall_s)) line(f.key, value_text(f));
  for (const auto& [key, value] : ending_of(summary)) line(key, value);
  for (const ListField& f : lists_of(summary)) {
    if (!f.values->empty()) line(f.key, list_text(f));
  }
  return text;
}

}  // namespace vforce::sim
