// Elementary functions of Q at a fixed cost: every argument runs the same instructions (fixed
// loop counts; selects and clamps by arithmetic masks, since GCC may turn a ternary into a branch
// on Thumb-2), so a control step that calls them takes the same time every tick; and integer only
// (constants are folded at compile time), so their results are bit-identical on every target, as
// Q's arithmetic is.
//
// sqrt, exp and sin_cos are for Q<int64_t, F> (the controller's Q23_40 and formats near it; each
// states the F it allows). Inside they work in Q1.62 (raw·2^−62, |v| < 2): 22 bits below Q23_40's
// LSB, so their own roundings stay far below the one rounding to F at the end. Errors are in LSB
// of the result's format, as measured against long double by tests/firmware/test_q_functions.cpp.
// abs, minimum, maximum and negate_if are for every Q.
//
// Their cost on a Cortex-M3 (GCC 12 -O2, instructions executed, the same for every argument):
// sqrt 1533 (52 steps of 29), exp 569, sin_cos 756; for scale, Q23_40's × is 71 and ÷ 1965.
//
// An argument outside a function's domain is clamped to it; where that changes the result (sqrt
// of a negative, exp above its domain, sin_cos beyond ±1e4) it counts as a saturation
// (saturation_events()), as Q's arithmetic counts a held result.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "vforce/fixed/q.hpp"
#include "vforce/fixed/saturation_events.hpp"
#include "vforce/fixed/wide_int.hpp"

