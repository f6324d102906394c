// The offline fit of the initial network weights (vforce/setup/weight_fit.hpp), through its public
// API. The fitted networks are evaluated exactly as the controller evaluates them: θ(q) from the
// firmware's RbfLayer configured from controller.adaptive, element (i,j) of Ĵ_mᵀ = row i of
// w_m[j]·θ, of Ĵ = row i of w_x[j]·θ, Ŵ_f·θ, and Ŵ_d·θ_d with θ_d from dynamics_regressor. The
// references come from the host models (ArmDynamics, CameraModel, Surface), not from the fit.
//
// Tolerances: the errors were measured first (the numbers are in each test) and the tolerances set
// 30–40 % above them. The error is the 40-neuron basis's: the Gaussians cannot represent the
// trigonometric functions of q exactly, so the errors are ~0.5–1.5 % of each function's size.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "vforce/control/dynamics_regressor.hpp"
#include "vforce/control/network_weights.hpp"
#include "vforce/control/rbf_layer.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/model/arm_dynamics.hpp"
#include "vforce/model/camera_model.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/model/surface.hpp"
#include "vforce/setup/weight_fit.hpp"

#ifndef VFORCE_SCENARIO_DIR
#error "the build defines VFORCE_SCENARIO_DIR as the absolute path of host_sim/scenarios"
#endif

namespace vforce::setup {
namespace {

constexpr int kK = kPaperNeurons;
using Rbf = control::RbfLayer<double, 2, kK>;
using Theta = Rbf::Activations;
using Regressor = Eigen::Matrix<double, control::dynamics_regressor_size(2, kK), 1>;

// The task region of the paper's start pose q ≈ (0.39, 2.05) rad.
constexpr double kTaskQ1Lo = 0.0, kTaskQ1Hi = 1.0;
constexpr double kTaskQ2Lo = 1.5, kTaskQ2Hi = 2.5;
constexpr int kSamples = 2000;  // random configurations per check

Scenario paper_scenario() {
  const ScenarioLoad load = load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/paper.yaml");
  EXPECT_TRUE(load.scenario.has_value()) << load.error;
  return load.scenario.value_or(Scenario{});
}

Rbf rbf_from(const AdaptiveGains& gains) {
  Rbf rbf;
  rbf.configure(gains.rbf_grid, Eigen::Vector2d(gains.rbf_q1_range_rad[0], gains.rbf_q2_range_rad[0]),
                Eigen::Vector2d(gains.rbf_q1_range_rad[1], gains.rbf_q2_range_rad[1]), gains.rbf_width);
  return rbf;
}

// The controller's view of the networks at q.
struct Networks {
  Eigen::Matrix2d jm_t;  // Ĵ_mᵀ
  Eigen::Matrix2d jx;    // Ĵ
  Eigen::Vector2d wf;    // Ŵ_f·θ
  Theta theta;
};

Networks evaluate(const PaperNetworkWeights& w, const Rbf& rbf, const Eigen::Vector2d& q) {
  Networks out;
  rbf.activations(q, out.theta);
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      out.jm_t(i, j) = w.w_m[static_cast<std::size_t>(j)].row(i).dot(out.theta);
      out.jx(i, j) = w.w_x[static_cast<std::size_t>(j)].row(i).dot(out.theta);
    }
  }
  out.wf = w.w_f * out.theta;
  return out;
}

struct Fitted {
  Scenario scenario;
  model::RigParams fitted;
  Eigen::Vector2d camera_offset_m = Eigen::Vector2d::Zero();
  FitResult fit;
};

// The checks below sample their own configurations; the report's validation grids only need to be
// fine enough for the report test (coarser than the defaults, for the sanitizer build's sake).
FitOptions test_options() {
  FitOptions options;
  options.validation_grid = {81, 81};
  options.task_grid = {41, 41};
  return options;
}

Fitted fit_paper(bool true_model) {
  Fitted f;
  f.scenario = paper_scenario();
  f.fitted = true_model ? f.scenario.truth : f.scenario.nominal;
  const CameraOffsetResult offset = camera_offset_for_fit(f.scenario, f.fitted);
  EXPECT_TRUE(offset.offset_m.has_value()) << offset.error;
  f.camera_offset_m = offset.offset_m.value_or(Eigen::Vector2d::Zero());
  f.fit = fit_initial_weights(f.fitted, f.scenario.nominal, f.camera_offset_m,
                              f.scenario.controller.adaptive, test_options());
  EXPECT_TRUE(f.fit.weights.has_value()) << f.fit.error;
  return f;
}

