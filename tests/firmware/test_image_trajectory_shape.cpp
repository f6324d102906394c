// The desired image trajectory (ImagePathTrajectory) through its public API, in float and in
// double: the shape of the interpolant (every vertex, straight lines, the smooth curve and its
// derivatives, continuity, a decreasing path).
// Expected values come from the analytic curve the path was sampled from, or are worked out by
// hand — never from the spline's own formulas.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "image_trajectory_fixture.hpp"
#include "vforce/control/image_trajectory.hpp"

namespace vforce::control {
namespace {

using namespace testing;  // the smooth path, the bounds and the fixture: image_trajectory_fixture.hpp
TYPED_TEST_SUITE(ImageTrajectoryTest, Scalars);

// Every vertex comes back bit for bit, on the smooth path and on a rough one (pseudo-random v on
// uneven spacing, so the cubic terms are large and a vertex reached as the *end* of a segment
// polynomial would be off by rounding): the segment search must start the segment at the vertex.
TYPED_TEST(ImageTrajectoryTest, ReproducesEveryVertexExactly) {
  using S = TypeParam;
  std::vector<Vec2<S>> rough;
  std::uint32_t state = 12345U;
  double u_px = 100.0;
  for (int i = 0; i < 200; ++i) {
    state = state * 1103515245U + 12345U;  // a fixed LCG: the same path on every run
    rough.emplace_back(static_cast<S>(u_px),
                       static_cast<S>(150.0 + 0.05 * static_cast<double>((state >> 8) % 1000U)));
    u_px += 1.0 + 0.37 * (i % 3);
  }
  for (const std::vector<Vec2<S>>& points : {smooth_path<S>(), rough}) {
    ASSERT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kOk);
    typename TestFixture::Sample out;
    for (std::size_t i = 0; i < points.size(); ++i) {  // the last vertex included
      const Vec2<S>& p = points[i];
      ASSERT_EQ(this->sample_at(p.x(), S(kRatePxS), out), TrajectoryStatus::kOk) << "vertex " << i;
      EXPECT_EQ(out.x_d_px.x(), p.x()) << "vertex " << i;
      EXPECT_EQ(out.x_d_px.y(), p.y()) << "vertex " << i;
      EXPECT_EQ(out.dx_d_px_s.x(), S(kRatePxS)) << "vertex " << i;
    }
  }
  // The path's last vertex is the one no segment starts at: check it as the end of every prefix.
  for (std::size_t n = 2; n <= rough.size(); ++n) {
    ASSERT_EQ(this->traj_.load(rough.data(), n), TrajectoryStatus::kOk);
    typename TestFixture::Sample out;
    ASSERT_EQ(this->sample_at(rough[n - 1].x(), S(kRatePxS), out), TrajectoryStatus::kOk);
    EXPECT_EQ(out.x_d_px, rough[n - 1]) << "path of " << n << " points";
  }
}

// Dyadic data on uneven spacing: every operation of a correct line reproduction is exact, so the
// spline must give v = 300 − 0.75·u, ẋ_d = (rate, −0.75·rate) and ẍ_d = 0 bit for bit. A spline
// whose tangents are not exactly the common secant (e.g. one-sided ends done wrong) fails.
TYPED_TEST(ImageTrajectoryTest, StraightLineIsExactlyLinear) {
  using S = TypeParam;
  const double u_px[] = {100.0, 101.0, 103.0, 104.5, 108.0, 108.25, 112.0, 120.0};
  std::vector<Vec2<S>> points;
  for (const double u : u_px) {
    points.emplace_back(static_cast<S>(u), static_cast<S>(300.0 - 0.75 * u));
  }
  ASSERT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kOk);
  typename TestFixture::Sample out;
  for (int k = 0; k <= 160; ++k) {  // u = 100 … 120 in steps of 1/8 px
    const S u = S(100) + static_cast<S>(k) * S(0.125);
    ASSERT_EQ(this->sample_at(u, S(-4), out), TrajectoryStatus::kOk) << "u = " << u;
    EXPECT_EQ(out.x_d_px.x(), u);
    EXPECT_EQ(out.x_d_px.y(), S(300) - S(0.75) * u) << "u = " << u;
    EXPECT_EQ(out.dx_d_px_s.x(), S(-4));
    EXPECT_EQ(out.dx_d_px_s.y(), S(3)) << "u = " << u;  // −4 px/s · −0.75
    EXPECT_EQ(out.ddx_d_px_s2.y(), S(0)) << "u = " << u;
  }
}

