// The desired image trajectory (ImagePathTrajectory) in time, in float and in double: the speed
// profile along the path (start plus rate times t, laps back and forth), and beyond the path's end.
// Expected values come from the analytic curve the path was sampled from, or are worked out by
// hand — never from the spline's own formulas.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "image_trajectory_fixture.hpp"
#include "vforce/control/image_trajectory.hpp"

namespace vforce::control {
namespace {

using namespace testing;  // the smooth path, the bounds and the fixture: image_trajectory_fixture.hpp
TYPED_TEST_SUITE(ImageTrajectoryTest, Scalars);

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

}  // namespace
}  // namespace vforce::control
