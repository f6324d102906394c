// The desired image trajectory (ImagePathTrajectory) and the desired force profile (ForceProfile),
// through their public APIs, in float and in double. Expected values come from the analytic curve
// the path was sampled from, or are worked out by hand — never from the spline's own formulas.
#include "vforce/control/force_profile.hpp"
#include "vforce/control/image_trajectory.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

namespace vforce::control {
namespace {

constexpr std::size_t kCapacity = 512;

template <typename S>
using Vec2 = Eigen::Matrix<S, 2, 1>;

// ---- the smooth test path ----
// v = 200 + 30·sin(u/40) [px], 300 vertices 0.7 px apart from u = 400: like the host simulator's
// path (≈ 300 points, ≈ 0.7 px apart). u/40 runs 10 … 15.2 rad, so the path crosses a crest
// (u ≈ 439.8) and a trough (u ≈ 565.5), where the curvature is largest.
constexpr double kSmoothU0Px = 400.0;
constexpr double kSmoothSpacingPx = 0.7;
constexpr std::size_t kSmoothCount = 300;
constexpr double kSmoothAmplitudePx = 30.0;
constexpr double kSmoothLengthPx = 40.0;
// Bounds on the curve's derivatives: |v''| ≤ 30/40², |v'''| ≤ 30/40³.
constexpr double kMaxCurvature1Px = kSmoothAmplitudePx / (kSmoothLengthPx * kSmoothLengthPx);
constexpr double kMaxV3rd1Px2 = kMaxCurvature1Px / kSmoothLengthPx;

double smooth_v_px(double u_px) {
  return 200.0 + kSmoothAmplitudePx * std::sin(u_px / kSmoothLengthPx);
}
double smooth_dv_du(double u_px) {
  return kSmoothAmplitudePx / kSmoothLengthPx * std::cos(u_px / kSmoothLengthPx);
}
double smooth_d2v_du2_1_px(double u_px) {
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
constexpr double ulp_px() {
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

constexpr double kRatePxS = 5.0;  // the paper's x_d rate

// A measured error for the test report (--gtest_output=xml), with three significant digits.
std::string measured(double value) {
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
TYPED_TEST_SUITE(ImageTrajectoryTest, Scalars);

// ---- shape of the interpolant ----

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

// ---- speed profile ----

// u_d(t) = u_start + rate·t, checked at times where it is exact in float and double (dyadic t,
// integer start and rate), so any other time law (an offset, a different rate, accumulation)
// shows. Negative t is allowed: the profile simply extends backwards.
TYPED_TEST(ImageTrajectoryTest, SpeedProfileFollowsStartPlusRateTimesT) {
  using S = TypeParam;
  this->load_smooth();
  typename TestFixture::Sample out;
  this->traj_.set_speed_profile(S(520), S(5));  // the paper: x_d = 520 + 5t px
  EXPECT_EQ(this->traj_.u_start_px(), S(520));
  EXPECT_EQ(this->traj_.rate_px_s(), S(5));
  const double times_s[] = {0.0, 0.25, 1.0, 2.5, 7.75, 10.0, 12.5, -4.0, -23.5};
  for (const double t : times_s) {
    ASSERT_EQ(this->traj_.sample(static_cast<S>(t), out), TrajectoryStatus::kOk) << "t = " << t;
    EXPECT_EQ(out.x_d_px.x(), static_cast<S>(520.0 + 5.0 * t)) << "t = " << t;
    EXPECT_EQ(out.dx_d_px_s.x(), S(5)) << "t = " << t;
  }
  // A new profile takes effect at once and is independent of the earlier one.
  this->traj_.set_speed_profile(S(530), S(-2));
  ASSERT_EQ(this->traj_.sample(S(3), out), TrajectoryStatus::kOk);
  EXPECT_EQ(out.x_d_px.x(), S(524));
  EXPECT_EQ(out.dx_d_px_s.x(), S(-2));
  // A zero rate holds the point with zero velocity.
  this->traj_.set_speed_profile(S(450), S(0));
  ASSERT_EQ(this->traj_.sample(S(8), out), TrajectoryStatus::kOk);
  EXPECT_EQ(out.x_d_px.x(), S(450));
  EXPECT_TRUE(out.dx_d_px_s.isZero(S(0)));
}

// Laps: u_d = u_start + A·(1 − cos ωt), u̇_d = A·ω·sin ωt, ü_d = A·ω²·cos ωt, with the path's
// slope and curvature carried into v: ẋ_d = u̇_d·(1, dv/du), ẍ_d_v = ü_d·dv/du + u̇_d²·d²v/du².
// Checked against that formula in double (the path's dv/du and d²v/du² from the spline itself at
// u_d, the lap terms from std::cos/std::sin) at times spread over two laps, both directions.
TYPED_TEST(ImageTrajectoryTest, LapProfileGoesBackAndForthWithItsRates) {
  using S = TypeParam;
  this->load_smooth();
  typename TestFixture::Sample out;
  typename TestFixture::Sample at_u;
  constexpr double kPi = 3.14159265358979323846;
  for (const double amplitude_px : {40.0, -40.0}) {
    const double omega_rad_s = 2.0 * kPi / 12.0;
    const PathSpeedProfile<S> laps{S(500), S(0), S(amplitude_px), S(omega_rad_s)};
    const double tol_px = std::is_same_v<S, float> ? 1e-3 : 1e-9;
    for (int k = 0; k <= 48; ++k) {
      const double t_s = 0.5 * k;
      this->traj_.set_speed_profile(laps);
      ASSERT_EQ(this->traj_.sample(S(t_s), out), TrajectoryStatus::kOk) << "t = " << t_s;
      const double u_px = 500.0 + amplitude_px * (1.0 - std::cos(omega_rad_s * t_s));
      const double du_px_s = amplitude_px * omega_rad_s * std::sin(omega_rad_s * t_s);
      const double ddu_px_s2 =
          amplitude_px * omega_rad_s * omega_rad_s * std::cos(omega_rad_s * t_s);
      EXPECT_NEAR(static_cast<double>(out.x_d_px.x()), u_px, tol_px) << "t = " << t_s;
      EXPECT_NEAR(static_cast<double>(out.dx_d_px_s.x()), du_px_s, tol_px) << "t = " << t_s;
      EXPECT_NEAR(static_cast<double>(out.ddx_d_px_s2.x()), ddu_px_s2, tol_px) << "t = " << t_s;
      // The path at that u, as a unit-rate ramp sees it: v, dv/du and d²v/du².
      ASSERT_EQ(this->sample_at(out.x_d_px.x(), S(1), at_u), TrajectoryStatus::kOk);
      const double dv_du = static_cast<double>(at_u.dx_d_px_s.y());
      const double d2v_du2 = static_cast<double>(at_u.ddx_d_px_s2.y());
      EXPECT_NEAR(static_cast<double>(out.x_d_px.y()), static_cast<double>(at_u.x_d_px.y()),
                  tol_px);
      EXPECT_NEAR(static_cast<double>(out.dx_d_px_s.y()), du_px_s * dv_du, tol_px) << "t = " << t_s;
      EXPECT_NEAR(static_cast<double>(out.ddx_d_px_s2.y()),
                  ddu_px_s2 * dv_du + du_px_s * du_px_s * d2v_du2, tol_px)
          << "t = " << t_s;
    }
    // Every lap returns to the start at rest.
    this->traj_.set_speed_profile(laps);
    ASSERT_EQ(this->traj_.sample(S(24), out), TrajectoryStatus::kOk);
    EXPECT_NEAR(static_cast<double>(out.x_d_px.x()), 500.0, tol_px);
    EXPECT_NEAR(static_cast<double>(out.dx_d_px_s.x()), 0.0, tol_px);
  }
}

TYPED_TEST(ImageTrajectoryTest, SpeedProfileSurvivesReload) {
  using S = TypeParam;
  this->traj_.set_speed_profile(S(520), S(5));
  this->load_smooth();
  typename TestFixture::Sample out;
  ASSERT_EQ(this->traj_.sample(S(2), out), TrajectoryStatus::kOk);
  EXPECT_EQ(out.x_d_px.x(), S(530));
}

// ---- beyond the path ----

TYPED_TEST(ImageTrajectoryTest, BeyondPathClampsToEndPointWithZeroVelocity) {
  using S = TypeParam;
  this->load_smooth();
  const Vec2<S> first = this->points_.front();  // u = 400
  const Vec2<S> last = this->points_.back();    // u = 609.3
  typename TestFixture::Sample out;

  this->traj_.set_speed_profile(S(380), S(5));  // starts 20 px before the path
  this->prefill(out);
  EXPECT_EQ(this->traj_.sample(S(0), out), TrajectoryStatus::kBeyondPath);
  EXPECT_EQ(out.x_d_px, first);
  EXPECT_TRUE(out.dx_d_px_s.isZero(S(0)));
  EXPECT_TRUE(out.ddx_d_px_s2.isZero(S(0)));
  EXPECT_EQ(this->traj_.sample(S(4), out), TrajectoryStatus::kOk);  // u_d = 400: on the path

  this->traj_.set_speed_profile(S(600), S(5));  // runs off the far end after 1.86 s
  EXPECT_EQ(this->traj_.sample(S(1.75), out), TrajectoryStatus::kOk);
  this->prefill(out);
  EXPECT_EQ(this->traj_.sample(S(2), out), TrajectoryStatus::kBeyondPath);  // u_d = 610
  EXPECT_EQ(out.x_d_px, last);
  EXPECT_TRUE(out.dx_d_px_s.isZero(S(0)));
  EXPECT_TRUE(out.ddx_d_px_s2.isZero(S(0)));

  // Exactly on the end vertex is still on the path, with the end slope.
  ASSERT_EQ(this->sample_at(last.x(), S(5), out), TrajectoryStatus::kOk);
  EXPECT_EQ(out.x_d_px, last);
  EXPECT_NEAR(static_cast<double>(out.dx_d_px_s.y()),
              kRatePxS * smooth_dv_du(static_cast<double>(last.x())), kRatePxS * slope_tol<S>());

  // An absurd time whose u_d overflows to +inf is beyond the path, not a NaN.
  this->traj_.set_speed_profile(S(520), std::numeric_limits<S>::max());
  EXPECT_EQ(this->traj_.sample(S(10), out), TrajectoryStatus::kBeyondPath);
  EXPECT_EQ(out.x_d_px, last);
}

// ---- errors ----

TYPED_TEST(ImageTrajectoryTest, SampleBeforeLoadIsNotLoadedAndZero) {
  using S = TypeParam;
  typename TestFixture::Sample out;
  this->prefill(out);
  this->traj_.set_speed_profile(S(520), S(5));
  EXPECT_FALSE(this->traj_.is_loaded());
  EXPECT_EQ(this->traj_.size(), 0U);
  EXPECT_EQ(this->traj_.sample(S(1), out), TrajectoryStatus::kNotLoaded);
  this->expect_all_zero(out);
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsTooFewPoints) {
  using S = TypeParam;
  const Vec2<S> one[] = {Vec2<S>(S(1), S(2))};
  EXPECT_EQ(this->traj_.load(one, 0), TrajectoryStatus::kTooFewPoints);
  EXPECT_EQ(this->traj_.load(one, 1), TrajectoryStatus::kTooFewPoints);
  EXPECT_EQ(this->traj_.load(nullptr, 5), TrajectoryStatus::kTooFewPoints);
  EXPECT_FALSE(this->traj_.is_loaded());
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsTooManyPointsAndAcceptsExactlyCapacity) {
  using S = TypeParam;
  std::vector<Vec2<S>> points;
  for (std::size_t i = 0; i <= kCapacity; ++i) {
    points.emplace_back(static_cast<S>(i), S(0));
  }
  EXPECT_EQ(this->traj_.load(points.data(), kCapacity + 1), TrajectoryStatus::kTooManyPoints);
  EXPECT_FALSE(this->traj_.is_loaded());
  EXPECT_EQ(this->traj_.load(points.data(), kCapacity), TrajectoryStatus::kOk);
  EXPECT_EQ(this->traj_.size(), kCapacity);
  EXPECT_EQ(this->traj_.u_max_px(), static_cast<S>(kCapacity - 1));
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsNonFinitePoints) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const std::vector<Vec2<S>> good = smooth_path<S>();
  struct Case {
    std::size_t index;
    int axis;
    S value;
  };
  const Case cases[] = {{0, 0, -inf}, {150, 0, nan}, {150, 1, nan}, {kSmoothCount - 1, 1, inf}};
  for (const Case& c : cases) {
    std::vector<Vec2<S>> points = good;
    points[c.index](c.axis) = c.value;
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNonFinite)
        << "point " << c.index << " axis " << c.axis;
    EXPECT_FALSE(this->traj_.is_loaded());
  }
  // Finite coordinates whose difference overflows (v jumps by more than the largest Scalar).
  const S big = std::numeric_limits<S>::max();
  const Vec2<S> overflowing[] = {Vec2<S>(S(0), -big), Vec2<S>(S(1), big), Vec2<S>(S(2), S(0))};
  EXPECT_EQ(this->traj_.load(overflowing, 3), TrajectoryStatus::kNonFinite);
  EXPECT_FALSE(this->traj_.is_loaded());
  EXPECT_EQ(this->traj_.load(overflowing, 2), TrajectoryStatus::kNonFinite);  // 2-point path
  EXPECT_FALSE(this->traj_.is_loaded());
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsNonMonotonicU) {
  using S = TypeParam;
  const std::vector<Vec2<S>> good = smooth_path<S>();
  {
    std::vector<Vec2<S>> points = good;  // a repeated u in the middle
    points[100].x() = points[99].x();
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNotMonotonic);
  }
  {
    std::vector<Vec2<S>> points = good;  // the first two share u: no direction at all
    points[1].x() = points[0].x();
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNotMonotonic);
  }
  {
    std::vector<Vec2<S>> points = good;  // the path turns back in u at its end
    points.back().x() = points[kSmoothCount - 3].x();
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNotMonotonic);
  }
  {
    const Vec2<S> zigzag[] = {Vec2<S>(S(10), S(0)), Vec2<S>(S(9), S(1)), Vec2<S>(S(11), S(2))};
    EXPECT_EQ(this->traj_.load(zigzag, 3), TrajectoryStatus::kNotMonotonic);
  }
  EXPECT_FALSE(this->traj_.is_loaded());
}