const Fitted& nominal_fit() {
  static const Fitted f = fit_paper(false);
  return f;
}
const Fitted& true_fit() {
  static const Fitted f = fit_paper(true);
  return f;
}

// Calls check(q) for kSamples random q in the task region (fixed seed).
template <typename Check>
void for_task_samples(std::uint64_t seed, Check&& check) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> q1(kTaskQ1Lo, kTaskQ1Hi);
  std::uniform_real_distribution<double> q2(kTaskQ2Lo, kTaskQ2Hi);
  for (int s = 0; s < kSamples; ++s) {
    const double a = q1(rng);
    const double b = q2(rng);
    check(Eigen::Vector2d(a, b), rng);
  }
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// The controller's J_mᵀ(d − d̂) for a rig model: d at the model's forward kinematics on its
// surface, d̂ the nominal surface's normal at the nominal forward kinematics.
Eigen::Vector2d normal_correction(const model::RigParams& model, const model::RigParams& nominal,
                                  const Eigen::Vector2d& q) {
  const model::ArmDynamics arm(model.arm);
  const model::ArmDynamics nominal_arm(nominal.arm);
  const Eigen::Vector2d d = model::Surface(model.surface).normal(arm.tool_position_m(q));
  const Eigen::Vector2d d_hat = model::Surface(nominal.surface).normal(nominal_arm.tool_position_m(q));
  return arm.jacobian(q).transpose() * (d - d_hat);
}

TEST(WeightFit, NominalFitReproducesToolJacobianInTaskRegion) {
  const Fitted& f = nominal_fit();
  ASSERT_TRUE(f.fit.weights);
  const Rbf rbf = rbf_from(f.scenario.controller.adaptive);
  const model::ArmDynamics arm(f.scenario.nominal.arm);
  double worst = 0.0;
  for_task_samples(1, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    const Networks n = evaluate(*f.fit.weights, rbf, q);
    worst = std::max(worst, max_abs(n.jm_t - arm.jacobian(q).transpose()));
  });
  // Measured: 8.7e-3 m/rad (|J_m| elements up to 0.70 m/rad here).
  EXPECT_LT(worst, 1.2e-2);
  RecordProperty("max_error_m_rad", std::to_string(worst));
}

TEST(WeightFit, NominalFitReproducesImageJacobianInTaskRegion) {
  const Fitted& f = nominal_fit();
  ASSERT_TRUE(f.fit.weights);
  const Rbf rbf = rbf_from(f.scenario.controller.adaptive);
  const model::ArmDynamics arm(f.scenario.nominal.arm);
  const model::CameraModel camera(f.scenario.nominal.camera, f.camera_offset_m);
  double worst = 0.0;
  for_task_samples(2, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    const Networks n = evaluate(*f.fit.weights, rbf, q);
    const Eigen::Matrix2d j = camera.image_jacobian(arm.tool_position_m(q)) * arm.jacobian(q);
    worst = std::max(worst, max_abs(n.jx - j));
  });
  // Measured: 9.0 px/rad (|J| elements up to 696 px/rad here; f·k/Z = 1000 px/m).
  EXPECT_LT(worst, 12.0);
  RecordProperty("max_error_px_rad", std::to_string(worst));
}

TEST(WeightFit, NominalFitReproducesGravityInTaskRegion) {
  const Fitted& f = nominal_fit();
  ASSERT_TRUE(f.fit.weights);
  const Rbf rbf = rbf_from(f.scenario.controller.adaptive);
  const model::ArmDynamics arm(f.scenario.nominal.arm);
  const Regressor::Index gravity_offset = (2 + 4) * kK;
  double worst = 0.0;
  for_task_samples(3, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    Theta theta;
    rbf.activations(q, theta);
    // θ_d at q̇ = q̇_r = q̈_r = 0 is θ in the gravity block only: Ŵ_d θ_d = ĝ(q).
    Regressor theta_d;
    control::dynamics_regressor<double, 2, kK>(theta, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                               Eigen::Vector2d::Zero(), theta_d);
    EXPECT_EQ(theta_d.head(gravity_offset).cwiseAbs().maxCoeff(), 0.0);
    const Eigen::Vector2d g_hat = f.fit.weights->w_d * theta_d;
    worst = std::max(worst, max_abs(g_hat - arm.gravity_torque_nm(q)));
  });
  // Measured: 0.246 Nm (|g| up to 16 Nm here).
  EXPECT_LT(worst, 0.33);
  RecordProperty("max_error_nm", std::to_string(worst));
}

