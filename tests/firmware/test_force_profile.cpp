// The desired force profile (ForceProfile, vforce/control/force_profile.hpp) through its public API,
// in float and in double, against hand-computed values; validation and its errors.
#include "vforce/control/force_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

namespace vforce::control {
namespace {

using Scalars = ::testing::Types<float, double>;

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