TYPED_TEST(ImageTrajectoryTest, FailedLoadDiscardsThePreviousPath) {
  using S = TypeParam;
  this->load_smooth();
  ASSERT_TRUE(this->traj_.is_loaded());
  const Vec2<S> bad[] = {Vec2<S>(S(1), S(0)), Vec2<S>(S(1), S(1))};
  EXPECT_EQ(this->traj_.load(bad, 2), TrajectoryStatus::kNotMonotonic);
  EXPECT_FALSE(this->traj_.is_loaded());
  typename TestFixture::Sample out;
  this->prefill(out);
  EXPECT_EQ(this->sample_at(S(500), S(5), out), TrajectoryStatus::kNotLoaded);
  this->expect_all_zero(out);
}

TYPED_TEST(ImageTrajectoryTest, SampleRejectsNonFiniteTimeAndProfile) {
  using S = TypeParam;
  this->load_smooth();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  typename TestFixture::Sample out;
  this->traj_.set_speed_profile(S(520), S(5));
  for (const S t : {nan, inf, -inf}) {
    this->prefill(out);
    EXPECT_EQ(this->traj_.sample(t, out), TrajectoryStatus::kNonFinite) << "t = " << t;
    this->expect_all_zero(out);
  }
  for (const Vec2<S>& profile : {Vec2<S>(nan, S(5)), Vec2<S>(S(520), inf), Vec2<S>(inf, S(0))}) {
    this->traj_.set_speed_profile(profile.x(), profile.y());
    this->prefill(out);
    EXPECT_EQ(this->traj_.sample(S(0), out), TrajectoryStatus::kNonFinite) << profile.transpose();
    this->expect_all_zero(out);
  }
}

