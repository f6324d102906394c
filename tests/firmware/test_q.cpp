// Q<Raw, F> (vforce/fixed/q.hpp) and its double-width integer steps (vforce/fixed/wide_int.hpp)
// against exact arithmetic: GMP's rationals for Q's operations, the host's unsigned __int128 for
// the 128-bit steps. Every result is compared bit for bit with the exact value rounded by Q's
// rule (to nearest, ties towards +∞) and held at the format's bounds, and the saturation counter
// must move by exactly one where the exact value lies beyond them and stay put everywhere else.
// Operands: the edges (bounds, ±1 LSB, exact ties, values that round onto a bound) and 200k
// pseudo-random ones per operation and format from fixed seeds. Host only: GMP and __int128.
#include <gmpxx.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "vforce/fixed/q.hpp"
#include "vforce/fixed/wide_int.hpp"

namespace {

namespace fx = vforce::fixed;

__extension__ using HostU128 = unsigned __int128;  // __extension__: -Wpedantic knows no __int128
__extension__ using HostI128 = __int128;

// mpz_class takes long: an int64_t fits only where long has 64 bits (the LP64 host).
static_assert(sizeof(long) == 8 && sizeof(unsigned long) == 8);

// Under AddressSanitizer (preset debug) each of GMP's temporaries costs a checked allocation,
// and the suite runs 100 times slower: there a tenth of the operands, from the same generators,
// looks for undefined behaviour and bad memory; the release build checks all of them.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kRandomCases = 20000;
#else
constexpr int kRandomCases = 200000;
#endif

mpz_class big(std::int64_t v) {
  return mpz_class(static_cast<long>(v));
}
mpz_class power_of_two(int bits) {
  mpz_class p;
  mpz_ui_pow_ui(p.get_mpz_t(), 2, static_cast<unsigned long>(bits));
  return p;
}

// floor(v / 2^bits)
mpz_class shifted_down(const mpz_class& v, int bits) {
  mpz_class out;
  mpz_fdiv_q_2exp(out.get_mpz_t(), v.get_mpz_t(), static_cast<mp_bitcnt_t>(bits));
  return out;
}

// floor(v + ½): Q's rounding of an exact value, as floor((2·num + den) / (2·den)) (den > 0).
mpz_class round_ties_up(const mpq_class& v) {
  const mpz_class numerator = 2 * v.get_num() + v.get_den();
  const mpz_class denominator = 2 * v.get_den();
  mpz_class floor;
  mpz_fdiv_q(floor.get_mpz_t(), numerator.get_mpz_t(), denominator.get_mpz_t());
  return floor;
}

template <typename Raw>
bool fits(const mpz_class& v) {  // compared with longs: no temporaries
  return v >= static_cast<long>(std::numeric_limits<Raw>::min()) &&
         v <= static_cast<long>(std::numeric_limits<Raw>::max());
}

// What a Q operation must return for an exact result `lsbs` (in units of the format's LSB): the
// raw it rounds to, held at the bounds, and whether that held it (so counted a saturation).
template <typename Raw>
struct Expected {
  Raw raw;
  bool saturated;
};
template <typename Raw>
Expected<Raw> expected(const mpq_class& lsbs) {
  const mpz_class rounded = round_ties_up(lsbs);
  if (rounded > static_cast<long>(std::numeric_limits<Raw>::max()))
    return {std::numeric_limits<Raw>::max(), true};
  if (rounded < static_cast<long>(std::numeric_limits<Raw>::min()))
    return {std::numeric_limits<Raw>::min(), true};
  return {static_cast<Raw>(rounded.get_si()), false};
}

// Mismatches are counted, and the first few described: one failure per operation, not 200k.
class Mismatches {
 public:
  template <typename Raw>
  void check(Raw got, std::uint32_t counted, const Expected<Raw>& want, const std::string& what) {
    ++checked_;
    if (got == want.raw && counted == static_cast<std::uint32_t>(want.saturated)) return;
    ++count_;
    if (count_ <= 8) {
      std::ostringstream line;
      line << what << ": raw " << static_cast<std::int64_t>(got) << " counted " << counted
           << ", expected raw " << static_cast<std::int64_t>(want.raw) << " counted "
           << want.saturated << "\n";
      shown_ += line.str();
    }
  }
  [[nodiscard]] int count() const { return count_; }
  [[nodiscard]] int checked() const { return checked_; }
  [[nodiscard]] const std::string& shown() const { return shown_; }

