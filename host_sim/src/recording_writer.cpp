#include "vforce/sim/recording_writer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <type_traits>
#include <vector>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/replay/replay_run.hpp"
#include "vforce/sim/closed_loop.hpp"

namespace vforce::sim {
namespace {

using replay::RecordedTick;

// The rig's devices, with every answer the task gets copied into the tick being recorded.
class TapJointDrives final : public hal::JointDrives<2> {
 public:
  TapJointDrives(hal::JointDrives<2>& inner, RecordedTick& tick) : inner_(inner), tick_(tick) {}
  [[nodiscard]] hal::DeviceStatus read(hal::JointSample<2>& out) override {
    tick_.joints_status = inner_.read(out);
    if (tick_.joints_status == hal::DeviceStatus::kOk) tick_.joints = out;
    return tick_.joints_status;
  }
  [[nodiscard]] hal::DeviceStatus command_torque(const std::array<double, 2>& tau_nm) override {
    return inner_.command_torque(tau_nm);
  }
  void quick_stop() override { inner_.quick_stop(); }

 private:
  hal::JointDrives<2>& inner_;
  RecordedTick& tick_;
};

class TapForceSensor final : public hal::ForceSensor {
 public:
  TapForceSensor(hal::ForceSensor& inner, RecordedTick& tick) : inner_(inner), tick_(tick) {}
  [[nodiscard]] hal::DeviceStatus read(hal::ForceSample& out) override {
    tick_.force_status = inner_.read(out);
    if (tick_.force_status == hal::DeviceStatus::kOk) tick_.force = out;
    return tick_.force_status;
  }

 private:
  hal::ForceSensor& inner_;
  RecordedTick& tick_;
};

class TapFeatureCamera final : public hal::FeatureCamera {
 public:
  TapFeatureCamera(hal::FeatureCamera& inner, RecordedTick& tick) : inner_(inner), tick_(tick) {}
  [[nodiscard]] hal::DeviceStatus read(hal::FeatureSample& out) override {
    tick_.camera_status = inner_.read(out);
    if (tick_.camera_status == hal::DeviceStatus::kOk) tick_.feature = out;
    return tick_.camera_status;
  }

 private:
  hal::FeatureCamera& inner_;
  RecordedTick& tick_;
};

// The adaptive task, ticked through the taps: run_loop's task.
class RecordingTask {
 public:
  RecordingTask(AdaptiveSimTask<double>& task, std::vector<RecordedTick>& ticks) : task_(task), ticks_(ticks) {}
  TickRecord tick(SimRig& rig, std::int64_t t_ns) {
    RecordedTick tick;
    tick.t_ns = t_ns;
    TapJointDrives drives(rig.drives(), tick);
    TapForceSensor force_sensor(rig.force_sensor(), tick);
    TapFeatureCamera camera(rig.camera(), tick);
    const TickRecord record = task_.tick_on(drives, force_sensor, camera, t_ns);
    tick.host_tau_double_nm = {record.tau_nm(0), record.tau_nm(1)};
    tick.host_status_double = static_cast<std::uint8_t>(record.status);
    ticks_.push_back(tick);
    return record;
  }