TEST(TrajectoryStatusTest, EveryStatusHasAName) {
  for (const TrajectoryStatus s :
       {TrajectoryStatus::kOk, TrajectoryStatus::kNotLoaded, TrajectoryStatus::kTooFewPoints,
        TrajectoryStatus::kTooManyPoints, TrajectoryStatus::kNonFinite,
        TrajectoryStatus::kNotMonotonic, TrajectoryStatus::kBeyondPath}) {
    EXPECT_STRNE(status_name(s), "unknown");
  }
}

// ---- ForceProfile ----

// Values of sin/cos at the hand-picked phases are exact to ½ ulp in the library; what remains is
// the rounding of ω·t (for t = π/4 in float: ½ ulp of π/2 ≈ 6e-8 rad, times amplitude·ω = 10 N/s
// … 10·2 for the rate) and of the final sum (½ ulp of 25 N = 1e-6 N in float). Allow 1e-5 N,
// 2e-5 N/s in float; in double the same terms are ~1e-14: allow 1e-12.
template <typename S>
constexpr double force_tol_n() {
  return std::is_same_v<S, float> ? 1e-5 : 1e-12;
}
template <typename S>
constexpr double force_rate_tol_n_s() {
  return std::is_same_v<S, float> ? 2e-5 : 1e-12;
}