TEST(WeightFit, NominalFitHasZeroForceNetwork) {
  const Fitted& f = nominal_fit();
  ASSERT_TRUE(f.fit.weights);
  // The target J_mᵀ(d − d̂) is identically zero when the fitted model is the nominal one.
  EXPECT_LE(f.fit.weights->w_f.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE(f.fit.report.groups[2].full_range.max_abs_target, 1e-12);
}

TEST(WeightFit, TrueFitForceNetworkReproducesNormalCorrection) {
  const Fitted& f = true_fit();
  ASSERT_TRUE(f.fit.weights);
  // Measured: max |w_f| = 0.15.
  EXPECT_GT(f.fit.weights->w_f.cwiseAbs().maxCoeff(), 0.05);
  const Rbf rbf = rbf_from(f.scenario.controller.adaptive);
  double worst = 0.0;
  double target_sq = 0.0;
  double error_sq = 0.0;
  for_task_samples(4, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    const Networks n = evaluate(*f.fit.weights, rbf, q);
    const Eigen::Vector2d target = normal_correction(f.scenario.truth, f.scenario.nominal, q);
    worst = std::max(worst, max_abs(n.wf - target));
    target_sq += target.squaredNorm();
    error_sq += (n.wf - target).squaredNorm();
  });
  const double target_rms = std::sqrt(target_sq / (2.0 * kSamples));
  const double error_rms = std::sqrt(error_sq / (2.0 * kSamples));
  // Measured: the target's RMS is 1.01e-2 m (up to 2.0e-2 m); the fit's max error 3.7e-3 m and
  // RMS error 1.1e-3 m. The correction is a small difference of two normals, so its relative error is
  // larger than the Jacobians'.
  EXPECT_GT(target_rms, 5e-3);
  EXPECT_LT(worst, 5e-3);
  EXPECT_LT(error_rms, 0.15 * target_rms);
  RecordProperty("target_rms_m", std::to_string(target_rms));
  RecordProperty("error_rms_m", std::to_string(error_rms));
  RecordProperty("max_error_m", std::to_string(worst));
  RecordProperty("max_abs_w_f", std::to_string(f.fit.weights->w_f.cwiseAbs().maxCoeff()));
}

TEST(WeightFit, TrueFitReproducesTrueJacobians) {
  const Fitted& f = true_fit();
  ASSERT_TRUE(f.fit.weights);
  const Rbf rbf = rbf_from(f.scenario.controller.adaptive);
  const model::ArmDynamics arm(f.scenario.truth.arm);
  const model::CameraModel camera(f.scenario.truth.camera, f.camera_offset_m);
  double worst_jm = 0.0;
  double worst_jx = 0.0;
  for_task_samples(5, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    const Networks n = evaluate(*f.fit.weights, rbf, q);
    worst_jm = std::max(worst_jm, max_abs(n.jm_t - arm.jacobian(q).transpose()));
    const Eigen::Matrix2d j = camera.image_jacobian(arm.tool_position_m(q)) * arm.jacobian(q);
    worst_jx = std::max(worst_jx, max_abs(n.jx - j));
  });
  // Measured: 9.2e-3 m/rad and 10.4 px/rad (true f·k/Z = 1150 px/m).
  EXPECT_LT(worst_jm, 1.2e-2);
  EXPECT_LT(worst_jx, 14.0);
  RecordProperty("max_error_jm_m_rad", std::to_string(worst_jm));
  RecordProperty("max_error_jx_px_rad", std::to_string(worst_jx));
}

// Ŵ_d θ_d against M(q)q̈_r + C(q, q̇)q̇_r + g(q) of the fitted model.
double worst_inverse_dynamics_error(const Fitted& f, std::uint64_t seed) {
  const Rbf rbf = rbf_from(f.scenario.controller.adaptive);
  const model::ArmDynamics arm(f.fitted.arm);
  double worst = 0.0;
  for_task_samples(seed, [&](const Eigen::Vector2d& q, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> small(-1.0, 1.0);  // rad/s, rad/s²
    const Eigen::Vector2d dq(small(rng), small(rng));
    const Eigen::Vector2d dq_r(small(rng), small(rng));
    const Eigen::Vector2d ddq_r(small(rng), small(rng));
    Theta theta;
    rbf.activations(q, theta);
    Regressor theta_d;
    control::dynamics_regressor<double, 2, kK>(theta, dq, dq_r, ddq_r, theta_d);
    const Eigen::Vector2d predicted = f.fit.weights->w_d * theta_d;
    const Eigen::Vector2d expected =
        arm.mass_matrix(q) * ddq_r + arm.coriolis(q, dq) * dq_r + arm.gravity_torque_nm(q);
    worst = std::max(worst, max_abs(predicted - expected));
  });
  return worst;
}

