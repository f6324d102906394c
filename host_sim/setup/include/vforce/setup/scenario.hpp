// A scenario: the true rig, what the controller is told about it, the sensors, the task and the
// controller's gains. Loaded from one YAML file; every key is required and range-checked.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/control/adaptive_config.hpp"
#include "vforce/model/rig_params.hpp"

namespace vforce::setup {

struct TaskParams {
  double duration_s = 10.0;
  double control_period_s = 1e-3;  // must be a whole number of nanoseconds
  std::uint32_t plant_substeps = 10;  // RK4 steps per control period
  double start_r1_m = 0.20;           // the tool starts on the true surface at this r1
  std::array<double, 2> start_pixel_px{520.0, 199.0};  // where the true camera sees the start
  // u_d(t) = start_pixel_u + rate·t + lap_amplitude·(1 − cos(2πt / lap_period)) along the path
  double xd_rate_px_s = 5.0;
  double xd_lap_amplitude_px = 0.0;   // 0: no laps; < 0: laps towards smaller u
  double xd_lap_period_s = 0.0;       // 0: no laps
  double lambda_d_offset_n = 20.0;    // λ_d(t) = offset + amplitude·sin(ω·t)
  double lambda_d_amplitude_n = 5.0;
  double lambda_d_omega_rad_s = 2.0;
  std::array<double, 2> image_path_r1_range_m{0.0, 0.6};  // true surface sampled over this r1
  double image_path_spacing_m = 1e-3;
};

// The interim joint PD that holds the start pose (until the adaptive controller runs the loop).
struct HoldPdGains {
  std::array<double, 2> kp_nm_rad{200.0, 200.0};
  std::array<double, 2> kd_nm_s_rad{20.0, 20.0};
};

// The paper's gains (section IV).
struct AdaptiveGains {
  double alpha = 0.6;
  double beta = 0.01;
  double gamma = 15.0;
  double kappa = 0.5;
  std::array<double, 2> kp{3.8e-3, 3.8e-3};
  std::array<double, 2> kv{200.0, 200.0};
  std::array<std::uint32_t, 2> rbf_grid{8, 5};  // neurons along q1 × q2
  std::array<double, 2> rbf_q1_range_rad{-3.141592653589793, 3.141592653589793};
  std::array<double, 2> rbf_q2_range_rad{0.0, 3.141592653589793};
  double rbf_width = 1.1;
  double k1 = 0.001, k2 = 0.001, k3 = 0.001, k4 = 0.001;  // leakage
  double l_d = 0.01, l_m = 0.01, l_x = 0.01, l_f = 0.01;  // adaptation rates
  control::LeakageTarget leakage_target = control::LeakageTarget::kZero;
  control::UpdateDirection update_direction = control::UpdateDirection::kFull;
  double km_bar = 0.001;
  double kf = 0.001;
  control::RotationMode rotation = control::RotationMode::kPrinted;
  double rotation_boundary = 1.0;
  control::SwitchingMode switching = control::SwitchingMode::kSign;
  double switching_boundary = 1.0;
  std::array<double, 2> bounds_m{-1e3, 1e3};  // projection (34), per network
  std::array<double, 2> bounds_x{-1e6, 1e6};
  std::array<double, 2> bounds_f{-1e3, 1e3};
  std::array<double, 2> bounds_d{-1e4, 1e4};
  double ddq_r_filter_hz = 50.0;
  double feature_max_age_s = 0.05;
  std::array<double, 2> torque_limit_nm{100.0, 100.0};
  double singularity_threshold = 1e-4;
};

enum class ControllerKind : std::uint8_t { kHoldPd, kAdaptive };
using ControllerScalar = app::ControllerScalar;  // the firmware's: double, float or fixed
// Which model the initial weights are fitted to: the nominal one (what a user has), or the true
// one (perfect calibration, a baseline).
enum class InitialWeights : std::uint8_t { kNominal, kTrue };

struct ControllerParams {
  ControllerKind kind = ControllerKind::kHoldPd;
  ControllerScalar scalar = ControllerScalar::kDouble;
  InitialWeights initial_weights = InitialWeights::kNominal;
  HoldPdGains hold_pd;
  AdaptiveGains adaptive;
};

// What the firmware checks besides the controller: how fast the drives can move a joint (a faster
// sample is a fault, not the plant), and how far and how long the tracking may stray before the
// rig stops (app::SupervisorConfig's tracking limits).
struct SupervisionParams {
  double max_joint_speed_rad_s = 10.0;
  double image_error_limit_px = 10.0;
  double force_error_limit_n = 10.0;
  std::uint32_t error_limit_periods = 200;
};

struct Scenario {
  std::string name;
  model::RigParams truth;    // the plant as it is
  model::RigParams nominal;  // the plant as the controller is told
  model::ContactParams contact;
  model::CameraStreamParams camera_stream;
  model::EncoderParams encoder;
  model::ForceSensorParams force_sensor;
  TaskParams task;
  ControllerParams controller;
  SupervisionParams supervision;
};

// Whether the task repeats: laps back and forth along the path (task.xd_lap_*).
[[nodiscard]] inline bool has_laps(const TaskParams& task) {
  return task.xd_lap_amplitude_px != 0.0 && task.xd_lap_period_s > 0.0;
}

struct ScenarioLoad {
  std::optional<Scenario> scenario;  // set on success
  std::string error;                 // otherwise: names the key, what was allowed and where
  std::vector<std::string> notes;    // e.g. that a base was found among the bundled scenarios
};

// The same scenario with the adaptive controller's weights held at their initial values: every
// adaptation rate and leakage gain zero (values the schema accepts), the name suffixed "-frozen".
[[nodiscard]] Scenario with_frozen_weights(Scenario scenario);

// Reads and validates a scenario file and its bases (a base named but not beside the file is looked
// for in bundled_dir, when given). Errors: a file cannot be read or parsed; a key is unknown,
// repeated, missing, of the wrong type or out of range (the message names the key path, e.g.
// "plant.true.arm.link1_mass_kg", the allowed range, and the file, line and column of the value).
[[nodiscard]] ScenarioLoad load_scenario_file(const std::string& path,
                                              const std::string& bundled_dir = {});

// What a user's --scenario means: a path when it has a '/' or ends in .yaml, else the name of a
// scenario bundled in bundled_dir (bundled_dir/NAME.yaml).
[[nodiscard]] std::string scenario_file_path(const std::string& name_or_path, const std::string& bundled_dir);
[[nodiscard]] ScenarioLoad load_scenario_text(const std::string& yaml_text);

}  // namespace vforce::setup