template <typename S>
class ForceProfileTest : public ::testing::Test {};
TYPED_TEST_SUITE(ForceProfileTest, Scalars);

TYPED_TEST(ForceProfileTest, PaperProfileMatchesHandComputedValues) {
  using S = TypeParam;
  const ForceProfile<S> profile(S(20), S(5), S(2));  // 20 + 5·sin 2t N
  ASSERT_EQ(profile.validate(), ForceProfileStatus::kOk);
  constexpr double pi = std::numbers::pi;
  struct Point {
    double t_s, lambda_n, dlambda_n_s;
  };
  // λ = 20 + 5·sin 2t, dλ/dt = 10·cos 2t. t = 1: sin 2 = 0.9092974268256817,
  // cos 2 = −0.4161468365471424.
  const Point points[] = {
      {0.0, 20.0, 10.0},
      {pi / 4.0, 25.0, 0.0},
      {pi / 2.0, 20.0, -10.0},
      {3.0 * pi / 4.0, 15.0, 0.0},
      {1.0, 24.546487134128409, -4.161468365471424},
      {-pi / 4.0, 15.0, 0.0},
  };
  for (const Point& p : points) {
    DesiredForce<S> out;
    ASSERT_EQ(profile.sample(static_cast<S>(p.t_s), out), ForceProfileStatus::kOk);
    EXPECT_NEAR(static_cast<double>(out.lambda_d_n), p.lambda_n, force_tol_n<S>())
        << "t = " << p.t_s;
    EXPECT_NEAR(static_cast<double>(out.dlambda_d_n_s), p.dlambda_n_s, force_rate_tol_n_s<S>())
        << "t = " << p.t_s;
  }
}

