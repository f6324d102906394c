// The desired image trajectory's tests (ImagePathTrajectory, vforce/control/image_trajectory.hpp):
// the smooth test path sampled from an analytic curve, the spline's error bounds on it, and the
// fixture, for float and double.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "vforce/control/image_trajectory.hpp"

namespace vforce::control::testing {

inline constexpr std::size_t kCapacity = 512;

template <typename S>
using Vec2 = Eigen::Matrix<S, 2, 1>;

// ---- the smooth test path ----
// v = 200 + 30·sin(u/40) [px], 300 vertices 0.7 px apart from u = 400: like the host simulator's
// path (≈ 300 points, ≈ 0.7 px apart). u/40 runs 10 … 15.2 rad, so the path crosses a crest
// (u ≈ 439.8) and a trough (u ≈ 565.5), where the curvature is largest.
inline constexpr double kSmoothU0Px = 400.0;
inline constexpr double kSmoothSpacingPx = 0.7;
inline constexpr std::size_t kSmoothCount = 300;
inline constexpr double kSmoothAmplitudePx = 30.0;
inline constexpr double kSmoothLengthPx = 40.0;
// Bounds on the curve's derivatives: |v''| ≤ 30/40², |v'''| ≤ 30/40³.
inline constexpr double kMaxCurvature1Px = kSmoothAmplitudePx / (kSmoothLengthPx * kSmoothLengthPx);
inline constexpr double kMaxV3rd1Px2 = kMaxCurvature1Px / kSmoothLengthPx;

inline double smooth_v_px(double u_px) {
  return 200.0 + kSmoothAmplitudePx * std::sin(u_px / kSmoothLengthPx);
}
inline double smooth_dv_du(double u_px) {
  return kSmoothAmplitudePx / kSmoothLengthPx * std::cos(u_px / kSmoothLengthPx);
}
inline double smooth_d2v_du2_1_px(double u_px) {
  return -kMaxCurvature1Px * std::sin(u_px / kSmoothLengthPx);
}

// Vertices computed in double and rounded once to S (as a float controller would receive them).
// Spacing alternates h_even, h_odd (uneven spacing like the simulator's 0.74 … 0.81 px).
template <typename S>
std::vector<Vec2<S>> smooth_path(double h_even_px = kSmoothSpacingPx,
                                 double h_odd_px = kSmoothSpacingPx) {
  std::vector<Vec2<S>> points;
  double u_px = kSmoothU0Px;
  for (std::size_t i = 0; i < kSmoothCount; ++i) {
    points.emplace_back(static_cast<S>(u_px), static_cast<S>(smooth_v_px(u_px)));
    u_px += i % 2 == 0 ? h_even_px : h_odd_px;
  }
  return points;
}

// ---- tolerances ----
// Every coordinate in these tests is below 1024 px, so one ulp of a coordinate is at most
// 512·ε (6.1e-5 px in float, 1.1e-13 px in double): the unit of every rounding allowance below.
template <typename S>
inline constexpr double ulp_px() {
  return 512.0 * static_cast<double>(std::numeric_limits<S>::epsilon());
}

// Error bounds of the spline on the smooth path, from the curve's |v'''| ≤ f3 = 30/40³ and
// |v''''| ≤ f4 = 30/40⁴ and the spacing (h_min … h_max); a test fails if one is exceeded.
//  Tangents: the three-point slope at an interior vertex is off by h_l·h_r/6·f3, the one-sided
//  end slope by h₀(h₀ + h₁)/6·f3; both ≤ e = h_max²/3·f3 (7.7e-5 at h = 0.7).
//  v:       tangent errors e₀, e₁ enter through h·(t(1−t)²·e₀ − t²(1−t)·e₁) ≤ h·e/4, plus the
//           exact-slope Hermite error h⁴/384·f4: ≤ 1.34e-5 px at h = 0.7.
//  dv/du:   |H₁₀'| + |H₁₁'| ≤ 1 on a segment, so ≤ e + the exact-slope error (≤ h³/24·f4).
//  d²v/du²: |H₁₀''| + |H₁₁''| ≤ 6/h, so ≤ 6e/h_min + h²/12·f4. The C¹ spline's curvature is
//           piecewise linear and jumps at vertices: a feed-forward value, not an exact one.
// Rounding, added per type: the vertices are rounded to S (½ ulp in v, and |v'| ≤ 0.75 times
// ½ ulp in u) and the evaluation adds a few ulps: one coordinate ulp in v. Secants divide such
// errors by h, and the cubic's derivative combines up to four of them: 4 ulps/h_min in dv/du;
// another division by h and the 6·s·c3 term: 12 ulps/h_min² in d²v/du².
struct SplineBounds {
  double value_px;
  double slope;
  double curvature_1_px;
};
template <typename S>
SplineBounds spline_bounds(double h_min_px, double h_max_px) {
  const double tangent_error = h_max_px * h_max_px / 3.0 * kMaxV3rd1Px2;
  const double v4_1_px3 = kMaxV3rd1Px2 / kSmoothLengthPx;
  const double ulp = ulp_px<S>();
  return {
      h_max_px * tangent_error / 4.0 + std::pow(h_max_px, 4) / 384.0 * v4_1_px3 + ulp,
      tangent_error + std::pow(h_max_px, 3) / 24.0 * v4_1_px3 + 4.0 * ulp / h_min_px,
      6.0 * tangent_error / h_min_px + h_max_px * h_max_px / 12.0 * v4_1_px3 +
          12.0 * ulp / (h_min_px * h_min_px),
  };
}
template <typename S>
SplineBounds uniform_bounds() {
  return spline_bounds<S>(kSmoothSpacingPx, kSmoothSpacingPx);
}
template <typename S>
double value_tol_px() {
  return uniform_bounds<S>().value_px;
}
template <typename S>
double slope_tol() {
  return uniform_bounds<S>().slope;
}

inline constexpr double kRatePxS = 5.0;  // the paper's x_d rate

// A measured error for the test report (--gtest_output=xml), with three significant digits.
inline std::string measured(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

template <typename S>
class ImageTrajectoryTest : public ::testing::Test {
 public:  // the helpers below are also used by free functions
  using Trajectory = ImagePathTrajectory<S, kCapacity>;
  using Sample = TrajectorySample<S>;

  void load_smooth() {
    points_ = smooth_path<S>();
    ASSERT_EQ(traj_.load(points_.data(), points_.size()), TrajectoryStatus::kOk);
  }

  // Sample at u_d = u_px by running the profile u_start = u_px at t = 0 (exact: no time rounding).
  TrajectoryStatus sample_at(S u_px, S rate_px_s, Sample& out) {
    traj_.set_speed_profile(u_px, rate_px_s);
    return traj_.sample(S(0), out);
  }

  static void prefill(Sample& out) {
    out.x_d_px.setConstant(S(7));
    out.dx_d_px_s.setConstant(S(7));
    out.ddx_d_px_s2.setConstant(S(7));
  }
  static void expect_all_zero(const Sample& out) {
    EXPECT_TRUE(out.x_d_px.isZero(S(0))) << out.x_d_px.transpose();
    EXPECT_TRUE(out.dx_d_px_s.isZero(S(0))) << out.dx_d_px_s.transpose();
    EXPECT_TRUE(out.ddx_d_px_s2.isZero(S(0))) << out.ddx_d_px_s2.transpose();
  }

  Trajectory traj_;
  std::vector<Vec2<S>> points_;
};

using Scalars = ::testing::Types<float, double>;

}  // namespace vforce::control::testing