 private:
  int count_ = 0;
  int checked_ = 0;
  std::string shown_;
};

// The saturation events that `operation` counted, and its result.
template <typename T, typename Operation>
T counting(std::uint32_t& counted, Operation operation) {
  const std::uint32_t before = fx::saturation_events();
  const T result = operation();
  counted = fx::saturation_events() - before;
  return result;
}

// Raw operands that reach every region: any bit pattern, magnitudes of every width (so products
// and quotients land inside, beyond and at the format's edges), the bounds and their neighbours,
// and the neighbourhood of one.
template <typename Raw, int F>
Raw random_raw(std::mt19937_64& rng) {
  using U = std::make_unsigned_t<Raw>;
  constexpr int kBits = std::numeric_limits<U>::digits;
  const std::uint64_t form = rng() % 8;
  const std::uint64_t bits = rng();
  const auto small = static_cast<Raw>(rng() % 5);
  switch (form) {
    case 0:
    case 1:
      return static_cast<Raw>(static_cast<U>(bits));
    case 6:
      return (rng() & 1) ? static_cast<Raw>(std::numeric_limits<Raw>::max() - small)
                         : static_cast<Raw>(std::numeric_limits<Raw>::min() + small);
    case 7: {
      const Raw one = static_cast<Raw>(Raw{1} << F);
      return (rng() & 1) ? static_cast<Raw>(one + small - 2) : static_cast<Raw>(small - 2 - one);
    }
    default: {
      const int width = 1 + static_cast<int>(rng() % (kBits - 1));  // 1 … kBits − 1 magnitude bits
      const auto magnitude = static_cast<Raw>(bits >> (64 - width));
      return (rng() & 1) ? static_cast<Raw>(-magnitude) : magnitude;
    }
  }
}

template <typename Raw>
std::vector<Raw> edge_raws() {
  constexpr Raw kMax = std::numeric_limits<Raw>::max();
  constexpr Raw kMin = std::numeric_limits<Raw>::min();
  return {0,
          1,
          -1,
          2,
          -2,
          3,
          -3,
          kMax,
          static_cast<Raw>(kMax - 1),
          kMin,
          static_cast<Raw>(kMin + 1),
          static_cast<Raw>(kMax / 2),
          static_cast<Raw>(kMin / 2),
          static_cast<Raw>(kMax / 2 + 1),
          static_cast<Raw>(kMin / 2 - 1)};
}

template <typename QT>
class QArithmetic : public ::testing::Test {};
using Formats = ::testing::Types<fx::Q<std::int32_t, 30>, fx::Q<std::int32_t, 16>,
                                 fx::Q<std::int64_t, 40>, fx::Q<std::int64_t, 20>>;
TYPED_TEST_SUITE(QArithmetic, Formats);

// ---- conversion from double ------------------------------------------------------------------

template <typename QT>
void check_from_double(Mismatches& m, double value) {
  using Raw = typename QT::RawType;
  std::uint32_t counted = 0;
  const Raw got = counting<Raw>(counted, [&] { return QT(value).raw(); });
  Expected<Raw> want{0, true};  // NaN: 0, counted
  if (std::isinf(value)) {
    want = {value > 0 ? std::numeric_limits<Raw>::max() : std::numeric_limits<Raw>::min(), true};
  } else if (!std::isnan(value)) {
    mpq_class lsbs(value);  // exact: every double is a dyadic rational
    mpq_mul_2exp(lsbs.get_mpq_t(), lsbs.get_mpq_t(), QT::kFractionBits);
    want = expected<Raw>(lsbs);
  }
  std::ostringstream what;
  what.precision(17);
  what << "Q(" << value << ")";
  m.check(got, counted, want, what.str());
}

TYPED_TEST(QArithmetic, FromDoubleRoundsTiesUpAndSaturates) {
  using QT = TypeParam;
  using Raw = typename QT::RawType;
  constexpr int F = QT::kFractionBits;
  const double lsb = std::ldexp(1.0, -F);
  Mismatches m;
  std::vector<double> values = {0.0,
                                -0.0,
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::denorm_min(),
                                -std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::min(),
                                static_cast<double>(QT::max()),
                                static_cast<double>(QT::lowest())};
  // Every raw edge, and the ties half an LSB either side of it with their double neighbours: a
  // tie rounds up, the double just below it down.
  for (const Raw raw : edge_raws<Raw>()) {
    const double at = static_cast<double>(raw) * lsb;
    for (const double centre : {at, at + 0.5 * lsb, at - 0.5 * lsb}) {
      values.push_back(centre);
      values.push_back(std::nextafter(centre, std::numeric_limits<double>::infinity()));
      values.push_back(std::nextafter(centre, -std::numeric_limits<double>::infinity()));
    }
  }
  // Just below half an LSB (0.5 − 2^−54 LSB): adding ½ to it in double rounds to 1.
  values.push_back(std::nextafter(0.5, 0.0) * lsb);
  values.push_back(-std::nextafter(0.5, 1.0) * lsb);
  // Odd integers of LSBs in [2^52, 2^53): adding ½ to them in double is a tie that rounds to even.
  if constexpr (std::numeric_limits<Raw>::digits > 53) {
    for (const double lsbs : {0x1p52 + 1.0, 0x1p52 + 3.0, 0x1p53 - 1.0, 0x1p52 + 12345.0 * 2 + 1}) {
      values.push_back(lsbs * lsb);
      values.push_back(-lsbs * lsb);
    }
  }
  for (const double v : values) check_from_double<QT>(m, v);

  std::mt19937_64 rng(20261222);
  for (int i = 0; i < kRandomCases; ++i) {
    double v = 0.0;
    if (i % 2 == 0) {
      // Any double whose magnitude is within 2^±60 of the format's range.
      const int exponent =
          -F - 60 + static_cast<int>(rng() % static_cast<std::uint64_t>(F + 60 + 66));
      const double mantissa = 1.0 + static_cast<double>(rng() >> 12) * 0x1p-52;
      v = std::ldexp(rng() & 1 ? -mantissa : mantissa, exponent);
    } else {
      // A tie, or a raw value, with up to 52 significant bits (exact in double).
      const Raw raw = random_raw<Raw, F>(rng);
      const int kept = 1 + static_cast<int>(rng() % 52);
      const auto trimmed =
          static_cast<double>(static_cast<std::int64_t>(raw) >>
                              (std::max(0, std::numeric_limits<Raw>::digits + 1 - kept)));
      v = (trimmed + (rng() & 1 ? 0.5 : 0.0)) * lsb;
    }
    check_from_double<QT>(m, v);
  }
  EXPECT_EQ(m.count(), 0) << m.shown();
}

TYPED_TEST(QArithmetic, FromIntegerIsExactOrSaturates) {
  using QT = TypeParam;
  using Raw = typename QT::RawType;
  Mismatches m;
  std::vector<int> values = {0, 1, -1, std::numeric_limits<int>::max(),
                             std::numeric_limits<int>::min()};
  constexpr auto kTop =
      static_cast<std::int64_t>(std::numeric_limits<Raw>::max() >> QT::kFractionBits);
  for (const std::int64_t edge : {kTop, kTop + 1, -kTop - 1, -kTop - 2}) {
    if (edge >= std::numeric_limits<int>::min() && edge <= std::numeric_limits<int>::max()) {
      values.push_back(static_cast<int>(edge));
    }
  }
  std::mt19937_64 rng(1);
  for (int i = 0; i < 20000; ++i)
    values.push_back(static_cast<int>(static_cast<std::int64_t>(rng() % 2001) - 1000));
  for (int i = 0; i < 20000; ++i)
    values.push_back(static_cast<int>(static_cast<std::uint32_t>(rng())));
  for (const int v : values) {
    std::uint32_t counted = 0;
    const Raw got = counting<Raw>(counted, [&] { return QT(v).raw(); });
    m.check(got, counted, expected<Raw>(mpq_class(mpz_class(v) * power_of_two(QT::kFractionBits))),
            "Q(" + std::to_string(v) + ")");
  }
  EXPECT_EQ(m.count(), 0) << m.shown();
}

// ---- +, −, unary −
// -------------------------------------------------------------------------------

template <typename QT, typename Operation>
void check_binary(Mismatches& m, typename QT::RawType a, typename QT::RawType b, const char* name,
                  Operation operation, const mpq_class& exact_lsbs) {
  using Raw = typename QT::RawType;
  std::uint32_t counted = 0;
  const Raw got =
      counting<Raw>(counted, [&] { return operation(QT::from_raw(a), QT::from_raw(b)).raw(); });
  m.check(got, counted, expected<Raw>(exact_lsbs),
          std::to_string(static_cast<std::int64_t>(a)) + " " + name + " " +
              std::to_string(static_cast<std::int64_t>(b)));
}

template <typename QT, typename Visit>
void for_operand_pairs(std::uint64_t seed, Visit visit) {
  using Raw = typename QT::RawType;
  const std::vector<Raw> edges = edge_raws<Raw>();
  for (const Raw a : edges) {
    for (const Raw b : edges) visit(a, b);
  }
  std::mt19937_64 rng(seed);
  for (int i = 0; i < kRandomCases; ++i) {
    const Raw a = random_raw<Raw, QT::kFractionBits>(rng);
    visit(a, random_raw<Raw, QT::kFractionBits>(rng));
  }
}

TYPED_TEST(QArithmetic, AddSubtractAndNegateAreExactOrSaturate) {
  using QT = TypeParam;
  using Raw = typename QT::RawType;
  Mismatches m;
  for_operand_pairs<QT>(11, [&](Raw a, Raw b) {
    check_binary<QT>(
        m, a, b, "+", [](QT x, QT y) { return x + y; }, mpq_class(big(a) + big(b)));
    check_binary<QT>(
        m, a, b, "-", [](QT x, QT y) { return x - y; }, mpq_class(big(a) - big(b)));
    check_binary<QT>(
        m, a, b, "+=", [](QT x, QT y) { return x += y; }, mpq_class(big(a) + big(b)));
    check_binary<QT>(
        m, a, b, "-=", [](QT x, QT y) { return x -= y; }, mpq_class(big(a) - big(b)));
    check_binary<QT>(
        m, a, b, "unary -", [](QT x, QT) { return -x; }, mpq_class(-big(a)));
  });
  EXPECT_EQ(m.count(), 0) << m.shown();
  // −lowest() is the one negation beyond the format: max(), counted.
  std::uint32_t counted = 0;
  const QT negated = counting<QT>(counted, [] { return -QT::lowest(); });
  EXPECT_EQ(negated, QT::max());
  EXPECT_EQ(counted, 1u);
}

// ---- ×
// ---------------------------------------------------------------------------------------------

TYPED_TEST(QArithmetic, MultiplyRoundsOnceTiesUpAndSaturatesAtBothEnds) {
  using QT = TypeParam;
  using Raw = typename QT::RawType;
  constexpr int F = QT::kFractionBits;
  const mpz_class scale = power_of_two(F);
  Mismatches m;
  const auto check = [&](Raw a, Raw b) {
    const mpq_class exact(big(a) * big(b), scale);
    check_binary<QT>(
        m, a, b, "*", [](QT x, QT y) { return x * y; }, exact);
    check_binary<QT>(
        m, a, b, "*=", [](QT x, QT y) { return x *= y; }, exact);
  };
  for_operand_pairs<QT>(12, check);

  std::mt19937_64 rng(13);
  int ties = 0;
  int edges = 0;
  for (int i = 0; i < kRandomCases; ++i) {
    // Exact ties: a = odd·2^j, b = odd·2^(F−1−j), so a·b/2^F is an odd number of half LSBs.
    const int j = static_cast<int>(rng() % F);
    const mpz_class a =
        (2 * shifted_down(big(random_raw<Raw, F>(rng)), j + 1) + 1) * power_of_two(j);
    const mpz_class b =
        (2 * shifted_down(big(random_raw<Raw, F>(rng)), F - j) + 1) * power_of_two(F - 1 - j);
    if (fits<Raw>(a) && fits<Raw>(b)) {
      check(static_cast<Raw>(a.get_si()), static_cast<Raw>(b.get_si()));
      ++ties;
    }
    // Products that round onto, or just beyond, a bound: b ≈ (bound ± ½ LSB)·2^F / a.
    const Raw c = random_raw<Raw, F>(rng);
    if (c == 0) continue;
    const mpz_class target =
        (rng() & 1)
            ? mpz_class((2 * big(std::numeric_limits<Raw>::max()) + 1) * power_of_two(F - 1))
            : mpz_class((2 * big(std::numeric_limits<Raw>::min()) - 1) * power_of_two(F - 1));
    mpz_class near;
    mpz_tdiv_q(near.get_mpz_t(), target.get_mpz_t(), big(c).get_mpz_t());
    for (int delta = -2; delta <= 2; ++delta) {
      const mpz_class d = near + delta;
      if (fits<Raw>(d)) {
        check(c, static_cast<Raw>(d.get_si()));
        ++edges;
      }
    }
  }
  EXPECT_EQ(m.count(), 0) << m.shown();
  EXPECT_GT(ties, kRandomCases / 4);  // the generators reach what they are for
  EXPECT_GT(edges, kRandomCases);

  // The four corners, by hand: max·max and lowest·lowest saturate up, the mixed ones down.
  const auto product = [](QT x, QT y, std::uint32_t& counted) {
    return counting<QT>(counted, [&] { return x * y; });
  };
  std::uint32_t counted = 0;
  EXPECT_EQ(product(QT::max(), QT::max(), counted), QT::max());
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(product(QT::lowest(), QT::lowest(), counted), QT::max());
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(product(QT::lowest(), QT::max(), counted), QT::lowest());
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(product(QT::max(), QT::lowest(), counted), QT::lowest());
  EXPECT_EQ(counted, 1u);
  // ±1.5 LSB (3 LSB times one half): ties, both up.
  const QT half = QT::from_raw(Raw{1} << (F - 1));
  EXPECT_EQ(product(QT::from_raw(3), half, counted).raw(), 2);
  EXPECT_EQ(product(QT::from_raw(-3), half, counted).raw(), -1);
  EXPECT_EQ(counted, 0u);
}

// ---- ÷
// ---------------------------------------------------------------------------------------------

TYPED_TEST(QArithmetic, DivideRoundsTiesUpSaturatesAndCountsDivisionByZero) {
  using QT = TypeParam;
  using Raw = typename QT::RawType;
  constexpr int F = QT::kFractionBits;
  constexpr int kBits = std::numeric_limits<Raw>::digits + 1;
  const mpz_class scale = power_of_two(F);
  Mismatches m;
  const auto check = [&](Raw a, Raw b) {
    std::uint32_t counted = 0;
    const Raw got =
        counting<Raw>(counted, [&] { return (QT::from_raw(a) / QT::from_raw(b)).raw(); });
    std::uint32_t counted_assign = 0;
    const Raw got_assign = counting<Raw>(counted_assign, [&] {
      QT q = QT::from_raw(a);
      return (q /= QT::from_raw(b)).raw();
    });
    // b = 0 holds the quotient at a's sign's bound (0/0 at max()), counted.
    const Expected<Raw> want = b == 0 ? Expected<Raw>{a < 0 ? std::numeric_limits<Raw>::min()
                                                            : std::numeric_limits<Raw>::max(),
                                                      true}
                                      : expected<Raw>(mpq_class(big(a) * scale, big(b)));
    const std::string what = std::to_string(static_cast<std::int64_t>(a)) + " / " +
                             std::to_string(static_cast<std::int64_t>(b));
    m.check(got, counted, want, what);
    m.check(got_assign, counted_assign, want, what + " (/=)");
  };
  for_operand_pairs<QT>(14, check);

  std::mt19937_64 rng(15);
  int ties = 0;
  int edges = 0;
  for (int i = 0; i < kRandomCases; ++i) {
    // Exact ties: b = u·2^(F+1+s), a = u·w·2^s with u, w odd: a·2^F/b = w/2. Only |b| ≥ 2 can
    // make one (Q<int32_t, 30> reaches it with b = lowest() = −2 alone).
    const int s = static_cast<int>(rng() % static_cast<std::uint64_t>(kBits - F - 1));
    const mpz_class u = 2 * shifted_down(big(random_raw<Raw, F>(rng)), F + 2 + s) + 1;
    const mpz_class b = u * power_of_two(F + 1 + s);
    const mpz_class w =
        2 * shifted_down(big(random_raw<Raw, F>(rng)), static_cast<int>(rng() % kBits)) + 1;
    const mpz_class a = u * w * power_of_two(s);
    if (fits<Raw>(a) && fits<Raw>(b)) {
      check(static_cast<Raw>(a.get_si()), static_cast<Raw>(b.get_si()));
      ++ties;
    }
    // Quotients that round onto, or just beyond, a bound: a ≈ (bound ± ½ LSB)·b / 2^F.
    const Raw c = random_raw<Raw, F>(rng);
    const mpz_class target = (rng() & 1) ? mpz_class(2 * big(std::numeric_limits<Raw>::max()) + 1)
                                         : mpz_class(2 * big(std::numeric_limits<Raw>::min()) - 1);
    mpz_class near;
    const mpz_class numerator = target * big(c);
    const mpz_class denominator = scale * 2;
    mpz_tdiv_q(near.get_mpz_t(), numerator.get_mpz_t(), denominator.get_mpz_t());
    for (int delta = -2; delta <= 2; ++delta) {
      const mpz_class d = near + delta;
      if (fits<Raw>(d)) {
        check(static_cast<Raw>(d.get_si()), c);
        ++edges;
      }
    }
  }
  EXPECT_EQ(m.count(), 0) << m.shown();
  EXPECT_GT(ties, 1000);
  EXPECT_GT(edges, kRandomCases);

  std::uint32_t counted = 0;
  const auto quotient = [&](QT x, QT y) { return counting<QT>(counted, [&] { return x / y; }); };
  EXPECT_EQ(quotient(QT::from_raw(1), QT{}), QT::max());
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(quotient(QT{}, QT{}), QT::max());
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(quotient(QT::from_raw(-1), QT{}), QT::lowest());
  EXPECT_EQ(counted, 1u);
  EXPECT_EQ(quotient(QT::lowest(), QT::from_raw(-(Raw{1} << F))), QT::max());  // −lowest()
  EXPECT_EQ(counted, 1u);
}

// ---- the rescale constructor -------------------------------------------------------------------

template <typename From, typename To>
void check_rescale(std::uint64_t seed) {
  using FromRaw = typename From::RawType;
  using ToRaw = typename To::RawType;
  constexpr int kShift = To::kFractionBits - From::kFractionBits;
  Mismatches m;
  const auto check = [&](FromRaw raw) {
    std::uint32_t counted = 0;
    const ToRaw got = counting<ToRaw>(counted, [&] { return To(From::from_raw(raw)).raw(); });
    const mpq_class exact = kShift >= 0 ? mpq_class(big(raw) * power_of_two(kShift))
                                        : mpq_class(big(raw), power_of_two(-kShift));
    m.check(got, counted, expected<ToRaw>(exact), std::to_string(static_cast<std::int64_t>(raw)));
  };
  for (const FromRaw raw : edge_raws<FromRaw>()) check(raw);
  std::mt19937_64 rng(seed);
  for (int i = 0; i < kRandomCases / 4; ++i) {
    const FromRaw raw = random_raw<FromRaw, From::kFractionBits>(rng);
    check(raw);
    if constexpr (kShift < 0) {
      // The dropped bits exactly half an LSB of To: a tie, rounded up.
      constexpr FromRaw kDropped = static_cast<FromRaw>((FromRaw{1} << -kShift) - 1);
      check(static_cast<FromRaw>((raw & static_cast<FromRaw>(~kDropped)) |
                                 (FromRaw{1} << (-kShift - 1))));
    }
  }
  EXPECT_EQ(m.count(), 0) << "Q<" << std::numeric_limits<FromRaw>::digits + 1 << ", "
                          << From::kFractionBits << "> to Q<"
                          << std::numeric_limits<ToRaw>::digits + 1 << ", " << To::kFractionBits
                          << ">\n"
                          << m.shown();
}

template <typename From, typename... To>
void check_rescales_from(std::uint64_t seed) {
  (check_rescale<From, To>(seed + sizeof(typename To::RawType) * 64 + To::kFractionBits), ...);
}

TEST(QRescale, EveryPairOfFormatsRoundsTiesUpAndSaturatesOnce) {
  using A = fx::Q<std::int32_t, 30>;
  using B = fx::Q<std::int32_t, 16>;
  using C = fx::Q<std::int64_t, 40>;
  using D = fx::Q<std::int64_t, 20>;
  using E = fx::Q<std::int64_t, 1>;  // the widest integer part: the int64 bound first
  check_rescales_from<A, B, C, D, E>(100);
  check_rescales_from<B, A, C, D, E>(200);
  check_rescales_from<C, A, B, D, E>(300);
  check_rescales_from<D, A, B, C, E>(400);
  check_rescales_from<E, A, B, C, D>(500);
}

// ---- the 128-bit steps -----------------------------------------------------------------------

HostU128 host(fx::U128 v) {
  return (static_cast<HostU128>(v.hi) << 64) | v.lo;
}

std::vector<std::uint64_t> edge_words() {
  return {0,
          1,
          2,
          0xFFFFFFFFu,
          0x100000000u,
          0x100000001u,
          0x7FFFFFFFFFFFFFFFu,
          0x8000000000000000u,
          0x8000000000000001u,
          0xFFFFFFFFFFFFFFFEu,
          0xFFFFFFFFFFFFFFFFu,
          0xFFFFFFFF00000000u,
          0x00000000FFFFFFFFu};
}

// A word of a random width (so that small and large halves both occur), or any bit pattern.
std::uint64_t random_word(std::mt19937_64& rng) {
  const std::uint64_t bits = rng();
  if (rng() & 1) return bits;
  return bits >> (rng() % 64);
}

// A Q as a double, against GMP: the exact value rounded to nearest, ties to even (the
// conversion is assembled from the bits, so that it costs the same for every value).
TEST(QToDouble, RoundsTheExactValueToNearestEven) {
  std::mt19937_64 random(29);
  const auto expect_exact_rounding = [](std::int64_t raw) {
    const double got = static_cast<double>(fx::Q23_40::from_raw(raw));
    mpq_class exact(mpz_class(std::to_string(raw)), mpz_class(1) << 40);
    const mpq_class as_got(got);  // exact: a double is a dyadic rational
    // The nearest doubles either side: within half an ulp of got, and at a tie got's mantissa is even.
    const double up = std::nextafter(got, std::numeric_limits<double>::infinity());
    const double down = std::nextafter(got, -std::numeric_limits<double>::infinity());
    const mpq_class to_up = (mpq_class(up) - as_got) / 2;
    const mpq_class to_down = (as_got - mpq_class(down)) / 2;
    const mpq_class error = exact - as_got;
    EXPECT_TRUE(error <= to_up && -error <= to_down) << raw;
    if (error == to_up || -error == to_down) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(got) & 1u, 0u) << raw;
    }
  };
  for (std::int64_t raw : {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max(),
                           std::int64_t{0}, std::int64_t{1}, std::int64_t{-1}, (std::int64_t{1} << 53) + 1,
                           (std::int64_t{1} << 54) + 2, (std::int64_t{1} << 54) + 6, -(std::int64_t{1} << 62) - 1}) {
    expect_exact_rounding(raw);
  }
  for (int i = 0; i < 200000; ++i) {
    expect_exact_rounding(static_cast<std::int64_t>(random()) >> (random() % 64));
  }
  EXPECT_EQ(static_cast<double>(fx::Q23_40(-3.25)), -3.25);
  EXPECT_EQ(static_cast<double>(fx::Q<std::int32_t, 30>::from_raw(-(1 << 29))), -0.5);
}