// A second, non-paper profile so that the three parameters cannot be confused with each other:
// 7 + 3·sin(0.5t): at t = π, λ = 10, dλ/dt = 1.5·cos(π/2) = 0; at t = 2π, λ = 7, dλ/dt = −1.5.
TYPED_TEST(ForceProfileTest, ParametersEnterWhereTheyShould) {
  using S = TypeParam;
  const ForceProfile<S> profile(S(7), S(3), S(0.5));
  EXPECT_EQ(profile.offset_n(), S(7));
  EXPECT_EQ(profile.amplitude_n(), S(3));
  EXPECT_EQ(profile.omega_rad_s(), S(0.5));
  DesiredForce<S> out;
  ASSERT_EQ(profile.sample(static_cast<S>(std::numbers::pi), out), ForceProfileStatus::kOk);
  EXPECT_NEAR(static_cast<double>(out.lambda_d_n), 10.0, force_tol_n<S>());
  EXPECT_NEAR(static_cast<double>(out.dlambda_d_n_s), 0.0, force_rate_tol_n_s<S>());
  ASSERT_EQ(profile.sample(static_cast<S>(2.0 * std::numbers::pi), out), ForceProfileStatus::kOk);
  EXPECT_NEAR(static_cast<double>(out.lambda_d_n), 7.0, force_tol_n<S>());
  EXPECT_NEAR(static_cast<double>(out.dlambda_d_n_s), -1.5, force_rate_tol_n_s<S>());
}