// The same on the simulator's 0.7 px spacing, where the vertices are not representable: the line
// is reproduced to rounding. Allowance: 4 coordinate ulps in v, 4 ulps/h in the slope (the
// secants of rounded vertices); any real curvature (a wrong end tangent bends the end segment by
// ~0.06 px) is orders of magnitude above.
TYPED_TEST(ImageTrajectoryTest, StraightLineAtPixelSpacingIsLinearToRounding) {
  using S = TypeParam;
  std::vector<Vec2<S>> points;
  for (std::size_t i = 0; i < kSmoothCount; ++i) {
    const double u = kSmoothU0Px + static_cast<double>(i) * kSmoothSpacingPx;
    points.emplace_back(static_cast<S>(u), static_cast<S>(120.0 + 0.6 * u));
  }
  ASSERT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kOk);
  const double value_tol = 4.0 * ulp_px<S>();
  const double rate_tol = kRatePxS * 4.0 * ulp_px<S>() / kSmoothSpacingPx;
  typename TestFixture::Sample out;
  double worst_value_px = 0.0;
  double worst_rate_px_s = 0.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    for (int k = 0; k < 8; ++k) {
      const S u = points[i].x() + static_cast<S>(k) * (points[i + 1].x() - points[i].x()) / S(8);
      ASSERT_EQ(this->sample_at(u, S(kRatePxS), out), TrajectoryStatus::kOk);
      const double u_d = static_cast<double>(out.x_d_px.x());
      worst_value_px = std::max(
          worst_value_px, std::abs(static_cast<double>(out.x_d_px.y()) - (120.0 + 0.6 * u_d)));
      worst_rate_px_s = std::max(worst_rate_px_s,
                                 std::abs(static_cast<double>(out.dx_d_px_s.y()) - 0.6 * kRatePxS));
      EXPECT_EQ(out.dx_d_px_s.x(), S(kRatePxS));
    }
  }
  EXPECT_LE(worst_value_px, value_tol);
  EXPECT_LE(worst_rate_px_s, rate_tol);
}

TYPED_TEST(ImageTrajectoryTest, TwoPointPathIsTheSegment) {
  using S = TypeParam;
  const Vec2<S> points[] = {Vec2<S>(S(10), S(20)), Vec2<S>(S(14), S(22))};  // slope 1/2
  ASSERT_EQ(this->traj_.load(points, 2), TrajectoryStatus::kOk);
  typename TestFixture::Sample out;
  ASSERT_EQ(this->sample_at(S(11), S(2), out), TrajectoryStatus::kOk);
  EXPECT_EQ(out.x_d_px, Vec2<S>(S(11), S(20.5)));
  EXPECT_EQ(out.dx_d_px_s, Vec2<S>(S(2), S(1)));
}

// v_d, ẋ_d and ẍ_d against the analytic curve, 32 points per segment (vertices included) over all
// segments of the loaded smooth path; compared at the u the trajectory actually used (x_d's own
// u), not at the requested double.
struct SmoothErrors {
  double value_px = 0.0;
  double velocity_px_s = 0.0;
  double acceleration_px_s2 = 0.0;
};
template <typename S, typename Fixture>
SmoothErrors measure_smooth(Fixture& fixture, const std::vector<Vec2<S>>& points) {
  SmoothErrors worst;
  TrajectorySample<S> out;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    for (int k = 0; k < 32; ++k) {
      const double u0 = static_cast<double>(points[i].x());
      const double u1 = static_cast<double>(points[i + 1].x());
      const S u = static_cast<S>(u0 + (u1 - u0) * k / 32.0);
      EXPECT_EQ(fixture.sample_at(u, S(kRatePxS), out), TrajectoryStatus::kOk) << "u = " << u;
      EXPECT_EQ(out.dx_d_px_s.x(), S(kRatePxS));
      EXPECT_EQ(out.ddx_d_px_s2.x(), S(0));
      const double u_d = static_cast<double>(out.x_d_px.x());
      worst.value_px = std::max(worst.value_px,
                                std::abs(static_cast<double>(out.x_d_px.y()) - smooth_v_px(u_d)));
      worst.velocity_px_s =
          std::max(worst.velocity_px_s,
                   std::abs(static_cast<double>(out.dx_d_px_s.y()) - kRatePxS * smooth_dv_du(u_d)));
      worst.acceleration_px_s2 = std::max(worst.acceleration_px_s2,
                                          std::abs(static_cast<double>(out.ddx_d_px_s2.y()) -
                                                   kRatePxS * kRatePxS * smooth_d2v_du2_1_px(u_d)));
    }
  }
  return worst;
}