TEST(WideInt, MultiplyWideIsTheFullUnsignedProduct) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> cases;
  for (const std::uint64_t a : edge_words()) {
    for (const std::uint64_t b : edge_words()) cases.emplace_back(a, b);
  }
  std::mt19937_64 rng(21);
  for (int i = 0; i < kRandomCases; ++i) cases.emplace_back(random_word(rng), random_word(rng));
  int wrong = 0;
  for (const auto& [a, b] : cases) {
    const HostU128 want = static_cast<HostU128>(a) * b;
    if (host(fx::multiply_wide(a, b)) != want && ++wrong <= 4) ADD_FAILURE() << a << " * " << b;
  }
  EXPECT_EQ(wrong, 0);
}

TEST(WideInt, MultiplyWideSignedIsTheFullTwosComplementProduct) {
  std::vector<std::pair<std::int64_t, std::int64_t>> cases;
  for (const std::uint64_t a : edge_words()) {
    for (const std::uint64_t b : edge_words())
      cases.emplace_back(static_cast<std::int64_t>(a), static_cast<std::int64_t>(b));
  }
  std::mt19937_64 rng(22);
  for (int i = 0; i < kRandomCases; ++i) {
    const auto a = static_cast<std::int64_t>(random_word(rng));
    const auto b = static_cast<std::int64_t>(random_word(rng));
    cases.emplace_back(rng() & 1 ? a : -a, rng() & 1 ? b : -b);
  }
  int wrong = 0;
  for (const auto& [a, b] : cases) {
    const auto want = static_cast<HostU128>(static_cast<HostI128>(a) * b);
    if (host(fx::multiply_wide_signed(a, b)) != want && ++wrong <= 4)
      ADD_FAILURE() << a << " * " << b;
  }
  EXPECT_EQ(wrong, 0);
}

