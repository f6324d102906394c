// Scenario files: vforce's schema, read by the strict YAML reader (strict_yaml.hpp).
//
// Every value is checked against the schema below, which is also the one place that lists each
// key's allowed range.
//
// Order of checks (the first error found is the one reported, so the order is part of the
// contract): the walk goes through the schema in its order, which is paper.yaml's order. For each
// mapping, first its keys are checked in file order (unknown or duplicate keys; checking these
// first means a misspelt key is reported as itself, not as the key it was meant to be; the
// scenario's own keys first, then each base's, nearest first), then its
// fields are read in schema order (missing key, wrong type, out of range; nested mappings are
// walked as they come), then the mapping's cross-field checks run. Checks within one value run
// as it is read (lo < hi of an interval, the RBF grid's size); the camera's (principal point in
// the image) and the task's (in the order of the keys they name: duration_s, control_period_s,
// plant_substeps, start_r1_m, start_pixel_px) run after their mapping. The task's checks use the
// true rig, which the walk has read by then because `plant` comes before `task`.

#include "vforce/setup/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "strict_yaml.hpp"

namespace vforce::setup {
namespace {

using namespace strict_yaml;  // the reader's building blocks are this file's vocabulary

// ---------------------------------------------------------------------------------------------
// Cross-field checks.

void check_camera(const Item& camera, const model::CameraParams& c) {
  const std::array<double, 2>& pp = c.principal_point_px;
  const std::array<double, 2>& size = c.image_size_px;
  if (!(pp[0] < size[0] && pp[1] < size[1])) {
    const Item at = child(camera, "principal_point_px");
    fail(at.path + " = " + format(pp) + " lies outside the image: allowed 0 <= u < " +
             format(size[0]) + " and 0 <= v < " + format(size[1]) + " (image_size_px)",
         at.where);
  }
}

void check_task(const Item& task, const TaskParams& t, const model::RigParams& truth) {
  if (t.duration_s < t.control_period_s) {
    const Item at = child(task, "duration_s");
    fail(at.path + " = " + format(t.duration_s) +
             " is shorter than one control period: allowed at least control_period_s = " +
             format(t.control_period_s),
         at.where);
  }
  // The firmware's clock counts nanoseconds; a period it cannot represent would drift. A decimal
  // period ≤ 1 s is off by at most ~1e-7 ns once in binary, so 1e-6 ns of a nanosecond tolerates
  // that and nothing else (a tolerance relative to the period would pass 1 s + 500 ns).
  const double period_ns = t.control_period_s * 1e9;
  const double whole_ns = std::round(period_ns);
  if (std::abs(period_ns - whole_ns) > 1e-6) {
    const Item at = child(task, "control_period_s");
    fail(at.path + " = " + format(t.control_period_s) +
             " is not a whole number of nanoseconds: allowed multiples of 1e-9 s",
         at.where);
  }
  if (whole_ns < static_cast<double>(t.plant_substeps)) {
    const Item at = child(task, "plant_substeps");
    fail(at.path + " = " + std::to_string(t.plant_substeps) + " makes a plant step of " +
             format_derived(whole_ns / static_cast<double>(t.plant_substeps)) +
             " ns: control_period_s / plant_substeps must be at least 1 ns, so allowed at most " +
             format(whole_ns),
         at.where);
  }
  // The start lies on the true surface; both links must be able to put the tool there, strictly
  // inside the annulus (on its edges the arm is singular).
  const double r1 = t.start_r1_m;
  const double r2 = std::sin(truth.surface.a_1_m * r1 + truth.surface.b_rad);
  const double distance = std::hypot(r1, r2);
  const double l1 = truth.arm.link1_length_m;
  const double l2 = truth.arm.link2_length_m;
  const double inner = std::abs(l1 - l2);
  const double outer = l1 + l2;
  if (!(distance > inner && distance < outer)) {
    const Item at = child(task, "start_r1_m");
    fail(at.path + " = " + format(r1) + " is not reachable by the true arm: the start point (" +
             format(r1) + ", " + format_derived(r2) + ") on the true surface is " +
             format_derived(distance) + " m from the base, allowed strictly between |l1 - l2| = " +
             format_derived(inner) + " and l1 + l2 = " + format_derived(outer) + " m",
         at.where);
  }
  // A lap must span many control periods for x_d to be a trajectory rather than a jump.
  if (t.xd_lap_amplitude_px != 0.0 && !(t.xd_lap_period_s >= 10.0 * t.control_period_s)) {
    const Item at = child(task, "xd_lap_period_s");
    fail(at.path + " = " + format(t.xd_lap_period_s) +
             " with xd_lap_amplitude_px = " + format(t.xd_lap_amplitude_px) +
             ": laps need a period of at least 10 control periods (" +
             format_derived(10.0 * t.control_period_s) + " s)",
         at.where);
  }
  const std::array<double, 2>& px = t.start_pixel_px;
  const std::array<double, 2>& size = truth.camera.image_size_px;
  if (!(px[0] < size[0] && px[1] < size[1])) {
    const Item at = child(task, "start_pixel_px");
    fail(at.path + " = " + format(px) + " lies outside the true camera's image: allowed 0 <= u < " +
             format(size[0]) + " and 0 <= v < " + format(size[1]),
         at.where);
  }
}

// ---------------------------------------------------------------------------------------------
// The schema: every key in paper.yaml's order with its allowed values. Bounds are physical where
// physics gives one (angles, non-negative friction) and otherwise generous limits for a bench-top
// rig, there to catch unit slips (mm for m, ms for s) rather than to judge the experiment.

constexpr double kPi = std::numbers::pi;
constexpr Range kLengthM = closed(0.01, 5.0);
constexpr Range kMassKg = closed(0.01, 100.0);
constexpr Range kPerJoint = closed(0.0, 1000.0);  // friction [Nm, Nm·s/rad], torque limit [Nm]
constexpr Range kAngleRad = closed(-kPi, kPi);
constexpr Range kTwoTurnsRad = closed(-2.0 * kPi, 2.0 * kPi);  // phase b, RBF spans over q
constexpr Range kPixelPx = closed(0.0, 1e5);
constexpr Range kNoiseStd = closed(0.0, 1000.0);
constexpr Range kLeakage = closed(0.0, 100.0);
constexpr Range kAdaptationRate = closed(0.0, 1000.0);
constexpr Range kImageJacobianRate = closed(0.0, 1e7);
constexpr Range kWeightBound = closed(-1e9, 1e9);
constexpr std::uint64_t kFirmwareMaxNeurons = 256;  // the firmware's static RBF capacity

Schema arm_schema(model::ArmParams& a) {
  return {{
      number("link1_length_m", kLengthM, a.link1_length_m),
      number("link2_length_m", kLengthM, a.link2_length_m),
      number("link1_mass_kg", kMassKg, a.link1_mass_kg),
      number("link2_mass_kg", kMassKg, a.link2_mass_kg),
      number("gravity_m_s2", closed(0.0, 20.0), a.gravity_m_s2),  // 0: arm lies flat
      number_pair("viscous_friction_nm_s_rad", kPerJoint, a.viscous_friction_nm_s_rad),
      number_pair("coulomb_friction_nm", kPerJoint, a.coulomb_friction_nm),
      number("coulomb_smoothing_rad_s", closed(1e-6, 10.0), a.coulomb_smoothing_rad_s),
      number_pair("torque_limit_nm", kPerJoint, a.torque_limit_nm),  // 0: no limit
  }};
}

Schema surface_schema(model::SurfaceParams& s) {
  return {{
      number("a_1_m", closed(0.01, 100.0), s.a_1_m),
      number("b_rad", kTwoTurnsRad, s.b_rad),
  }};
}

Schema camera_schema(model::CameraParams& c) {
  return {{
              number("focal_length_m", closed(1e-4, 1.0), c.focal_length_m),
              number("pixel_density_px_m", closed(1e3, 1e7), c.pixel_density_px_m),
              number("depth_m", closed(0.01, 100.0), c.depth_m),
              number("rotation_rad", kAngleRad, c.rotation_rad),
              number_pair("principal_point_px", kPixelPx, c.principal_point_px),
              number_pair("image_size_px", closed(1.0, 1e5), c.image_size_px),
              number("radial_k1", closed(-1.0, 1.0), c.radial_k1),
          },
          [&c](const Item& camera) { check_camera(camera, c); }};
}

Schema rig_schema(model::RigParams& r) {
  return {{
      section("arm", arm_schema(r.arm)),
      section("surface", surface_schema(r.surface)),
      section("camera", camera_schema(r.camera)),
  }};
}

Schema contact_schema(model::ContactParams& c) {
  return {{
      choice("model", {{"rigid", model::ContactModel::kRigid}, {"compliant", model::ContactModel::kCompliant}},
             c.model),
      flag("bilateral", c.bilateral),
      number("baumgarte_omega_rad_s", closed(1.0, 1e5), c.baumgarte_omega_rad_s),
      number("stiffness_n_m", closed(1.0, 1e9), c.stiffness_n_m),
      number("damping_n_s_m", closed(0.0, 1e7), c.damping_n_s_m),
  }};
}

Schema camera_stream_schema(model::CameraStreamParams& c) {
  return {{
      number("frame_rate_hz", closed(1.0, 1e5), c.frame_rate_hz),
      number("latency_s", closed(0.0, 1.0), c.latency_s),
      number("pixel_noise_std_px", kNoiseStd, c.pixel_noise_std_px),
      seed("noise_seed", c.noise_seed),
  }};
}

// At least 16 bits: one count is then 96 µrad, 0.1 mm at the tool of a 1 m arm and a tenth of a
// pixel on the paper's camera, well below the sub-pixel error the controller holds; coarser, the
// quantisation is the error (paper-robust with 4096 counts ends 9 px and 97 N off). At most 24
// bits, the finest common encoder: positions and speeds in counts then fit the drives' int32
// objects (up to 128 rev/s).
constexpr IntRange kCountsPerRev{
    std::uint64_t{1} << 16, std::uint64_t{1} << 24,
    "2^16 to 2^24: one count of 2^16 moves a 1 m arm's tool 0.1 mm, of a coarser encoder more, no "
    "longer small against the sub-pixel image error the controller holds; a finer one leaves the "
    "drives' int32 speed in counts/s too little range (128 rev/s at 2^24)"};

Schema encoder_schema(model::EncoderParams& e) {
  return {{
      flag("ideal", e.ideal),
      integer("counts_per_rev", kCountsPerRev, e.counts_per_rev),
      number("velocity_filter_hz", closed(0.1, 1e5), e.velocity_filter_hz),
  }};
}

Schema force_sensor_schema(model::ForceSensorParams& f) {
  return {{
      number("mount_angle_rad", kAngleRad, f.mount_angle_rad),
      number_pair("bias_n", closed(-1e5, 1e5), f.bias_n),
      number("noise_std_n", kNoiseStd, f.noise_std_n),
      number("range_n", closed(1e-3, 1e5), f.range_n),
      seed("noise_seed", f.noise_seed),
  }};
}

Schema task_schema(TaskParams& t, const model::RigParams& truth) {
  return {{
              number("duration_s", closed(1e-3, 3600.0), t.duration_s),
              number("control_period_s", closed(1e-6, 1.0), t.control_period_s),
              integer("plant_substeps", IntRange{1, 10000}, t.plant_substeps),
              number("start_r1_m", closed(-10.0, 10.0), t.start_r1_m),  // reach ≤ 2 × 5 m
              number_pair("start_pixel_px", kPixelPx, t.start_pixel_px),
              number("xd_rate_px_s", closed(-1e4, 1e4), t.xd_rate_px_s),
              number("xd_lap_amplitude_px", closed(-1e5, 1e5), t.xd_lap_amplitude_px),
              number("xd_lap_period_s", closed(0.0, 3600.0), t.xd_lap_period_s),
              number("lambda_d_offset_n", closed(0.0, 1e5), t.lambda_d_offset_n),  // pressing
              number("lambda_d_amplitude_n", closed(0.0, 1e5), t.lambda_d_amplitude_n),
              number("lambda_d_omega_rad_s", closed(0.0, 1e4), t.lambda_d_omega_rad_s),
              interval("image_path_r1_range_m", closed(-10.0, 10.0), t.image_path_r1_range_m),
              // ≥ 1e-5 m keeps the sampled path at most 2e6 points.
              number("image_path_spacing_m", closed(1e-5, 1.0), t.image_path_spacing_m),
          },
          [&t, &truth](const Item& task) { check_task(task, t, truth); }};
}

Schema hold_pd_schema(HoldPdGains& g) {
  return {{
      number_pair("kp_nm_rad", positive(1e5), g.kp_nm_rad),
      number_pair("kd_nm_s_rad", positive(1e4), g.kd_nm_s_rad),
  }};
}

Schema adaptive_schema(AdaptiveGains& g) {
  return {{
      number("alpha", positive(100.0), g.alpha),
      number("beta", positive(100.0), g.beta),
      number("gamma", positive(1e4), g.gamma),
      number("kappa", positive(100.0), g.kappa),
      number_pair("kp", positive(1000.0), g.kp),
      number_pair("kv", positive(1e5), g.kv),
      grid("rbf_grid", IntRange{1, 64}, kFirmwareMaxNeurons, g.rbf_grid),
      interval("rbf_q1_range_rad", kTwoTurnsRad, g.rbf_q1_range_rad),
      interval("rbf_q2_range_rad", kTwoTurnsRad, g.rbf_q2_range_rad),
      number("rbf_width", positive(100.0), g.rbf_width),
      number("k1", kLeakage, g.k1),
      number("k2", kLeakage, g.k2),
      number("k3", kLeakage, g.k3),
      number("k4", kLeakage, g.k4),
      number("l_d", kAdaptationRate, g.l_d),
      number("l_m", kAdaptationRate, g.l_m),
      // (31) is driven by Δx·k_p·q̇, about 1e-5 of what drives the others (s·λ): rates up to 1e7
      // are the same authority as 1000 is for them.
      number("l_x", kImageJacobianRate, g.l_x),
      number("l_f", kAdaptationRate, g.l_f),
      choice(
          "leakage_target",
          {{"zero", control::LeakageTarget::kZero}, {"initial", control::LeakageTarget::kInitial}},
          g.leakage_target),
      choice("update_direction",
             {{"full", control::UpdateDirection::kFull},
              {"motion", control::UpdateDirection::kMotion}},
             g.update_direction),
      number("km_bar", kAdaptationRate, g.km_bar),
      number("kf", kAdaptationRate, g.kf),
      choice("rotation",
             {{"printed", control::RotationMode::kPrinted},
              {"smoothed", control::RotationMode::kSmoothed},
              {"identity", control::RotationMode::kIdentity}},
             g.rotation),
      number("rotation_boundary", positive(1e6), g.rotation_boundary),
      choice("switching",
             {{"sign", control::SwitchingMode::kSign},
              {"boundary_layer", control::SwitchingMode::kBoundaryLayer}},
             g.switching),
      number("switching_boundary", positive(1e6), g.switching_boundary),
      interval("bounds_m", kWeightBound, g.bounds_m),
      interval("bounds_x", kWeightBound, g.bounds_x),
      interval("bounds_f", kWeightBound, g.bounds_f),
      interval("bounds_d", kWeightBound, g.bounds_d),
      number("ddq_r_filter_hz", positive(1e5), g.ddq_r_filter_hz),
      number("feature_max_age_s", positive(10.0), g.feature_max_age_s),
      number_pair("torque_limit_nm", positive(1e4), g.torque_limit_nm),
      number("singularity_threshold", closed(1e-12, 0.5), g.singularity_threshold),
  }};
}

Schema controller_schema(ControllerParams& c) {
  return {{
      choice("kind", {{"hold_pd", ControllerKind::kHoldPd}, {"adaptive", ControllerKind::kAdaptive}},
             c.kind),
      choice("scalar",
             {{"double", ControllerScalar::kDouble}, {"float", ControllerScalar::kFloat},
              {"fixed", ControllerScalar::kFixed}},
             c.scalar),
      choice("initial_weights",
             {{"nominal", InitialWeights::kNominal}, {"true", InitialWeights::kTrue}},
             c.initial_weights),
      section("hold_pd", hold_pd_schema(c.hold_pd)),
      section("adaptive", adaptive_schema(c.adaptive)),
  }};
}

Schema supervision_schema(SupervisionParams& p) {
  return {{
      number("max_joint_speed_rad_s", positive(1e4), p.max_joint_speed_rad_s),
      number("image_error_limit_px", positive(1e6), p.image_error_limit_px),
      number("force_error_limit_n", positive(1e6), p.force_error_limit_n),
      integer("error_limit_periods", IntRange{1, 1'000'000}, p.error_limit_periods),
  }};
}

Schema scenario_schema(Scenario& s) {
  return {{
      identifier("name", s.name),
      section("plant", {{
                           section("true", rig_schema(s.truth)),
                           section("nominal", rig_schema(s.nominal)),
                           section("contact", contact_schema(s.contact)),
                       }}),
      section("sensors", {{
                             section("camera", camera_stream_schema(s.camera_stream)),
                             section("encoder", encoder_schema(s.encoder)),
                             section("force_sensor", force_sensor_schema(s.force_sensor)),
                         }}),
      section("task", task_schema(s.task, s.truth)),
      section("controller", controller_schema(s.controller)),
      section("supervision", supervision_schema(s.supervision)),
  }};
}

// ---------------------------------------------------------------------------------------------

Scenario parse(const std::string& yaml_text, const std::string& file,
               const std::string& bundled_dir, std::vector<std::string>& notes) {
  Scenario scenario;
  const Schema schema = scenario_schema(scenario);
  const std::vector<Layer> layers =
      with_bases(Layer{single_document(yaml_text, schema, file), file}, schema, bundled_dir, notes);
  // Copies, not erase(): assigning a YAML::Node rewrites the node it referred to.
  const YAML::Node& root = layers.front().node;
  read_mapping(Item{root, "", {root.Mark(), file}, {layers.begin() + 1, layers.end()}}, schema);
  return scenario;
}

// Nothing may escape: callers get every problem in ScenarioLoad::error.
ScenarioLoad load(const std::function<std::string()>& read_text, const std::string& file,
                  const std::string& bundled_dir) {
  ScenarioLoad result;
  try {
    result.scenario = parse(read_text(), file, bundled_dir, result.notes);
  } catch (const ReadError& e) {
    result.error = e.what();
  } catch (const std::exception& e) {  // YAML::Exception, std::bad_alloc, a schema bug
    result.error = std::string("scenario error: ") + e.what();
  } catch (...) {
    result.error = "scenario error: unknown failure while reading the scenario";
  }
  if (!result.error.empty()) result.scenario.reset();
  return result;
}

}  // namespace

Scenario with_frozen_weights(Scenario scenario) {
  AdaptiveGains& g = scenario.controller.adaptive;
  g.k1 = g.k2 = g.k3 = g.k4 = 0.0;
  g.l_d = g.l_m = g.l_x = g.l_f = 0.0;
  scenario.name += "-frozen";
  return scenario;
}

ScenarioLoad load_scenario_text(const std::string& yaml_text) {
  return load([&yaml_text] { return yaml_text; }, "", "");
}

ScenarioLoad load_scenario_file(const std::string& path, const std::string& bundled_dir) {
  return load([&path] { return read_text_file(path); }, path, bundled_dir);
}

std::string scenario_file_path(const std::string& name_or_path, const std::string& bundled_dir) {
  const bool is_path = name_or_path.find('/') != std::string::npos ||
                       std::filesystem::path(name_or_path).extension() == ".yaml";
  return is_path ? name_or_path : bundled_dir + "/" + name_or_path + ".yaml";
}

}  // namespace vforce::setup