TYPED_TEST(ImageTrajectoryTest, SmoothCurveReproducedBetweenVertices) {
  using S = TypeParam;
  this->load_smooth();
  const SmoothErrors worst = measure_smooth<S>(*this, this->points_);
  ::testing::Test::RecordProperty("max_value_error_px", measured(worst.value_px));
  EXPECT_LE(worst.value_px, uniform_bounds<S>().value_px);
}

TYPED_TEST(ImageTrajectoryTest, SmoothCurveVelocityMatchesAnalyticDerivative) {
  using S = TypeParam;
  this->load_smooth();
  const SmoothErrors worst = measure_smooth<S>(*this, this->points_);
  ::testing::Test::RecordProperty("max_velocity_error_px_s", measured(worst.velocity_px_s));
  EXPECT_LE(worst.velocity_px_s, kRatePxS * uniform_bounds<S>().slope);
}

// ẍ_d = (0, rate²·v''): an extra output for feed-forward; checked so that it can be trusted.
TYPED_TEST(ImageTrajectoryTest, SmoothCurveAccelerationMatchesAnalytic) {
  using S = TypeParam;
  this->load_smooth();
  const SmoothErrors worst = measure_smooth<S>(*this, this->points_);
  ::testing::Test::RecordProperty("max_acceleration_error_px_s2",
                                  measured(worst.acceleration_px_s2));
  EXPECT_LE(worst.acceleration_px_s2, kRatePxS * kRatePxS * uniform_bounds<S>().curvature_1_px);
}

// Spacing alternating 0.5 / 0.9 px: the tangents must weight the secants by the opposite spacing
// to stay second order. Averaging the two secants instead (uniform Catmull–Rom) is off by
// |v''|·|h_r − h_l|/4 ≈ 1.9e-3 in dv/du at the crest, 15× the bound.
TYPED_TEST(ImageTrajectoryTest, SmoothCurveOnUnevenSpacing) {
  using S = TypeParam;
  const std::vector<Vec2<S>> points = smooth_path<S>(0.5, 0.9);
  ASSERT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kOk);
  const SmoothErrors worst = measure_smooth<S>(*this, points);
  const SplineBounds bounds = spline_bounds<S>(0.5, 0.9);
  ::testing::Test::RecordProperty("max_value_error_px", measured(worst.value_px));
  ::testing::Test::RecordProperty("max_velocity_error_px_s", measured(worst.velocity_px_s));
  ::testing::Test::RecordProperty("max_acceleration_error_px_s2",
                                  measured(worst.acceleration_px_s2));
  EXPECT_LE(worst.value_px, bounds.value_px);
  EXPECT_LE(worst.velocity_px_s, kRatePxS * bounds.slope);
  EXPECT_LE(worst.acceleration_px_s2, kRatePxS * kRatePxS * bounds.curvature_1_px);
}