TEST(WeightFit, DynamicsNetworkReproducesInverseDynamics) {
  ASSERT_TRUE(nominal_fit().fit.weights);
  ASSERT_TRUE(true_fit().fit.weights);
  const double nominal_error = worst_inverse_dynamics_error(nominal_fit(), 6);
  const double true_error = worst_inverse_dynamics_error(true_fit(), 7);
  // Measured: 0.247 Nm (nominal) and 0.320 Nm (true), |q̇|, |q̇_r|, |q̈_r| ≤ 1; gravity dominates.
  EXPECT_LT(nominal_error, 0.34);
  EXPECT_LT(true_error, 0.44);
  RecordProperty("nominal_max_error_nm", std::to_string(nominal_error));
  RecordProperty("true_max_error_nm", std::to_string(true_error));
}

TEST(WeightFit, RadialDistortionEntersTheImageJacobian) {
  // With k1 ≠ 0, J_I depends on where r is relative to the optical axis, hence on the offset.
  Scenario scenario = paper_scenario();
  scenario.nominal.camera.radial_k1 = -0.3;
  const CameraOffsetResult offset = camera_offset_for_fit(scenario, scenario.nominal);
  ASSERT_TRUE(offset.offset_m);
  const FitResult fit = fit_initial_weights(scenario.nominal, scenario.nominal, *offset.offset_m,
                                            scenario.controller.adaptive, test_options());
  ASSERT_TRUE(fit.weights) << fit.error;
  const Rbf rbf = rbf_from(scenario.controller.adaptive);
  const model::ArmDynamics arm(scenario.nominal.arm);
  const model::CameraModel distorted(scenario.nominal.camera, *offset.offset_m);
  model::CameraParams undistorted_params = scenario.nominal.camera;
  undistorted_params.radial_k1 = 0.0;
  const model::CameraModel undistorted(undistorted_params, *offset.offset_m);
  double worst = 0.0;
  double distortion_effect = 0.0;
  for_task_samples(8, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    const Networks n = evaluate(*fit.weights, rbf, q);
    const Eigen::Vector2d r = arm.tool_position_m(q);
    const Eigen::Matrix2d j = distorted.image_jacobian(r) * arm.jacobian(q);
    worst = std::max(worst, max_abs(n.jx - j));
    distortion_effect =
        std::max(distortion_effect, max_abs(j - undistorted.image_jacobian(r) * arm.jacobian(q)));
  });
  // Measured: fit error 6.6 px/rad; the distortion changes J by up to 119 px/rad here, so a fit
  // that ignored it (or the offset) would fail.
  EXPECT_GT(distortion_effect, 50.0);
  EXPECT_LT(worst, 9.0);
  RecordProperty("max_error_px_rad", std::to_string(worst));
  RecordProperty("distortion_effect_px_rad", std::to_string(distortion_effect));
}