 private:
  AdaptiveSimTask<double>& task_;
  std::vector<RecordedTick>& ticks_;
};

// C++ spellings that round-trip exactly.
std::string literal(double value) {
  if (std::isnan(value)) return "std::numeric_limits<double>::quiet_NaN()";
  if (std::isinf(value)) return value > 0 ? "std::numeric_limits<double>::infinity()" : "-std::numeric_limits<double>::infinity()";
  char text[48];
  std::snprintf(text, sizeof text, "%a", value);
  return text;
}
std::string literal(float value) {
  if (!std::isfinite(value)) return "static_cast<float>(" + literal(static_cast<double>(value)) + ")";
  return literal(static_cast<double>(value)) + "f";
}
std::string literal(std::int64_t value) {
  // INT64_MIN has no literal of its own: −2^63 is the negation of a literal too big for int64.
  if (value == std::numeric_limits<std::int64_t>::min()) return "std::numeric_limits<std::int64_t>::min()";
  return std::to_string(value) + "LL";
}
std::string status_literal(hal::DeviceStatus status) {
  return "static_cast<DeviceStatus>(" + std::to_string(static_cast<int>(status)) + ")";
}
template <typename T, std::size_t N>
std::string list(const std::array<T, N>& values) {
  std::string text = "{";
  for (std::size_t i = 0; i < N; ++i) text += (i ? ", " : "") + literal(values[i]);
  return text + "}";
}

std::string tick_literal(const RecordedTick& t) {
  std::ostringstream out;
  out << "{" << t.t_ns << ", " << status_literal(t.joints_status) << ", " << status_literal(t.force_status) << ", "
      << status_literal(t.camera_status) << ",\n   {" << t.joints.t_ns << ", " << list(t.joints.q_rad) << ", "
      << list(t.joints.dq_rad_s) << "}, {" << t.force.t_ns << ", " << list(t.force.force_n) << ", "
      << (t.force.saturated ? "true" : "false") << "}, {" << t.feature.exposure_ns << ", " << t.feature.frame_counter
      << "u, " << list(t.feature.x_px) << ", " << (t.feature.visible ? "true" : "false") << "},\n   "
      << list(t.host_tau_double_nm) << ", " << list(t.host_tau_float_nm) << ", " << list(t.host_tau_fixed_raw) << ", "
      << static_cast<int>(t.host_status_double) << ", " << static_cast<int>(t.host_status_float) << ", "
      << static_cast<int>(t.host_status_fixed) << "}";
  return out.str();
}

// r.config.<key> = …; for every field of the configuration.
std::string config_assignments(const control::AdaptiveConfig<double, 2, 2>& config) {
  std::ostringstream out;
  visit_config_fields(config, config, [&out](const char* key, const auto& value, const auto&) {
    using Field = std::remove_cv_t<std::remove_reference_t<decltype(value)>>;
    const std::string lhs = std::string("    r.config.") + key;
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<Field>, Field>) {
      for (Eigen::Index i = 0; i < value.size(); ++i) out << lhs << "(" << i << ") = " << literal(value(i)) << ";\n";
    } else if constexpr (std::is_enum_v<Field>) {
      out << lhs << " = static_cast<decltype(r.config." << key << ")>(" << static_cast<int>(value) << ");\n";
    } else if constexpr (std::is_floating_point_v<Field>) {
      out << lhs << " = " << literal(value) << ";\n";
    } else if constexpr (std::is_integral_v<Field>) {
      out << lhs << " = " << value << ";\n";
    } else {  // the grid: std::array of counts
      out << lhs << " = {";
      for (std::size_t i = 0; i < value.size(); ++i) out << (i ? ", " : "") << value[i] << "u";
      out << "};\n";
    }
  });
  return out.str();
}

template <typename Scalar>
using HostReplay = replay::ReplayRun<Scalar, setup::kPaperNeurons, setup::kImagePathCapacity>;

}  // namespace