// The outputs are derivatives of each other along the spline itself, on a coarse path (8 px
// spacing, so the cubic terms are large): central differences over ±η of v_d and of ẋ_d. On a
// cubic the difference of dv/du (a quadratic in u) is exact and that of v is off by η²·|c3|
// (≈ 1e-9 px/s here); the rest is rounding over 2η. Double: η = 1e-3 px, allow 1e-8 px/s and
// px/s². Float: η = 1/16 px; v ≈ 230 px has ulp 1.5e-5, so two ulps over 2η, times the 5 px/s
// rate, ≈ 1.2e-3 px/s: allow 2e-3 px/s; ẋ_d ≈ 4 px/s has ulp 4.8e-7, giving ≈ 4e-5 px/s²:
// allow 2e-4 px/s². The quantities themselves are ~4 px/s and ~0.5 px/s².
TYPED_TEST(ImageTrajectoryTest, DerivativesAreConsistentAlongTheSpline) {
  using S = TypeParam;
  std::vector<Vec2<S>> points;
  for (int i = 0; i <= 30; ++i) {
    const double u_px = kSmoothU0Px + 8.0 * i;
    points.emplace_back(static_cast<S>(u_px), static_cast<S>(smooth_v_px(u_px)));
  }
  ASSERT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kOk);
  const bool is_float = std::is_same_v<S, float>;
  const S eta_px = is_float ? S(0.0625) : S(1e-3);
  const double velocity_tol_px_s = is_float ? 2e-3 : 1e-8;
  const double acceleration_tol_px_s2 = is_float ? 2e-4 : 1e-8;
  typename TestFixture::Sample centre;
  typename TestFixture::Sample minus;
  typename TestFixture::Sample plus;
  double worst_velocity_px_s = 0.0;
  double worst_acceleration_px_s2 = 0.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    for (int k = 1; k < 8; ++k) {  // whole pixels strictly inside each segment
      const S u = points[i].x() + static_cast<S>(k);
      ASSERT_EQ(this->sample_at(u, S(kRatePxS), centre), TrajectoryStatus::kOk);
      ASSERT_EQ(this->sample_at(u - eta_px, S(kRatePxS), minus), TrajectoryStatus::kOk);
      ASSERT_EQ(this->sample_at(u + eta_px, S(kRatePxS), plus), TrajectoryStatus::kOk);
      const double du_px = static_cast<double>(plus.x_d_px.x() - minus.x_d_px.x());
      // d/dt = rate·d/du.
      const double velocity_fd_px_s =
          kRatePxS * static_cast<double>(plus.x_d_px.y() - minus.x_d_px.y()) / du_px;
      const double acceleration_fd_px_s2 =
          kRatePxS * static_cast<double>(plus.dx_d_px_s.y() - minus.dx_d_px_s.y()) / du_px;
      worst_velocity_px_s =
          std::max(worst_velocity_px_s,
                   std::abs(velocity_fd_px_s - static_cast<double>(centre.dx_d_px_s.y())));
      worst_acceleration_px_s2 =
          std::max(worst_acceleration_px_s2,
                   std::abs(acceleration_fd_px_s2 - static_cast<double>(centre.ddx_d_px_s2.y())));
    }
  }
  ::testing::Test::RecordProperty("max_velocity_vs_difference_px_s", measured(worst_velocity_px_s));
  ::testing::Test::RecordProperty("max_acceleration_vs_difference_px_s2",
                                  measured(worst_acceleration_px_s2));
  EXPECT_LE(worst_velocity_px_s, velocity_tol_px_s);
  EXPECT_LE(worst_acceleration_px_s2, acceleration_tol_px_s2);
}