TEST(WideInt, Divide128By64IsTheExactQuotientAndRemainder) {
  std::vector<std::pair<fx::U128, std::uint64_t>> cases;
  // d = 1; the largest d and n; d just above 2^63 with n_hi ≥ 2^63, where the shifted remainder
  // carries out of 64 bits in every step.
  cases.push_back({{0, 0xFFFFFFFFFFFFFFFFu}, 1});
  cases.push_back({{0xFFFFFFFFFFFFFFFEu, 0xFFFFFFFFFFFFFFFFu}, 0xFFFFFFFFFFFFFFFFu});
  cases.push_back({{0x8000000000000000u, 0}, 0x8000000000000001u});
  cases.push_back({{0xC000000000000000u, 0xFFFFFFFFFFFFFFFFu}, 0xC000000000000001u});
  cases.push_back({{0, 0}, 0x8000000000000000u});
  std::mt19937_64 rng(23);
  for (int i = 0; i < kRandomCases; ++i) {
    std::uint64_t d = random_word(rng);
    d += d == 0;
    cases.push_back({{rng() % d, random_word(rng)}, d});
  }
  int wrong = 0;
  for (const auto& [n, d] : cases) {
    const fx::Quotient64 got = fx::divide_128_by_64(n, d);
    const HostU128 wide = host(n);
    if ((got.quotient != static_cast<std::uint64_t>(wide / d) ||
         got.remainder != static_cast<std::uint64_t>(wide % d)) &&
        ++wrong <= 4) {
      ADD_FAILURE() << n.hi << ":" << n.lo << " / " << d;
    }
  }
  EXPECT_EQ(wrong, 0);
}

TEST(WideInt, Divide64By32IsTheExactQuotientAndRemainder) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> cases = {{0xFFFFFFFFu, 1},
                                                                {0xFFFFFFFEFFFFFFFFu, 0xFFFFFFFFu},
                                                                {0, 0x80000000u},
                                                                {0x7FFFFFFFFFFFFFFFu, 0x80000000u}};
  std::mt19937_64 rng(24);
  for (int i = 0; i < kRandomCases; ++i) {
    auto d = static_cast<std::uint32_t>(random_word(rng));
    d += d == 0;
    cases.emplace_back(((rng() % d) << 32) | (rng() & 0xFFFFFFFFu), d);
  }
  int wrong = 0;
  for (const auto& [n, d] : cases) {
    const fx::Quotient64 got = fx::divide_64_by_32(n, d);
    if ((got.quotient != n / d || got.remainder != n % d) && ++wrong <= 4)
      ADD_FAILURE() << n << " / " << d;
  }
  EXPECT_EQ(wrong, 0);
}

}  // namespace
