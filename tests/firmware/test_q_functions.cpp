// The fixed-cost functions of Q (vforce/fixed/q_functions.hpp): sqrt exactly (correct rounding,
// checked in integers), exp and sin_cos against libm in long double over dense grids and fixed-
// seed random points of their whole domains and at their edges, exp's monotonicity, the clamps
// and what they count, and the selects (abs, minimum, maximum, negate_if). Target-portable: no
// __int128 and no GMP (128-bit values are vforce::fixed::U128, itself checked against __int128
// by test_q.cpp on the host).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#include "vforce/fixed/q_functions.hpp"

namespace {

namespace fx = vforce::fixed;
using Q40 = fx::Q23_40;
constexpr int kF = Q40::kFractionBits;

// Where long double is double (armhf) the reference itself errs by up to an ulp of double and
// the difference with a raw beyond 2^53 rounds: the bounds below add twice its epsilon,
// relative. On x86 and aarch64 (64 and 113 bits) that term is 1e−19 and below.
constexpr long double kReferenceError = 2 * std::numeric_limits<long double>::epsilon();

long double value_of(std::int64_t raw, int fraction_bits) {
  return std::ldexp(static_cast<long double>(raw), -fraction_bits);
}

// The nearest raw whose value long double holds exactly (all of them but on armhf beyond 2^53).
std::int64_t exact_argument(std::int64_t raw) {
  return static_cast<std::int64_t>(static_cast<long double>(raw));
}

// Counts the saturation events of one call.
template <typename Call>
auto counting(std::uint32_t& counted, Call call) {
  const std::uint32_t before = fx::saturation_events();
  const auto result = call();
  counted = fx::saturation_events() - before;
  return result;
}

// The largest error in LSB over many points, and how many points broke their bound.
struct ErrorTally {
  double worst = 0.0;
  double worst_argument = 0.0;
  int beyond_bound = 0;
  int points = 0;
  void add(long double error_lsb, long double bound_lsb, long double argument) {
    ++points;
    const auto e = static_cast<double>(std::fabs(error_lsb));
    if (e > worst) {
      worst = e;
      worst_argument = static_cast<double>(argument);
    }
    beyond_bound += std::fabs(error_lsb) > bound_lsb;
  }
};

// Random raws over [lo, hi], uniform.
std::vector<std::int64_t> random_raws(std::uint64_t seed, std::int64_t lo, std::int64_t hi, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::int64_t> pick(lo, hi);
  std::vector<std::int64_t> raws(static_cast<std::size_t>(n));
  for (auto& raw : raws) raw = pick(rng);
  return raws;
}
// n + 1 raws evenly over [lo, hi] (values), ends included.
std::vector<std::int64_t> grid_raws(double lo, double hi, int n) {
  std::vector<std::int64_t> raws;
  for (int i = 0; i <= n; ++i) raws.push_back(Q40(lo + (hi - lo) * i / n).raw());
  return raws;
}

// ---- sqrt ---------------------------------------------------------------------------------------

// 128-bit comparison of the halves.
bool less(fx::U128 a, fx::U128 b) {
  return a.hi < b.hi || (a.hi == b.hi && a.lo < b.lo);
}

// root is round(√(raw·2^F)) iff (2·root − 1)² ≤ 4·raw·2^F < (2·root + 1)² (no tie: the middle is
// odd).
template <int F>
bool is_rounded_root(std::int64_t raw, std::int64_t root) {
  const auto u = static_cast<std::uint64_t>(raw);
  constexpr int kShift = F + 2;  // 4·raw·2^F as 128 bits
  const fx::U128 four_n{kShift >= 64 ? u << (kShift - 64) : u >> (64 - kShift),
                        kShift >= 64 ? 0 : u << kShift};
  const auto twice = 2 * static_cast<std::uint64_t>(root);
  const fx::U128 below = root == 0 ? fx::U128{} : fx::multiply_wide(twice - 1, twice - 1);
  const fx::U128 above = fx::multiply_wide(twice + 1, twice + 1);
  return !less(four_n, below) && less(four_n, above);
}

template <int F>
void expect_sqrt_correctly_rounded(std::uint64_t seed) {
  using QF = fx::Q<std::int64_t, F>;
  std::vector<std::int64_t> raws = {0,
                                    1,
                                    2,
                                    3,
                                    4,
                                    std::numeric_limits<std::int64_t>::max(),
                                    std::numeric_limits<std::int64_t>::max() - 1,
                                    std::int64_t{1} << 62};
  std::mt19937_64 rng(seed);
  for (int i = 0; i < 200000; ++i) {
    // Every magnitude: random bits below a random width.
    raws.push_back(static_cast<std::int64_t>(rng() >> (1 + rng() % 63)));
  }
  int wrong = 0;
  std::uint32_t counted_total = 0;
  for (const std::int64_t raw : raws) {
    std::uint32_t counted = 0;
    const std::int64_t root = counting(counted, [&] { return fx::sqrt(QF::from_raw(raw)).raw(); });
    counted_total += counted;
    if (!is_rounded_root<F>(raw, root) && ++wrong <= 4)
      ADD_FAILURE() << "sqrt raw " << raw << " gave " << root;
  }
  EXPECT_EQ(wrong, 0) << "F = " << F;
  EXPECT_EQ(counted_total, 0u);
}

TEST(QSqrt, IsCorrectlyRounded) {
  expect_sqrt_correctly_rounded<kF>(31);
  expect_sqrt_correctly_rounded<33>(32);  // odd F: raw·2^F = (2·raw)·2^(F−1)
  expect_sqrt_correctly_rounded<57>(33);  // the widest allowed: the remainder's margin is least
  expect_sqrt_correctly_rounded<1>(34);
}

TEST(QSqrt, OfAPerfectSquareRawIsExact) {
  // raw = j² is (j·2^−20)² exactly in Q23_40: its root's raw is j·2^20.
  std::vector<std::int64_t> roots;
  for (std::int64_t j = 0; j <= 100000; ++j) roots.push_back(j);
  constexpr std::int64_t kLargestRoot = 3037000499;  // ⌊√(2^63 − 1)⌋
  for (std::int64_t j = kLargestRoot - 1000; j <= kLargestRoot; ++j) roots.push_back(j);
  for (const std::int64_t j : random_raws(35, 0, kLargestRoot, 100000)) roots.push_back(j);
  int wrong = 0;
  for (const std::int64_t j : roots) {
    const std::int64_t got = fx::sqrt(Q40::from_raw(j * j)).raw();
    if (got != j << (kF / 2) && ++wrong <= 4)
      ADD_FAILURE() << "sqrt of raw " << j << "² gave " << got;
  }
  EXPECT_EQ(wrong, 0);
  // And whole squares: √(n²) = n up to the format's largest.
  for (int n = 0; n <= 2896; ++n) ASSERT_EQ(fx::sqrt(Q40(n * n)), Q40(n)) << n;
  static_assert(fx::sqrt(Q40(2.25)) == Q40(1.5));  // constexpr, as Q's arithmetic
}

TEST(QSqrt, OfANegativeIsZeroAndCounted) {
  for (const std::int64_t raw : {std::int64_t{-1}, std::int64_t{-(std::int64_t{1} << kF)},
                                 std::numeric_limits<std::int64_t>::min()}) {
    std::uint32_t counted = 0;
    EXPECT_EQ(counting(counted, [&] { return fx::sqrt(Q40::from_raw(raw)); }), Q40{}) << raw;
    EXPECT_EQ(counted, 1u) << raw;
  }
}

TEST(QSqrt, ErrorAgainstLongDouble) {
  if (std::numeric_limits<long double>::digits < 64)
    GTEST_SKIP() << "raw·2^F needs a 64-bit mantissa";
  ErrorTally tally;
  for (const std::int64_t raw :
       random_raws(36, 0, std::numeric_limits<std::int64_t>::max(), 200000)) {
    const long double exact = std::sqrt(value_of(raw, kF));
    const long double got = value_of(fx::sqrt(Q40::from_raw(raw)).raw(), kF);
    // Beyond ½ LSB only by the reference's own rounding (2^−12 LSB with a 64-bit mantissa).
    tally.add((got - exact) * 0x1p40L, 0.5L + 0x1p-11L, value_of(raw, kF));
  }
  std::printf("sqrt Q23_40: max error %.6f LSB over %d points\n", tally.worst, tally.points);
  EXPECT_EQ(tally.beyond_bound, 0);
}

// ---- exp ----------------------------------------------------------------------------------------

// The header's bound: the final rounding plus 2.6e−16 relative (the degree-12 polynomial's
// truncation, 2.4e−16, and ln 2's rounding times |k| ≤ 116, 1.3e−17). Measured on x86-64 over
// the points below: 0.500057 LSB where e^x ≤ 1, 2.97e−16 relative (the rounding included) where
// e^x > 2^12. Degree 11 breaks the bound (8.6e−15 relative).
long double exp_bound_lsb(long double exact_lsb) {
  return 0.5L + (2.6e-16L + kReferenceError) * exact_lsb;
}

template <int F>
ErrorTally exp_errors(const std::vector<std::int64_t>& raws) {
  using QF = fx::Q<std::int64_t, F>;
  ErrorTally tally;
  for (const std::int64_t raw : raws) {
    const long double x = value_of(raw, F);
    const long double exact_lsb = std::ldexp(std::exp(x), F);
    const auto got = static_cast<long double>(fx::exp(QF::from_raw(raw)).raw());
    tally.add(got - exact_lsb, exp_bound_lsb(exact_lsb), x);
  }
  return tally;
}

TEST(QExp, IsWithinTheBoundOverItsDomain) {
  std::vector<std::int64_t> raws = grid_raws(-80.0, 15.0, 400000);
  for (const std::int64_t raw : random_raws(41, Q40(-80).raw(), Q40(15).raw(), 200000))
    raws.push_back(raw);
  // Around every change of k (x = (j + ½)·ln 2), where r reaches ±ln2/2: consecutive raws.
  for (int j = -116; j <= 21; ++j) {
    const std::int64_t middle = Q40((j + 0.5) * 0.6931471805599453).raw();
    for (std::int64_t d = -200; d <= 200; ++d) raws.push_back(middle + d);
  }
  for (std::int64_t d = 0; d <= 3; ++d) {  // the domain's ends from inside; the last ½ LSB; 0
    raws.push_back(Q40(15).raw() - d);
    raws.push_back(Q40(-80).raw() + d);
    for (const double x : {-28.41, 0.0, 1.0, -1.0}) raws.push_back(Q40(x).raw() + d - 1);
  }
  const ErrorTally all = exp_errors<kF>(raws);
  std::vector<std::int64_t> at_most_one;
  long double worst_relative = 0.0L;  // where e^x > 2^12 (the relative term dominates)
  for (const std::int64_t raw : raws) {
    if (raw <= 0) at_most_one.push_back(raw);
    if (value_of(raw, kF) > 12 * 0.6931471805599453L) {
      const long double exact = std::exp(value_of(raw, kF));
      const long double relative =
          std::fabs(value_of(fx::exp(Q40::from_raw(raw)).raw(), kF) - exact) / exact;
      worst_relative = relative > worst_relative ? relative : worst_relative;
    }
  }
  const ErrorTally small = exp_errors<kF>(at_most_one);
  std::printf(
      "exp Q23_40: max error %.6f LSB where e^x <= 1 (%d points), %.3g relative where e^x > 2^12; "
      "%d of %d points beyond the bound\n",
      small.worst, small.points, static_cast<double>(worst_relative), all.beyond_bound, all.points);
  EXPECT_EQ(all.beyond_bound, 0) << "worst " << all.worst << " LSB at x = " << all.worst_argument;
  EXPECT_LE(small.worst, 0.5 + 1e-3);
}

TEST(QExp, AnotherFormatIsWithinTheSameBound) {
  // F = 24: the shift after the polynomial is 16 bits longer, and k's Q16 argument is x itself.
  using Q24 = fx::Q<std::int64_t, 24>;
  std::vector<std::int64_t> raws;
  for (int i = 0; i <= 200000; ++i) raws.push_back(Q24(-80.0 + 95.0 * i / 200000).raw());
  const ErrorTally tally = exp_errors<24>(raws);
  EXPECT_EQ(tally.beyond_bound, 0)
      << "worst " << tally.worst << " LSB at x = " << tally.worst_argument;
}

TEST(QExp, IsMonotone) {
  // Consecutive raws where k changes (the polynomial's two ends meet), where results fall below
  // ½ LSB, near 0 and at the top; then a grid over the whole domain.
  std::vector<std::vector<std::int64_t>> runs;
  for (int j = -116; j <= 21; ++j) {
    const std::int64_t middle = Q40((j + 0.5) * 0.6931471805599453).raw();
    std::vector<std::int64_t> run;
    for (std::int64_t d = -2000; d <= 2000; ++d) run.push_back(middle + d);
    runs.push_back(run);
  }
  for (const double x : {-28.41, 0.0, 15.0}) {
    std::vector<std::int64_t> run;
    for (std::int64_t d = -20000; d <= 20000; ++d) run.push_back(Q40(x).raw() + d);
    runs.push_back(run);
  }
  runs.push_back(grid_raws(-80.0, 15.0, 400000));
  int decreases = 0;
  for (const auto& run : runs) {
    Q40 previous = fx::exp(Q40::from_raw(run.front()));
    for (const std::int64_t raw : run) {
      const Q40 y = fx::exp(Q40::from_raw(raw));
      if (y < previous && ++decreases <= 4) ADD_FAILURE() << "exp decreases at raw " << raw;
      previous = y;
    }
  }
  EXPECT_EQ(decreases, 0);
}

TEST(QExp, ClampsItsDomainAndCountsOnlyAboveIt) {
  std::uint32_t counted = 0;
  const Q40 top = counting(counted, [] { return fx::exp(Q40(15)); });
  EXPECT_EQ(counted, 0u);
  for (const Q40 x : {Q40(15) + Q40::lsb(), Q40(16), Q40::max()}) {
    EXPECT_EQ(counting(counted, [&] { return fx::exp(x); }), top);
    EXPECT_EQ(counted, 1u);
  }
  for (const Q40 x : {Q40(-80) - Q40::lsb(), Q40(-1000), Q40::lowest(), Q40(-29)}) {
    EXPECT_EQ(counting(counted, [&] { return fx::exp(x); }), Q40{});  // e^−29·2^40 < ½
    EXPECT_EQ(counted, 0u);
  }
  EXPECT_EQ(fx::exp(Q40{}), Q40(1));
}

// ---- sin_cos ------------------------------------------------------------------------------------

// The header's bound: the final rounding, sin's truncation (0.0224 LSB at |r| = π/4 + 2^−16),
// π/2's rounding times |k| ≤ 6366 (0.0008 LSB), and the reference's own error where long double
// is double. Measured on x86-64 over the points below: sin 0.521944 LSB, cos 0.522461 LSB (in
// the odd quadrants cos x is ∓sin r). sin to r^11 breaks it (8.1 LSB).
constexpr long double kSinCosBoundLsb = 0.5L + 0.0232L + kReferenceError * 0x1p40L;

struct SinCosTally {
  ErrorTally sin;
  ErrorTally cos;
};
SinCosTally sin_cos_errors(const std::vector<std::int64_t>& raws) {
  SinCosTally tally;
  for (const std::int64_t raw : raws) {
    const std::int64_t exact_raw = exact_argument(raw);
    const long double x = value_of(exact_raw, kF);
    const fx::SinCos<Q40> got = fx::sin_cos(Q40::from_raw(exact_raw));
    tally.sin.add(static_cast<long double>(got.sin.raw()) - std::ldexp(std::sin(x), kF),
                  kSinCosBoundLsb, x);
    tally.cos.add(static_cast<long double>(got.cos.raw()) - std::ldexp(std::cos(x), kF),
                  kSinCosBoundLsb, x);
  }
  return tally;
}

TEST(QSinCos, AreWithinTheBoundOverTheirDomain) {
  std::vector<std::int64_t> raws = grid_raws(-10.0, 10.0, 400000);
  for (const std::int64_t raw : random_raws(51, Q40(-1e4).raw(), Q40(1e4).raw(), 200000))
    raws.push_back(raw);
  for (std::int64_t d = 0; d <= 3; ++d) {  // the domain's ends, from inside
    raws.push_back(Q40(1e4).raw() - d);
    raws.push_back(Q40(-1e4).raw() + d);
  }
  // Where the quotient k changes (odd multiples of π/4: |r| is largest, the truncation too) and
  // at multiples of π/2 (quadrant changes), near and far from 0.
  std::mt19937_64 rng(52);
  for (int i = 0; i < 2000; ++i) {
    const auto m = static_cast<long double>(static_cast<std::int64_t>(rng() % 25464) - 12732);
    const long double pi_quarter = 0.785398163397448309615660845819875721L;
    const std::int64_t at = std::llround(std::ldexp(m * pi_quarter, kF));
    for (std::int64_t d = -3; d <= 3; ++d) raws.push_back(at + d);
  }
  const SinCosTally tally = sin_cos_errors(raws);
  std::printf("sin_cos Q23_40: max error sin %.6f, cos %.6f LSB over %d points\n", tally.sin.worst,
              tally.cos.worst, tally.sin.points);
  EXPECT_EQ(tally.sin.beyond_bound, 0)
      << "worst " << tally.sin.worst << " LSB at x = " << tally.sin.worst_argument;
  EXPECT_EQ(tally.cos.beyond_bound, 0)
      << "worst " << tally.cos.worst << " LSB at x = " << tally.cos.worst_argument;
}

TEST(QSinCos, QuadrantsAndSignsAreRight) {
  // At k·π/2 one of them is ±1 and the other 0, in this order of the quadrants.
  const int expected_sin[4] = {0, 1, 0, -1};
  const int expected_cos[4] = {1, 0, -1, 0};
  for (int k = -40; k <= 40; ++k) {
    const long double x = k * 1.57079632679489661923132169163975144L;
    const fx::SinCos<Q40> got = fx::sin_cos(Q40::from_raw(std::llround(std::ldexp(x, kF))));
    const int quadrant = ((k % 4) + 4) % 4;
    // x is k·π/2 within 2^−41: the exact values are within ½ LSB of these, ours within 1.
    EXPECT_LE(std::llabs(got.sin.raw() - expected_sin[quadrant] * (std::int64_t{1} << kF)), 1) << k;
    EXPECT_LE(std::llabs(got.cos.raw() - expected_cos[quadrant] * (std::int64_t{1} << kF)), 1) << k;
  }
}

TEST(QSinCos, ClampBeyondTenThousandAndCountIt) {
  std::uint32_t counted = 0;
  const fx::SinCos<Q40> top = counting(counted, [] { return fx::sin_cos(Q40(1e4)); });
  const fx::SinCos<Q40> bottom = counting(counted, [] { return fx::sin_cos(Q40(-1e4)); });
  EXPECT_EQ(counted, 0u);
  for (const Q40 x : {Q40(1e4) + Q40::lsb(), Q40(2e4), Q40::max()}) {
    const fx::SinCos<Q40> got = counting(counted, [&] { return fx::sin_cos(x); });
    EXPECT_EQ(counted, 1u);
    EXPECT_EQ(got.sin, top.sin);
    EXPECT_EQ(got.cos, top.cos);
  }
  for (const Q40 x : {Q40(-1e4) - Q40::lsb(), Q40::lowest()}) {
    const fx::SinCos<Q40> got = counting(counted, [&] { return fx::sin_cos(x); });
    EXPECT_EQ(counted, 1u);
    EXPECT_EQ(got.sin, bottom.sin);
    EXPECT_EQ(got.cos, bottom.cos);
  }
}

// ---- selects ------------------------------------------------------------------------------------

template <typename QT>
void expect_selects_right(std::uint64_t seed) {
  using Raw = typename QT::RawType;
  constexpr Raw kMax = std::numeric_limits<Raw>::max();
  constexpr Raw kMin = std::numeric_limits<Raw>::min();
  std::vector<Raw> raws = {
      0, 1, -1, kMax, kMin, static_cast<Raw>(kMax - 1), static_cast<Raw>(kMin + 1)};
  std::mt19937_64 rng(seed);
  for (int i = 0; i < 2000; ++i) raws.push_back(static_cast<Raw>(rng()));
  for (int i = 0; i < 2000; ++i)
    raws.push_back(static_cast<Raw>(static_cast<std::int64_t>(rng() % 7) - 3));
  int wrong = 0;
  const auto expect = [&wrong](bool ok, const char* what, Raw a, Raw b) {
    if (!ok && ++wrong <= 8) ADD_FAILURE() << what << " of " << a << ", " << b;
  };
  for (const Raw a : raws) {
    const QT qa = QT::from_raw(a);
    std::uint32_t counted = 0;
    // −lowest() is the one negation beyond the format: held at max(), counted once.
    const Raw negated = a == kMin ? kMax : static_cast<Raw>(-a);
    expect(counting(counted, [&] { return fx::abs(qa); }).raw() == (a < 0 ? negated : a) &&
               counted == static_cast<std::uint32_t>(a == kMin),
           "abs", a, a);
    expect(counting(counted, [&] { return fx::negate_if(qa, true); }).raw() == negated &&
               counted == static_cast<std::uint32_t>(a == kMin),
           "negate_if true", a, a);
    expect(counting(counted, [&] { return fx::negate_if(qa, false); }).raw() == a && counted == 0,
           "negate_if false", a, a);
    for (int j = 0; j < 40; ++j) {
      const Raw b = raws[static_cast<std::size_t>(rng() % raws.size())];
      const QT qb = QT::from_raw(b);
      expect(fx::minimum(qa, qb).raw() == (b < a ? b : a), "minimum", a, b);
      expect(fx::maximum(qa, qb).raw() == (a < b ? b : a), "maximum", a, b);
    }
  }
  EXPECT_EQ(wrong, 0);
}

TEST(QSelects, AbsNegateIfMinimumMaximum) {
  expect_selects_right<Q40>(61);
  expect_selects_right<fx::Q<std::int32_t, 16>>(62);
}

}  // namespace