RecordingResult write_recording_source(const setup::Scenario& scenario, const std::string& out_path) {
  RecordingResult result;
  if (scenario.controller.kind != setup::ControllerKind::kAdaptive) {
    result.error = "controller.kind: only the adaptive controller can be recorded";
    return result;
  }
  // The closed loop, in double, with every tick's HAL answers recorded.
  RunResult run;
  std::vector<Eigen::Vector2d> path;
  std::unique_ptr<SimRig> rig = prepare_rig(scenario, RunOptions{}, run, path);
  if (!rig) {
    result.error = run.error;
    return result;
  }
  auto task = std::make_unique<AdaptiveSimTask<double>>();
  result.error = task->init(scenario, path);
  if (!result.error.empty()) return result;
  std::vector<RecordedTick> ticks;
  RecordingTask recording_task(*task, ticks);
  run = run_loop(scenario, *rig, recording_task, RunOptions{}, run);
  if (!run.error.empty()) {
    result.error = run.error;
    return result;
  }
  result.summary = run.summary;

  // The recording in memory, as the generated source will define it.
  const setup::WeightBlobResult blob = setup::initial_weight_blob(scenario);
  if (!blob.error.empty()) {
    result.error = blob.error;
    return result;
  }
  std::vector<std::array<double, 2>> path_px;
  for (const Eigen::Vector2d& p : path) path_px.push_back({p(0), p(1)});
  replay::Recording recording;
  recording.scenario = scenario.name.c_str();
  recording.config = setup::adaptive_config_from<double>(scenario);
  recording.params = setup::task_params_from(scenario);
  recording.weight_blob = blob.blob.data();
  recording.weight_blob_bytes = blob.blob.size();
  recording.path_px = path_px.data();
  recording.path_points = path_px.size();
  recording.ticks = ticks.data();
  recording.tick_count = ticks.size();

  // The double replay must reproduce the closed loop exactly; the float and fixed-point ones give
  // the host's float and fixed-point torques.
  auto replay_double = std::make_unique<HostReplay<double>>();
  auto replay_float = std::make_unique<HostReplay<float>>();
  auto replay_fixed = std::make_unique<HostReplay<app::FixedControllerScalar>>();
  if (replay_double->init(recording) != replay::ReplayStatus::kOk ||
      replay_float->init(recording) != replay::ReplayStatus::kOk ||
      replay_fixed->init(recording) != replay::ReplayStatus::kOk) {
    result.error = "the replay refused the recording's set-up";
    return result;
  }
  for (std::size_t k = 0; k < ticks.size(); ++k) {
    replay_double->present(k);
    const auto d = replay_double->tick();
    if (d.output.tau_nm(0) != ticks[k].host_tau_double_nm[0] || d.output.tau_nm(1) != ticks[k].host_tau_double_nm[1] ||
        static_cast<std::uint8_t>(d.status) != ticks[k].host_status_double) {
      result.error = "the double replay departs from the closed loop at tick " + std::to_string(k);
      return result;
    }
    replay_float->present(k);
    const auto f = replay_float->tick();
    ticks[k].host_tau_float_nm = {f.output.tau_nm(0), f.output.tau_nm(1)};
    ticks[k].host_status_float = static_cast<std::uint8_t>(f.status);
    replay_fixed->present(k);
    const auto q = replay_fixed->tick();
    ticks[k].host_tau_fixed_raw = {q.output.tau_nm(0).raw(), q.output.tau_nm(1).raw()};
    ticks[k].host_status_fixed = static_cast<std::uint8_t>(q.status);
    for (int j = 0; j < 2; ++j) {
      result.max_float_vs_double_nm =
          std::max(result.max_float_vs_double_nm,
                   std::abs(static_cast<double>(f.output.tau_nm(j)) - d.output.tau_nm(j)));
    }
  }
  result.ticks = ticks.size();

  std::ofstream out(out_path);
  out << "// Generated by vforce-record from the scenario '" << scenario.name << "' (" << ticks.size()
      << " ticks at " << scenario.task.control_period_s << " s): do not edit.\n"
      << "// Every value is a hexadecimal literal, so the recording is exact.\n"
      << "#include <array>\n#include <cstdint>\n#include <limits>\n\n"
      << "#include \"vforce/replay/recording.hpp\"\n\nnamespace {\n\n"
      << "using vforce::hal::DeviceStatus;\nusing vforce::replay::RecordedTick;\n\n"
      << "alignas(8) const std::uint8_t kWeightBlob[] = {";
  for (std::size_t i = 0; i < blob.blob.size(); ++i) {
    out << (i % 16 == 0 ? "\n    " : " ") << static_cast<int>(blob.blob[i]) << ",";
  }
  out << "\n};\n\nconst std::array<double, 2> kPathPx[] = {\n";
  for (const auto& p : path_px) out << "    " << list(p) << ",\n";
  out << "};\n\n// In a section of its own: a board's size report tells it from the firmware.\n"
      << "[[gnu::section(\".rodata.vforce_recording\")]] const RecordedTick kTicks[] = {\n";
  for (const RecordedTick& t : ticks) out << "  " << tick_literal(t) << ",\n";
  out << "};\n\n}  // namespace\n\n"
      << "const vforce::replay::Recording& vforce::replay::recorded_run() {\n"
      << "  static const Recording run = [] {\n    Recording r;\n"
      << "    r.scenario = \"" << scenario.name << "\";\n"
      << config_assignments(recording.config);
  const app::TaskParams& p = recording.params;
  out << "    r.params = {" << literal(p.u_start_px) << ", " << literal(p.u_rate_px_s) << ", "
      << literal(p.u_lap_amplitude_px) << ", " << literal(p.u_lap_omega_rad_s) << ", "
      << literal(p.lambda_d_offset_n) << ", " << literal(p.lambda_d_amplitude_n) << ", "
      << literal(p.lambda_d_omega_rad_s) << ", " << literal(p.link1_length_m) << ", "
      << literal(p.link2_length_m) << ", " << literal(p.surface_a_1_m) << ", "
      << literal(p.surface_b_rad) << ", " << literal(p.control_period_s) << "};\n"
      << "    r.params.limits = {" << literal(p.limits.force_range_n) << ", " << list(p.limits.image_size_px)
      << ", " << literal(p.limits.max_joint_speed_rad_s) << "};\n"
      << "    r.weight_blob = kWeightBlob;\n    r.weight_blob_bytes = sizeof kWeightBlob;\n"
      << "    r.path_px = kPathPx;\n    r.path_points = sizeof kPathPx / sizeof kPathPx[0];\n"
      << "    r.ticks = kTicks;\n    r.tick_count = sizeof kTicks / sizeof kTicks[0];\n"
      << "    return r;\n  }();\n  return run;\n}\n";
  out.close();
  if (!out) result.error = "cannot write " + out_path;
  return result;
}

}  // namespace vforce::sim