TYPED_TEST(ForceProfileTest, ConstantProfileHasZeroRate) {
  using S = TypeParam;
  for (const ForceProfile<S>& profile :
       {ForceProfile<S>(S(12), S(0), S(2)), ForceProfile<S>(S(12), S(5), S(0))}) {
    ASSERT_EQ(profile.validate(), ForceProfileStatus::kOk);
    for (const S t : {S(0), S(0.3), S(7), S(-2)}) {
      DesiredForce<S> out;
      ASSERT_EQ(profile.sample(t, out), ForceProfileStatus::kOk);
      EXPECT_EQ(out.lambda_d_n, S(12)) << "t = " << t;
      EXPECT_EQ(out.dlambda_d_n_s, S(0)) << "t = " << t;
    }
  }
}

TYPED_TEST(ForceProfileTest, ValidateAcceptsNonNegativeProfiles) {
  using S = TypeParam;
  EXPECT_EQ(ForceProfile<S>().validate(), ForceProfileStatus::kOk);  // λ_d ≡ 0
  EXPECT_EQ(ForceProfile<S>(S(20), S(5), S(2)).validate(), ForceProfileStatus::kOk);
  EXPECT_EQ(ForceProfile<S>(S(5), S(5), S(2)).validate(), ForceProfileStatus::kOk);  // grazes 0
}

TYPED_TEST(ForceProfileTest, ValidateRejectsAProfileThatPulls) {
  using S = TypeParam;
  EXPECT_EQ(ForceProfile<S>(S(4.5), S(5), S(2)).validate(), ForceProfileStatus::kPulls);
  EXPECT_EQ(ForceProfile<S>(S(0), S(1), S(0)).validate(), ForceProfileStatus::kPulls);
}

TYPED_TEST(ForceProfileTest, ValidateRejectsNegativeParameters) {
  using S = TypeParam;
  EXPECT_EQ(ForceProfile<S>(S(-1), S(0), S(2)).validate(), ForceProfileStatus::kNegativeParameter);
  EXPECT_EQ(ForceProfile<S>(S(20), S(-5), S(2)).validate(), ForceProfileStatus::kNegativeParameter);
  EXPECT_EQ(ForceProfile<S>(S(20), S(5), S(-2)).validate(), ForceProfileStatus::kNegativeParameter);
}

TYPED_TEST(ForceProfileTest, ValidateRejectsNonFiniteParameters) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const S big = std::numeric_limits<S>::max();
  const ForceProfile<S> cases[] = {
      {nan, S(5), S(2)},
      {S(20), nan, S(2)},
      {S(20), S(5), nan},
      {inf, S(5), S(2)},
      {S(20), inf, S(2)},
      {S(20), S(5), inf},
      {-inf, S(5), S(2)},
      {big, big, S(0)},                 // peak force offset + amplitude overflows
      {big / S(4), big / S(8), S(16)},  // peak rate amplitude·ω = 2·max overflows
  };
  for (const ForceProfile<S>& profile : cases) {
    EXPECT_EQ(profile.validate(), ForceProfileStatus::kNonFinite)
        << profile.offset_n() << " " << profile.amplitude_n() << " " << profile.omega_rad_s();
  }
}

TYPED_TEST(ForceProfileTest, SampleOfInvalidProfileOrTimeIsZero) {
  using S = TypeParam;
  DesiredForce<S> out{S(7), S(7)};
  EXPECT_EQ(ForceProfile<S>(S(4), S(5), S(2)).sample(S(1), out), ForceProfileStatus::kPulls);
  EXPECT_EQ(out.lambda_d_n, S(0));
  EXPECT_EQ(out.dlambda_d_n_s, S(0));

  const ForceProfile<S> paper(S(20), S(5), S(2));
  for (const S t : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                    std::numeric_limits<S>::max()}) {  // max: ω·t overflows
    out = DesiredForce<S>{S(7), S(7)};
    EXPECT_EQ(paper.sample(t, out), ForceProfileStatus::kNonFinite) << "t = " << t;
    EXPECT_EQ(out.lambda_d_n, S(0));
    EXPECT_EQ(out.dlambda_d_n_s, S(0));
  }
}

TEST(ForceProfileStatusTest, EveryStatusHasAName) {
  for (const ForceProfileStatus s :
       {ForceProfileStatus::kOk, ForceProfileStatus::kNonFinite,
        ForceProfileStatus::kNegativeParameter, ForceProfileStatus::kPulls}) {
    EXPECT_STRNE(status_name(s), "unknown");
  }
}

}  // namespace
}  // namespace vforce::control
