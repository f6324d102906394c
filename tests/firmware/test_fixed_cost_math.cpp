// The fixed-cost exp, sin and cos (control/fixed_cost_math.hpp) against libm in long double:
// their accuracy over the domains the controller uses and beyond, the clamping at the domain's
// ends, and the quadrants of the trigonometric range reduction.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "vforce/control/fixed_cost_math.hpp"

namespace {

namespace fc = vforce::control::fixed_cost;

// Largest |f(x) − ref(x)| / |ref(x)| (relative) or |f(x) − ref(x)| (absolute) on n points of [lo, hi].
template <typename Scalar, typename F, typename Ref>
double max_error(F f, Ref ref, double lo, double hi, int n, bool relative) {
  double worst = 0.0;
  for (int i = 0; i <= n; ++i) {
    const auto x = static_cast<Scalar>(lo + (hi - lo) * i / n);
    const long double exact = ref(static_cast<long double>(x));
    const long double error = std::fabs(static_cast<long double>(f(x)) - exact);
    const double e = static_cast<double>(relative ? error / std::fabs(exact) : error);
    worst = e > worst ? e : worst;
  }
  return worst;
}

const auto kExpRef = [](long double x) { return std::exp(x); };
const auto kSinRef = [](long double x) { return std::sin(x); };
const auto kCosRef = [](long double x) { return std::cos(x); };

TEST(FixedCostMath, ExpFloatIsWithinTwoUlpOverTheActivationsRange) {
  const double e = max_error<float>([](float x) { return fc::exp(x); }, kExpRef, -80.0, 0.0, 200000, true);
  std::printf("expf on [-80, 0]: max relative error %.3g (%.2f ulp)\n", e, e / 0x1p-24);
  EXPECT_LT(e, 2 * 0x1p-24);
  EXPECT_LT(max_error<float>([](float x) { return fc::exp(x); }, kExpRef, -87.0, 88.0, 200000, true), 2 * 0x1p-24);
}

// The double tests need a reference more precise than double (x86's 80-bit or aarch64's 128-bit
// long double); on armhf long double is double.
constexpr bool kHasPreciseReference = std::numeric_limits<long double>::digits > 53;

TEST(FixedCostMath, ExpDoubleIsWithinTwoUlp) {
  if (!kHasPreciseReference) GTEST_SKIP() << "long double is double here";
  const double e = max_error<double>([](double x) { return fc::exp(x); }, kExpRef, -708.0, 709.0, 200000, true);
  std::printf("exp on [-708, 709]: max relative error %.3g (%.2f ulp)\n", e, e / 0x1p-53);
  EXPECT_LT(e, 2 * 0x1p-53);
}

TEST(FixedCostMath, SinCosFloatAreWithinAnUlpNearZeroAndAMillionthFarOut) {
  // Joint angles and the force profile's phase ω·t (20 rad after 10 s, 7200 after an hour).
  const auto s = [](float x) { return fc::sin(x); };
  const auto c = [](float x) { return fc::cos(x); };
  const double near = std::max(max_error<float>(s, kSinRef, -100.0, 100.0, 400000, false),
                               max_error<float>(c, kCosRef, -100.0, 100.0, 400000, false));
  const double far = std::max(max_error<float>(s, kSinRef, -1.2e4, 1.2e4, 400000, false),
                              max_error<float>(c, kCosRef, -1.2e4, 1.2e4, 400000, false));
  std::printf("sinf/cosf: max abs error %.3g on |x| <= 100, %.3g on |x| <= 1.2e4\n", near, far);
  EXPECT_LT(near, 1.5 * 0x1p-24);
  EXPECT_LT(far, 1e-6);
}

TEST(FixedCostMath, SinCosDoubleAreWithinAFewUlp) {
  if (!kHasPreciseReference) GTEST_SKIP() << "long double is double here";
  const auto s = [](double x) { return fc::sin(x); };
  const auto c = [](double x) { return fc::cos(x); };
  const double near = std::max(max_error<double>(s, kSinRef, -100.0, 100.0, 400000, false),
                               max_error<double>(c, kCosRef, -100.0, 100.0, 400000, false));
  const double far = std::max(max_error<double>(s, kSinRef, -1e6, 1e6, 400000, false),
                              max_error<double>(c, kCosRef, -1e6, 1e6, 400000, false));
  std::printf("sin/cos: max abs error %.3g on |x| <= 100, %.3g on |x| <= 1e6\n", near, far);
  EXPECT_LT(near, 2 * 0x1p-53);
  EXPECT_LT(far, 1e-13);
}

TEST(FixedCostMath, QuadrantsAndSignsAreRight) {
  for (int k = -8; k <= 8; ++k) {
    const double x = k * 1.5707963267948966 + 0.25;
    EXPECT_NEAR(fc::sin(x), std::sin(x), 1e-15) << k;
    EXPECT_NEAR(fc::cos(x), std::cos(x), 1e-15) << k;
    EXPECT_NEAR(fc::sin(static_cast<float>(x)), std::sin(static_cast<float>(x)), 2e-7f) << k;
  }
  EXPECT_EQ(fc::sin(0.0), 0.0);
  EXPECT_EQ(fc::cos(0.0), 1.0);
  EXPECT_EQ(fc::exp(0.0), 1.0);
  EXPECT_EQ(fc::exp(0.0f), 1.0f);
}

TEST(FixedCostMath, ArgumentsBeyondTheDomainAreClampedToFiniteResults) {
  EXPECT_EQ(fc::exp(-1000.0f), fc::exp(-87.0f));
  EXPECT_GT(fc::exp(-1000.0f), 0.0f);
  EXPECT_TRUE(std::isnormal(fc::exp(-1000.0f)));
  EXPECT_TRUE(std::isfinite(fc::exp(1000.0f)));
  EXPECT_EQ(fc::exp(1e300), fc::exp(709.0));
  EXPECT_TRUE(std::isnormal(fc::exp(-1e300)));
  EXPECT_EQ(fc::sin(1e30f), fc::sin(1.2e4f));
  EXPECT_EQ(fc::cos(-1e300), fc::cos(-1e6));
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isfinite(fc::sin(inf)));
  EXPECT_TRUE(std::isfinite(fc::exp(-inf)));
}

TEST(FixedCostMath, MinimumAndMaximumOfNumbers) {
  EXPECT_EQ(fc::minimum(1.0f, -2.0f), -2.0f);
  EXPECT_EQ(fc::maximum(1.0f, -2.0f), 1.0f);
  EXPECT_EQ(fc::minimum(-0.5, 3.0), -0.5);
  EXPECT_EQ(fc::maximum(-0.5, 3.0), 3.0);
}

}  // namespace
