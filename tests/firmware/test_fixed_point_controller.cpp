// The controller instantiated in fixed point (app::FixedControllerScalar): the same law as in
// double, step for step, and every result it had to hold at the format's bound counted.
#include <gtest/gtest.h>

#include <cmath>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/control/adaptive_config_fields.hpp"
#include "vforce/control/adaptive_controller.hpp"

namespace vforce::control {
namespace {

using Fixed = app::FixedControllerScalar;
using DoubleController = AdaptiveController<double, 2, 2, 9>;
using FixedController = AdaptiveController<Fixed, 2, 2, 9>;

DoubleController::Config config() {
  DoubleController::Config c;
  c.alpha = 3.0;
  c.beta = 0.05;
  c.gamma = 3.0;
  c.kappa = 0.5;
  c.kp = Eigen::Vector2d(0.01, 0.02);
  c.kv = Eigen::Vector2d(50.0, 50.0);
  c.k1 = c.k2 = c.k3 = c.k4 = 0.001;
  c.l_d = c.l_m = c.l_x = c.l_f = 0.5;
  c.km_bar = 0.001;
  c.kf = 0.001;
  c.rbf_grid = {3, 3};
  c.rbf_lower_rad = Eigen::Vector2d(0.0, 1.5);
  c.rbf_upper_rad = Eigen::Vector2d(1.0, 2.5);
  c.rbf_width = 0.5;
  c.rotation = RotationMode::kPrinted;
  return c;
}

// A Jacobian estimate of the paper's size (hundreds of px/rad), Ĵ_m of tenths of a metre.
template <typename Scalar>
const NetworkWeights<Scalar, 2, 2, 9>& weights() {
  static const NetworkWeights<Scalar, 2, 2, 9> w = [] {
    NetworkWeights<double, 2, 2, 9> d;
    for (int k = 0; k < 9; ++k) {
      const double t = 0.1 * k;
      d.w_m[0].col(k) << 0.05 + 0.01 * t, -0.03 * t;
      d.w_m[1].col(k) << 0.02 * t, 0.06 - 0.01 * t;
      d.w_x[0].col(k) << 60.0 + t, -20.0 * t;
      d.w_x[1].col(k) << 10.0 * t, 70.0 - 2.0 * t;
      d.w_f.col(k) << 0.001 * t, -0.002 * t;
      for (int b = 0; b < 7; ++b) d.w_d.col(b * 9 + k) << 0.1 * (b + 1) - t, 0.05 * b + t;
    }
    NetworkWeights<Scalar, 2, 2, 9> out;
    for (std::size_t j = 0; j < 2; ++j) {
      out.w_m[j] = d.w_m[j].cast<Scalar>();
      out.w_x[j] = d.w_x[j].cast<Scalar>();
    }
    out.w_f = d.w_f.cast<Scalar>();
    out.w_d = d.w_d.cast<Scalar>();
    return out;
  }();
  return w;
}

template <typename Scalar>
typename AdaptiveController<Scalar, 2, 2, 9>::Input input(int k) {
  typename AdaptiveController<Scalar, 2, 2, 9>::Input in;
  const double t = 0.001 * k;
  in.t_ns = 1'000'000LL * (k + 1);
  in.dt_s = Scalar(0.001);
  in.q_rad << Scalar(0.4 + 0.1 * std::sin(t)), Scalar(2.0 - 0.05 * t);
  in.dq_rad_s << Scalar(0.1 * std::cos(t)), Scalar(-0.05);
  in.x_px << Scalar(330.0 + std::sin(3.0 * t)), Scalar(236.0 - t);
  in.xd_px << Scalar(330.0), Scalar(236.5);
  in.dxd_px_s << Scalar(5.0), Scalar(-1.0);
  in.feature_valid = true;
  in.feature_exposure_ns = in.t_ns;
  in.lambda_n = Scalar(18.0 + std::sin(7.0 * t));
  in.lambda_d_n = Scalar(20.0);
  in.normal_estimate << Scalar(0.6), Scalar(-0.8);
  return in;
}

// 2000 steps of the same inputs: the torques agree with double's to well below what tracking
// notices (the fixed-point error is its rounding, LSB 9e−13, grown by the loop's gains).
TEST(FixedPointController, StepsAsTheDoubleControllerDoes) {
  DoubleController d;
  FixedController f;
  ASSERT_EQ(d.init(config(), weights<double>()), InitStatus::kOk);
  ASSERT_EQ(f.init(config_cast<Fixed>(config()), weights<Fixed>()), InitStatus::kOk);
  double worst_nm = 0.0;
  double largest_nm = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const auto out_d = d.step(input<double>(k));
    const auto out_f = f.step(input<Fixed>(k));
    ASSERT_EQ(out_d.status, StepStatus::kOk);
    ASSERT_EQ(out_f.status, StepStatus::kOk);
    EXPECT_EQ(out_f.diagnostics.saturation_events, 0u) << "step " << k;
    for (int j = 0; j < 2; ++j) {
      worst_nm = std::fmax(worst_nm, std::fabs(static_cast<double>(out_f.tau_nm(j)) - out_d.tau_nm(j)));
      largest_nm = std::fmax(largest_nm, std::fabs(out_d.tau_nm(j)));
    }
  }
  EXPECT_GT(largest_nm, 1.0);
  EXPECT_LT(worst_nm, 1e-6) << "of torques up to " << largest_nm << " Nm";
  // The weights learned the same.
  EXPECT_NEAR(static_cast<double>(f.weights().w_f(0, 4)), d.weights().w_f(0, 4), 1e-9);
  EXPECT_NE(d.weights().w_f(0, 4), weights<double>().w_f(0, 4));
}

// An image error that drives τ beyond the format: the step reports each result held at the bound.
TEST(FixedPointController, CountsTheResultsItHeldAtTheFormatsBound) {
  FixedController f;
  ASSERT_EQ(f.init(config_cast<Fixed>(config()), weights<Fixed>()), InitStatus::kOk);
  auto in = input<Fixed>(0);
  EXPECT_EQ(f.step(in).diagnostics.saturation_events, 0u);
  in.x_px << Fixed(4.0e6), Fixed(-4.0e6);
  in.xd_px << Fixed(-4.0e6), Fixed(4.0e6);  // Δx = (8e6, −8e6) px: K_p Δx Ĵᵀ is far beyond 8.4e6
  const auto out = f.step(in);
  EXPECT_GT(out.diagnostics.saturation_events, 0u);
}

}  // namespace
}  // namespace vforce::control