TEST(WeightFit, CameraOffsetOfTheTrueModelIsTheSimulatorsOffset) {
  const Scenario scenario = paper_scenario();
  const CameraOffsetResult offset = camera_offset_for_fit(scenario, scenario.truth);
  ASSERT_TRUE(offset.offset_m);
  const Eigen::Vector2d start_m = model::Surface(scenario.truth.surface).point_at(scenario.task.start_r1_m);
  const Eigen::Vector2d pixel(scenario.task.start_pixel_px[0], scenario.task.start_pixel_px[1]);
  const Eigen::Vector2d expected = model::CameraModel::offset_for(scenario.truth.camera, start_m, pixel);
  EXPECT_LT((*offset.offset_m - expected).cwiseAbs().maxCoeff(), 1e-12);
  // And the fitted camera sees the fitted forward kinematics of the start pose at the start pixel.
  const CameraOffsetResult nominal = camera_offset_for_fit(scenario, scenario.nominal);
  ASSERT_TRUE(nominal.offset_m);
  const auto q0 = model::ArmDynamics(scenario.truth.arm).inverse_kinematics(start_m);
  ASSERT_TRUE(q0);
  const Eigen::Vector2d seen =
      model::CameraModel(scenario.nominal.camera, *nominal.offset_m)
          .project(model::ArmDynamics(scenario.nominal.arm).tool_position_m(*q0));
  EXPECT_LT((seen - pixel).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(WeightFit, ReportCoversEveryGroupAndMatchesTheTests) {
  const Fitted& f = nominal_fit();
  ASSERT_TRUE(f.fit.weights);
  const FitReport& report = f.fit.report;
  const char* names[] = {"Jm", "J", "f", "M", "C", "g"};
  const std::string text = fit_report_text(report);
  for (std::size_t g = 0; g < report.groups.size(); ++g) {
    EXPECT_EQ(report.groups[g].name, names[g]);
    EXPECT_GT(report.groups[g].task_region.samples, 0u);
    EXPECT_LE(report.groups[g].task_region.rms, report.groups[g].task_region.max_abs);
    std::string line_start = "\n";  // (not "\n" + std::string: GCC 12 -O3 warns -Wrestrict)
    line_start += names[g];
    line_start += ' ';
    EXPECT_NE(text.find(line_start), std::string::npos) << text;
  }
  // The task-region grid's max error is close to the random samples' of the tests above.
  EXPECT_GT(report.groups[0].task_region.max_abs, 5e-3);
  EXPECT_LT(report.groups[0].task_region.max_abs, 1.2e-2);
  EXPECT_GT(report.ridge_rho, 0.0);
  EXPECT_GT(report.gram_condition, 1.0);
}

TEST(WeightFit, RejectsAGridOtherThanFortyNeurons) {
  const Scenario scenario = paper_scenario();
  AdaptiveGains gains = scenario.controller.adaptive;
  gains.rbf_grid = {8, 6};
  const FitResult fit =
      fit_initial_weights(scenario.nominal, scenario.nominal, Eigen::Vector2d::Zero(), gains);
  EXPECT_FALSE(fit.weights.has_value());
  EXPECT_NE(fit.error.find("controller.adaptive.rbf_grid"), std::string::npos) << fit.error;
  EXPECT_NE(fit.error.find("48"), std::string::npos) << fit.error;
}

TEST(WeightFit, RejectsBadOptions) {
  const Scenario scenario = paper_scenario();
  FitOptions options;
  options.ridge_relative = -1.0;
  EXPECT_FALSE(fit_initial_weights(scenario.nominal, scenario.nominal, Eigen::Vector2d::Zero(),
                                   scenario.controller.adaptive, options)
                   .weights);
  options = FitOptions{};
  options.training_grid = {5, 5};  // 25 points for 40 unknowns
  EXPECT_FALSE(fit_initial_weights(scenario.nominal, scenario.nominal, Eigen::Vector2d::Zero(),
                                   scenario.controller.adaptive, options)
                   .weights);
}

TEST(WeightFit, FittedBlobLoadsInFloatWithTheSameNetworks) {
  const Fitted& f = nominal_fit();
  ASSERT_TRUE(f.fit.weights);
  const std::vector<std::uint8_t> blob = encode_weight_blob(*f.fit.weights);
  control::NetworkWeights<float, 2, 2, kK> weights_f;
  ASSERT_EQ(control::load_weight_blob(blob.data(), blob.size(), weights_f),
            control::WeightBlobStatus::kOk);
  control::RbfLayer<float, 2, kK> rbf_f;
  const AdaptiveGains& g = f.scenario.controller.adaptive;
  rbf_f.configure(g.rbf_grid,
                  Eigen::Vector2f(static_cast<float>(g.rbf_q1_range_rad[0]), static_cast<float>(g.rbf_q2_range_rad[0])),
                  Eigen::Vector2f(static_cast<float>(g.rbf_q1_range_rad[1]), static_cast<float>(g.rbf_q2_range_rad[1])),
                  static_cast<float>(g.rbf_width));
  const Rbf rbf = rbf_from(g);
  double worst = 0.0;
  for_task_samples(9, [&](const Eigen::Vector2d& q, std::mt19937_64&) {
    const Networks n = evaluate(*f.fit.weights, rbf, q);
    Eigen::Matrix<float, kK, 1> theta_f;
    rbf_f.activations(q.cast<float>(), theta_f);
    for (int j = 0; j < 2; ++j) {
      const Eigen::Vector2f col = weights_f.w_x[static_cast<std::size_t>(j)] * theta_f;
      worst = std::max(worst, max_abs(col.cast<double>() - n.jx.col(j)));
    }
  });
  // float carries ~7 digits of ~700 px/rad: measured 2.8e-4 px/rad, far below the fit error
  // (9 px/rad); the tolerance leaves room for another libm's float exp.
  EXPECT_LT(worst, 1e-3);
  RecordProperty("max_float_double_difference_px_rad", std::to_string(worst));
}

}  // namespace
}  // namespace vforce::setup