// Left and right limits of ẋ_d at every interior vertex, taken ε either side of it. A C¹ spline
// differs only by the curve's own change over 2ε (|v''|·2ε·rate) plus rounding; piecewise-linear
// interpolation would jump by rate·h·|v''| ≈ 0.066 px/s at the crest. Double: ε = 1e-7 px, and the
// difference must stay below 1e-6 of |ẋ_d| (≥ rate = 5 px/s), i.e. 5e-6 px/s. Float: ε must
// exceed an ulp of u (6.1e-5 px), ε = 4 ulps; then s = u − u_i is itself rounded by ½ ulp, which
// moves dv/du by |v''|·½ ulp, and the polynomial adds ~2 ulps of the slope: allow 1e-4 relative
// (5e-4 px/s), still > 100× below the linear-interpolation jump.
TYPED_TEST(ImageTrajectoryTest, VelocityIsContinuousAcrossVertices) {
  using S = TypeParam;
  this->load_smooth();
  const bool is_float = std::is_same_v<S, float>;
  const S epsilon_px = is_float ? static_cast<S>(4.0 * ulp_px<S>()) : S(1e-7);
  const double tol_px_s = kRatePxS * (is_float ? 1e-4 : 1e-6);
  typename TestFixture::Sample left;
  typename TestFixture::Sample right;
  double worst_px_s = 0.0;      // the spline's discontinuity (own change subtracted)
  double worst_raw_px_s = 0.0;  // the raw left/right difference, for the record
  for (std::size_t i = 1; i + 1 < this->points_.size(); ++i) {
    const S u_i = this->points_[i].x();
    this->traj_.set_speed_profile(u_i, S(kRatePxS));
    // u_d = u_i ∓ ε: t = ∓ε/rate.
    ASSERT_EQ(this->traj_.sample(-epsilon_px / S(kRatePxS), left), TrajectoryStatus::kOk);
    ASSERT_EQ(this->traj_.sample(epsilon_px / S(kRatePxS), right), TrajectoryStatus::kOk);
    ASSERT_LT(left.x_d_px.x(), u_i);   // really on the segment before …
    ASSERT_GT(right.x_d_px.x(), u_i);  // … and after the vertex
    const double jump_px_s = std::abs(static_cast<double>(right.dx_d_px_s.y()) -
                                      static_cast<double>(left.dx_d_px_s.y()));
    // Subtract the curve's own change over the two points (≤ |v''|·Δu·rate): what is left is the
    // spline's discontinuity.
    const double own_change_px_s =
        kMaxCurvature1Px * kRatePxS * static_cast<double>(right.x_d_px.x() - left.x_d_px.x());
    worst_px_s = std::max(worst_px_s, jump_px_s - own_change_px_s);
    worst_raw_px_s = std::max(worst_raw_px_s, jump_px_s);
    EXPECT_EQ(left.dx_d_px_s.x(), right.dx_d_px_s.x());
  }
  ::testing::Test::RecordProperty("max_velocity_left_right_difference_px_s",
                                  measured(worst_raw_px_s));
  EXPECT_LE(worst_px_s, tol_px_s);
}

// The same path given from its right end: u decreasing, followed with a negative rate.
TYPED_TEST(ImageTrajectoryTest, DecreasingPathIsFollowed) {
  using S = TypeParam;
  std::vector<Vec2<S>> points = smooth_path<S>();
  std::reverse(points.begin(), points.end());
  ASSERT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kOk);
  EXPECT_EQ(this->traj_.size(), kSmoothCount);
  EXPECT_EQ(this->traj_.u_min_px(), points.back().x());
  EXPECT_EQ(this->traj_.u_max_px(), points.front().x());

  typename TestFixture::Sample out;
  for (const Vec2<S>& p : points) {
    ASSERT_EQ(this->sample_at(p.x(), S(-kRatePxS), out), TrajectoryStatus::kOk);
    EXPECT_EQ(out.x_d_px, p);
  }
  // Run the profile from the start vertex backwards in time steps of 0.05 s (0.25 px).
  const S u_start = points.front().x();
  this->traj_.set_speed_profile(u_start, S(-kRatePxS));
  double worst_value_px = 0.0;
  double worst_rate_px_s = 0.0;
  for (int k = 0; k * 0.25 <= 209.0; ++k) {
    const S t = static_cast<S>(k) * S(0.05);
    ASSERT_EQ(this->traj_.sample(t, out), TrajectoryStatus::kOk) << "t = " << t;
    EXPECT_EQ(out.dx_d_px_s.x(), S(-kRatePxS));
    const double u_d = static_cast<double>(out.x_d_px.x());
    worst_value_px =
        std::max(worst_value_px, std::abs(static_cast<double>(out.x_d_px.y()) - smooth_v_px(u_d)));
    worst_rate_px_s = std::max(worst_rate_px_s, std::abs(static_cast<double>(out.dx_d_px_s.y()) -
                                                         -kRatePxS * smooth_dv_du(u_d)));
  }
  EXPECT_LE(worst_value_px, value_tol_px<S>());
  EXPECT_LE(worst_rate_px_s, kRatePxS * slope_tol<S>());
  // Past the far end (u below the path): clamped to the last vertex given.
  ASSERT_EQ(this->traj_.sample(S(60), out), TrajectoryStatus::kBeyondPath);  // u_d ≈ 309 px
  EXPECT_EQ(out.x_d_px, points.back());
  EXPECT_TRUE(out.dx_d_px_s.isZero(S(0)));
}

}  // namespace
}  // namespace vforce::control