namespace vforce::fixed {

namespace detail {

template <typename Raw>
inline constexpr int kRawBits = std::numeric_limits<Raw>::digits + 1;

// Clamped by masks from sign bits (sign_mask, less_mask, select_by_mask: wide_int.hpp).
template <typename Raw>
[[nodiscard]] constexpr Raw clamp(Raw v, Raw lo, Raw hi) {
  const Raw raised = select_by_mask(less_mask(v, lo), lo, v);
  return select_by_mask(less_mask(hi, raised), hi, raised);
}

// −v where mask is all ones (two's complement: flip and add one), v where it is 0; −lowest() is
// held at max() and counted. The negation overflowed iff v and −v are both negative.
template <typename Raw>
[[nodiscard]] constexpr Raw negate_masked(Raw v, std::make_unsigned_t<Raw> mask) {
  using U = std::make_unsigned_t<Raw>;
  const auto u = static_cast<U>(v);
  const U negated = (u ^ mask) - mask;
  const U overflow = (u & negated & mask) >> (kRawBits<Raw> - 1);  // 1 only for lowest()
  count_saturation(overflow != 0);
  return static_cast<Raw>(negated - overflow);
}

// a·b of two Q1.62 numbers, rounded (ties up) to Q1.62; |a·b| < 2 (the callers' ranges).
[[nodiscard]] constexpr std::int64_t multiply_q62(std::int64_t a, std::int64_t b) {
  const U128 p = multiply_wide_signed(a, b);
  constexpr std::uint64_t kHalf = std::uint64_t{1} << 61;
  const std::uint64_t lo = p.lo + kHalf;
  const std::uint64_t hi = p.hi + static_cast<std::uint64_t>(lo < kHalf);  // the carry
  return static_cast<std::int64_t>((hi << 2) | (lo >> 62));
}

// Taylor coefficients round(±2^62 / n!) for n = First, First + Step, …: exact integer division at
// compile time. With Step 2 (sin, cos) the signs alternate.
template <std::size_t Terms, int First, int Step>
struct TaylorQ62 {
  std::int64_t c[Terms];
  constexpr TaylorQ62() : c() {
    std::uint64_t factorial = 1;
    int n = 0;
    for (std::size_t i = 0; i < Terms; ++i) {
      while (n < First + Step * static_cast<int>(i)) factorial *= static_cast<std::uint64_t>(++n);
      const auto magnitude =
          static_cast<std::int64_t>(((std::uint64_t{1} << 62) + factorial / 2) / factorial);
      c[i] = (Step == 2 && i % 2 == 1) ? -magnitude : magnitude;
    }
  }
};

// Horner's rule in Q1.62 over c[0] + c[1]·x + …; every partial sum has |·| < 2 on the callers'
// ranges.
template <std::size_t N>
[[nodiscard]] constexpr std::int64_t horner_q62(std::int64_t x, const std::int64_t (&c)[N]) {
  std::int64_t sum = c[N - 1];
  for (std::size_t i = N - 1; i-- > 0;) sum = c[i] + multiply_q62(x, sum);
  return sum;
}

// e^r to r^12 (truncation < 2.4e−16 on |r| ≤ ln2/2 + 2^−16); sin r / r to r^12, i.e. sin r to
// r^13 (< 2.1e−14 on |r| ≤ π/4 + 2^−16); cos r to r^14 (< 1.1e−15).
inline constexpr TaylorQ62<13, 0, 1> kExpTaylor{};
inline constexpr TaylorQ62<7, 1, 2> kSinTaylor{};
inline constexpr TaylorQ62<8, 0, 2> kCosTaylor{};

// ln 2 and π/2 in Q1.62, rounded: round(ln 2·2^62) and round(π/2·2^62), from 60 decimal digits
// (bc -l: l(2), 2·a(1)). k·constant errs by |k|/2 units of 2^−62 at most.
inline constexpr std::uint64_t kLn2Q62 = 3196577161300663915u;
inline constexpr std::uint64_t kHalfPiQ62 = 7244019458077122842u;

// x in Q16 (the argument's top bits, floor) as int32: for the range reductions' quotient k,
// which may be off by one near a half (r then lies up to 2^−16 beyond the half interval).
template <int F>
[[nodiscard]] constexpr std::int32_t to_q16(std::int64_t raw) {
  return static_cast<std::int32_t>(raw >> (F - 16));
}

}  // namespace detail

// |x|; |lowest()| is held at max() and counted.
template <typename Raw, int F>
[[nodiscard]] constexpr Q<Raw, F> abs(Q<Raw, F> x) {
  return Q<Raw, F>::from_raw(detail::negate_masked(x.raw(), sign_mask(x.raw())));
}

// −x where negate, else x; −lowest() is held at max() and counted.
template <typename Raw, int F>
[[nodiscard]] constexpr Q<Raw, F> negate_if(Q<Raw, F> x, bool negate) {
  using U = std::make_unsigned_t<Raw>;
  return Q<Raw, F>::from_raw(detail::negate_masked(x.raw(), U{0} - static_cast<U>(negate)));
}

template <typename Raw, int F>
[[nodiscard]] constexpr Q<Raw, F> minimum(Q<Raw, F> a, Q<Raw, F> b) {
  return Q<Raw, F>::from_raw(select_by_mask(less_mask(b.raw(), a.raw()), b.raw(), a.raw()));
}
template <typename Raw, int F>
[[nodiscard]] constexpr Q<Raw, F> maximum(Q<Raw, F> a, Q<Raw, F> b) {
  return Q<Raw, F>::from_raw(select_by_mask(less_mask(a.raw(), b.raw()), b.raw(), a.raw()));
}

// √x for x ≥ 0, correctly rounded (to nearest; a tie cannot occur): error ≤ ½ LSB, and exact
// where the root is (a perfect square raw at even F). A negative x gives 0 and counts.
//   The integer square root of raw·2^F (the result's raw) by the digit-by-digit method: one
//   root bit per step, 32 + F/2 steps for every x (52 for Q23_40). F ≤ 57: the remainder
//   (≤ 2·root) shifted by two stays below 2^63, so its comparison is the sign of a difference.
template <int F>
[[nodiscard]] constexpr Q<std::int64_t, F> sqrt(Q<std::int64_t, F> x) {
  static_assert(F <= 57, "the remainder must stay below 2^63");
  const std::uint64_t negative = sign_mask(x.raw());
  count_saturation(negative != 0);
  // raw·2^F = m·2^(2·⌊F/2⌋) with m = raw·2^(F mod 2) < 2^64: m's 32 digit pairs, then zero pairs.
  std::uint64_t m = (static_cast<std::uint64_t>(x.raw()) & ~negative) << (F & 1);
  std::uint64_t root = 0;
  std::uint64_t rest = 0;  // the digits so far less root²: ≤ 2·root
  for (int step = 0; step < 32 + F / 2; ++step) {
    rest = (rest << 2) | (m >> 62);
    m <<= 2;
    const std::uint64_t trial = (root << 2) | 1u;            // (2·root + 1)² − (2·root)²
    const std::uint64_t take = ((rest - trial) >> 63) ^ 1u;  // rest ≥ trial
    rest -= trial & (0u - take);
    root = (root << 1) | take;
  }
  // √N ≥ root + ½ ⇔ N ≥ root² + root + ¼ ⇔ rest > root (integers).
  root += (root - rest) >> 63;
  return Q<std::int64_t, F>::from_raw(static_cast<std::int64_t>(root));
}

// e^x for x in [−80, 15], the domain of the RBF activations e^(−d²/σ²) with room; x is clamped to
// it (above 15 that counts as a saturation; below −80 e^x is 0 at every allowed F anyway).
// Error: ≤ ½ LSB + 2.6e−16·e^x (the final rounding; the polynomial's truncation and ln 2's
// rounding), so ≤ 0.5003 LSB where e^x ≤ 1 (measured 0.50006 for Q23_40) and about double's
// precision above. Monotone. 16 ≤ F ≤ 40: x = 15 (k = 22) must leave p's shift ≥ 0.
//   x = k·ln 2 + r, k = round(x/ln 2) from x in Q16 by one 32×32 multiply; r in Q1.62 exact but
//   for ln 2's rounding, computed modulo 2^64 (the two terms are far beyond 64 bits, |r| < 0.35
//   is not); e^r by its Taylor polynomial of degree 12 (truncation < 2.4e−16 relative on
//   |r| ≤ ln2/2 + 2^−16); then a right shift by 62 − F − k with rounding, results below
//   ½ LSB becoming 0 by a mask.
template <int F>
[[nodiscard]] constexpr Q<std::int64_t, F> exp(Q<std::int64_t, F> x) {
  static_assert(F >= 16 && F <= 40, "k = round(x/ln 2) from Q16; x = 15 must shift p right");
  constexpr std::int64_t kLowest = -80 * (std::int64_t{1} << F);
  constexpr std::int64_t kHighest = 15 * (std::int64_t{1} << F);
  constexpr std::int64_t kInverseLn2Q24 =
      static_cast<std::int64_t>(16777216.0 / 0.6931471805599453 + 0.5);
  count_saturation(less_mask(kHighest, x.raw()) != 0);
  const std::int64_t clamped = detail::clamp(x.raw(), kLowest, kHighest);
  const auto k = static_cast<std::int32_t>(
      (static_cast<std::int64_t>(detail::to_q16<F>(clamped)) * kInverseLn2Q24 +
       (std::int64_t{1} << 39)) >>
      40);
  const auto r = static_cast<std::int64_t>(
      (static_cast<std::uint64_t>(clamped) << (62 - F)) -
      static_cast<std::uint64_t>(static_cast<std::int64_t>(k)) * detail::kLn2Q62);
  const auto p = static_cast<std::uint64_t>(
      detail::horner_q62(r, detail::kExpTaylor.c));  // e^r: (0.70, 1.42)·2^62
  // round(p·2^(k + F − 62)): the shift s ≥ 0 is held at 63 (p + half < 2^64 for every p), and a
  // result whose shift exceeds 63 (p/2^s < 2^62.5/2^64 < ½) is masked to 0.
  const std::int32_t shift = 62 - F - k;
  const std::int32_t spare = 63 - shift;
  const std::int32_t beyond = spare >> 31;  // all ones where the shift exceeds 63
  const auto held = static_cast<std::uint32_t>(shift + (spare & beyond));  // min(shift, 63)
  const std::uint64_t half = (std::uint64_t{1} << held) >> 1;
  const std::uint64_t rounded = (p + half) >> held;
  const std::uint64_t kept = ~static_cast<std::uint64_t>(static_cast<std::int64_t>(beyond));
  return Q<std::int64_t, F>::from_raw(static_cast<std::int64_t>(rounded & kept));
}

template <typename QType>
struct SinCos {
  QType sin;
  QType cos;
};

// sin x and cos x for |x| ≤ 1e4 (joint angles, and a phase ω·t for hours); beyond that x is
// clamped and counts as a saturation. Error (Q23_40): ≤ 0.5233 LSB (the final rounding; sin's
// truncation, 0.0224; π/2's rounding times |k| ≤ 6366, 0.0008), measured 0.5225. 16 ≤ F ≤ 49
// (1e4 representable; at smaller F the same absolute error is a smaller part of an LSB).
//   x = k·π/2 + r, k = round(x·2/π) from x in Q16 by one 32×32 multiply; r in Q1.62 modulo 2^64
//   as for exp (|r| ≤ π/4 + 2^−16); sin r = r·(1 − r²/3! + … + r¹²/13!), cos r = 1 − r²/2! + … +
//   r¹⁴/14! (truncation < 2.1e−14 and < 1.1e−15 on that |r|); then the quadrant k mod 4 swaps
//   and negates them by masks.
template <int F>
[[nodiscard]] constexpr SinCos<Q<std::int64_t, F>> sin_cos(Q<std::int64_t, F> x) {
  static_assert(F >= 16 && F <= 49, "k = round(2x/π) from Q16; 1e4 representable");
  using Result = Q<std::int64_t, F>;
  constexpr std::int64_t kBound = 10000 * (std::int64_t{1} << F);
  constexpr std::int64_t kTwoOverPiQ31 =
      static_cast<std::int64_t>(2147483648.0 * 0.63661977236758134 + 0.5);
  count_saturation((less_mask(kBound, x.raw()) | less_mask(x.raw(), -kBound)) != 0);
  const std::int64_t clamped = detail::clamp(x.raw(), -kBound, kBound);
  const std::int64_t k = (static_cast<std::int64_t>(detail::to_q16<F>(clamped)) * kTwoOverPiQ31 +
                          (std::int64_t{1} << 46)) >>
                         47;
  const auto r = static_cast<std::int64_t>((static_cast<std::uint64_t>(clamped) << (62 - F)) -
                                           static_cast<std::uint64_t>(k) * detail::kHalfPiQ62);
  const std::int64_t r2 = detail::multiply_q62(r, r);
  const std::int64_t s = detail::multiply_q62(r, detail::horner_q62(r2, detail::kSinTaylor.c));
  const std::int64_t c = detail::horner_q62(r2, detail::kCosTaylor.c);
  // x = k·π/2 + r: quadrant 1 is (cos r, −sin r), 2 is (−sin r, −cos r), 3 is (−cos r, sin r).
  const auto quadrant = static_cast<std::uint64_t>(k) & 3u;
  const std::uint64_t swap = 0u - (quadrant & 1u);
  const std::uint64_t exchanged =
      (static_cast<std::uint64_t>(s) ^ static_cast<std::uint64_t>(c)) & swap;
  // Swapped in the odd quadrants; then negated where the quadrant says.
  const auto sin_swapped = static_cast<std::int64_t>(static_cast<std::uint64_t>(s) ^ exchanged);
  const auto cos_swapped = static_cast<std::int64_t>(static_cast<std::uint64_t>(c) ^ exchanged);
  const std::uint64_t sin_negative = 0u - (quadrant >> 1);
  const std::uint64_t cos_negative = 0u - ((quadrant ^ (quadrant >> 1)) & 1u);
  // Q1.62 to F, rounded (ties up) after the sign is applied, as Q rounds a signed result.
  constexpr int kDown = 62 - F;
  constexpr std::int64_t kHalf = std::int64_t{1} << (kDown - 1);
  const auto to_result = [](std::int64_t v, std::uint64_t negative) {
    const auto u = static_cast<std::uint64_t>(v);
    const auto signed_v =
        static_cast<std::int64_t>((u ^ negative) - negative);  // |v| ≤ 2^62: no overflow
    return Result::from_raw((signed_v + kHalf) >> kDown);
  };
  return {to_result(sin_swapped, sin_negative), to_result(cos_swapped, cos_negative)};
}

}  // namespace vforce::fixed
