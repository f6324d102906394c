// exp, sin and cos at a fixed cost: the same instructions for every argument, so a control step
// that calls them takes the same number of instructions every tick (libm's versions branch on
// the argument: glibc's and newlib's sinf/cosf take another path beyond π/4, exp another for
// tiny or huge arguments). Range reduction by a rounded multiple of ln 2 or π/2 (the rounding by
// the 1.5·2^p shift, no conversion instruction), then a fixed Taylor polynomial, then a
// branch-free reconstruction (exponent bits; the quadrant by table lookup).
//
// Accuracy (tests/firmware/test_fixed_cost_math.cpp measures it against long double): a few ulp
// over the documented domains. Arguments are clamped to the domain first. The argument must be a
// number: where VMINNM clamps, a NaN becomes the domain's bound (the controller's inputs are
// checked finite before anything is computed from them).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "vforce/fixed/q.hpp"
#include "vforce/fixed/q_functions.hpp"

#if defined(__ARM_FEATURE_NUMERIC_MAXMIN) || (defined(__ARM_ARCH_7EM__) && defined(__ARM_FP) && (__ARM_FP & 8))
#define VFORCE_HAS_VMINNM 1
#else
#define VFORCE_HAS_VMINNM 0
#endif

namespace vforce::control::fixed_cost {

template <typename Scalar>
struct Format;
template <>
struct Format<float> {
  using Bits = std::uint32_t;
  static constexpr int kMantissaBits = 23;
  static constexpr Bits kBias = 127;
};
template <>
struct Format<double> {
  using Bits = std::uint64_t;
  static constexpr int kMantissaBits = 52;
  static constexpr Bits kBias = 1023;
};

// The smaller and the larger of two numbers in one instruction where the FPU has one (Arm's
// VMINNM/VMAXNM: Armv8, and the Cortex-M7's FPv5, which has double precision and says so by
// __ARM_FP bit 3 but defines no feature macro), else a compare-and-select that compiles to x86's
// MINSS/MAXSS.
// A ternary on Thumb-2 costs a compare, a flag transfer and a select, and GCC turns nested ones
// into branches. The two differ only for NaN (VMINNM returns the number): callers keep NaN out.
template <typename Scalar>
[[nodiscard]] inline Scalar minimum(Scalar a, Scalar b) {
#if VFORCE_HAS_VMINNM
  if constexpr (std::is_same_v<Scalar, float>) return __builtin_fminf(a, b);
  else return __builtin_fmin(a, b);
#else
  return b < a ? b : a;
#endif
}
template <typename Scalar>
[[nodiscard]] inline Scalar maximum(Scalar a, Scalar b) {
#if VFORCE_HAS_VMINNM
  if constexpr (std::is_same_v<Scalar, float>) return __builtin_fmaxf(a, b);
  else return __builtin_fmax(a, b);
#else
  return a < b ? b : a;
#endif
}

// −x if condition, else x, by flipping the sign bit: GCC turns `condition ? -x : x` and even
// `x * (1 − 2·condition)` into a branch around the negation.
template <typename Scalar>
[[nodiscard]] inline Scalar negate_if(Scalar x, bool condition) {
  using Bits = typename Format<Scalar>::Bits;
  const Bits sign = static_cast<Bits>(condition) << (sizeof(Bits) * 8 - 1);
  return std::bit_cast<Scalar>(std::bit_cast<Bits>(x) ^ sign);
}

namespace detail {

template <typename Scalar>
[[nodiscard]] inline Scalar clamp(Scalar x, Scalar lo, Scalar hi) {
  return minimum(maximum(x, lo), hi);
}

// x rounded to the nearest integer, as Scalar and as its low bits, for |x| < 2^(p−1): adding
// 1.5·2^p leaves the integer in the mantissa's low bits, in every rounding of the same sum.
template <typename Scalar>
struct Rounded {
  Scalar value;
  typename Format<Scalar>::Bits low_bits;  // the integer modulo 2^p (two's complement)
};
template <typename Scalar>
[[nodiscard]] inline Rounded<Scalar> round_nearest(Scalar x) {
  using Bits = typename Format<Scalar>::Bits;
  constexpr Scalar kShift = Scalar(1.5) * Scalar(Bits{1} << Format<Scalar>::kMantissaBits);
  const Scalar shifted = x + kShift;
  return {shifted - kShift, std::bit_cast<Bits>(shifted) - std::bit_cast<Bits>(kShift)};
}

// Horner's rule over coefficients c[0] + c[1]·x + …, unrolled by the compiler (N is constant).
template <typename Scalar, std::size_t N>
[[nodiscard]] constexpr Scalar polynomial(Scalar x, const Scalar (&c)[N]) {
  Scalar sum = c[N - 1];
  for (std::size_t i = N - 1; i-- > 0;) sum = sum * x + c[i];
  return sum;
}

// 1/n!, n = 0 … 18, rounded once to Scalar.
template <typename Scalar>
[[nodiscard]] constexpr Scalar inverse_factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= double(i);
  return Scalar(1.0 / f);
}

// π/2 as a head with few significant bits (so k·head is exact for the domain's k) and a tail.
// π/2 − double(π/2) = 6.123233995736766e−17 carries the part double cannot hold.
inline constexpr double kHalfPi = 1.5707963267948966;
inline constexpr double kHalfPiRemainder = 6.123233995736766e-17;
[[nodiscard]] constexpr double truncated(double x, int kept_mantissa_bits) {
  const std::uint64_t mask = ~((std::uint64_t{1} << (52 - kept_mantissa_bits)) - 1);
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(x) & mask);
}

template <typename Scalar>
struct Constants;
template <>
struct Constants<float> {
  static constexpr float kExpMin = -87.0f;  // e^−87 ≈ 1.6e−38: the smallest normal float's range
  static constexpr float kExpMax = 88.0f;
  static constexpr float kLn2Head = 0.693145751953125f;  // 15 significant bits: k·head exact
  static constexpr float kLn2Tail = float(0.6931471805599453 - 0.693145751953125);
  static constexpr float kTrigMax = 1.2e4f;  // |x| beyond this is clamped
  static constexpr float kHalfPiHead = float(truncated(kHalfPi, 10));  // 11 bits: k < 2^13 exact
  static constexpr float kHalfPiTail = float((kHalfPi - truncated(kHalfPi, 10)) + kHalfPiRemainder);
  static constexpr std::size_t kExpTerms = 8;    // degree 7: truncation error < 6e−9 on |r| ≤ ln2/2
  static constexpr std::size_t kSinTerms = 5;    // odd powers to r^9: < 2e−9 on |r| ≤ π/4
  static constexpr std::size_t kCosTerms = 6;    // even powers to r^10: < 2e−10
};
template <>
struct Constants<double> {
  static constexpr double kExpMin = -708.0;
  static constexpr double kExpMax = 709.0;
  static constexpr double kLn2Head = 6.93147180369123816490e-01;  // 32 significant bits
  static constexpr double kLn2Tail = 1.90821492927058770002e-10;
  static constexpr double kTrigMax = 1.0e6;
  static constexpr double kHalfPiHead = truncated(kHalfPi, 32);  // 33 bits: k < 2^20 exact
  static constexpr double kHalfPiTail = (kHalfPi - truncated(kHalfPi, 32)) + kHalfPiRemainder;
  static constexpr std::size_t kExpTerms = 14;  // degree 13: < 5e−18 on |r| ≤ ln2/2
  static constexpr std::size_t kSinTerms = 9;   // odd powers to r^17: < 1e−19 on |r| ≤ π/4
  static constexpr std::size_t kCosTerms = 9;   // even powers to r^16: < 3e−18
};

template <typename Scalar, std::size_t Terms, int First, int Step>
struct TaylorCoefficients {
  Scalar c[Terms];
  constexpr TaylorCoefficients() : c() {
    for (std::size_t i = 0; i < Terms; ++i) {
      const int n = First + Step * static_cast<int>(i);
      const Scalar magnitude = inverse_factorial<Scalar>(n);
      c[i] = (Step == 2 && i % 2 == 1) ? -magnitude : magnitude;  // sin and cos alternate
    }
  }
};

}  // namespace detail

// e^x for x in [kExpMin, kExpMax] (clamped to it: the result stays normal and finite).
template <typename Scalar>
[[nodiscard]] inline Scalar exp(Scalar x) {
  static_assert(std::is_floating_point_v<Scalar>);
  using K = detail::Constants<Scalar>;
  using Bits = typename Format<Scalar>::Bits;
  static constexpr detail::TaylorCoefficients<Scalar, K::kExpTerms, 0, 1> kTaylor{};
  x = detail::clamp(x, K::kExpMin, K::kExpMax);
  const detail::Rounded<Scalar> k = detail::round_nearest(x * Scalar(1.4426950408889634));
  const Scalar r = (x - k.value * K::kLn2Head) - k.value * K::kLn2Tail;  // |r| ≤ ln2/2
  // Masked to the exponent field: a NaN's k is garbage, and stays harmless (the result is NaN).
  constexpr Bits kExponentMask = (Bits{1} << (sizeof(Bits) * 8 - 1 - Format<Scalar>::kMantissaBits)) - 1;
  const Bits biased_exponent = (k.low_bits + Format<Scalar>::kBias) & kExponentMask;
  const Scalar two_to_k = std::bit_cast<Scalar>(biased_exponent << Format<Scalar>::kMantissaBits);
  return detail::polynomial(r, kTaylor.c) * two_to_k;
}

template <typename Scalar>
struct SinCos {
  Scalar sin;
  Scalar cos;
};

// sin x and cos x for |x| ≤ kTrigMax (clamped beyond).
template <typename Scalar>
[[nodiscard]] inline SinCos<Scalar> sin_cos(Scalar x) {
  static_assert(std::is_floating_point_v<Scalar>);
  using K = detail::Constants<Scalar>;
  static constexpr detail::TaylorCoefficients<Scalar, K::kSinTerms, 1, 2> kSin{};
  static constexpr detail::TaylorCoefficients<Scalar, K::kCosTerms, 0, 2> kCos{};
  x = detail::clamp(x, -K::kTrigMax, K::kTrigMax);
  const detail::Rounded<Scalar> k = detail::round_nearest(x * Scalar(0.63661977236758134));  // 2/π
  const Scalar r = (x - k.value * K::kHalfPiHead) - k.value * K::kHalfPiTail;  // |r| ≲ π/4
  const Scalar r2 = r * r;
  const Scalar s = r * detail::polynomial(r2, kSin.c);
  const Scalar c = detail::polynomial(r2, kCos.c);
  // x = k·π/2 + r: the quadrant k mod 4 rotates (sin r, cos r).
  const auto quadrant = static_cast<unsigned>(k.low_bits & 3u);
  const Scalar sines[4] = {s, c, -s, -c};
  const Scalar cosines[4] = {c, -s, -c, s};
  return {sines[quadrant], cosines[quadrant]};
}

template <typename Scalar>
[[nodiscard]] inline Scalar sin(Scalar x) {
  return sin_cos(x).sin;
}
template <typename Scalar>
[[nodiscard]] inline Scalar cos(Scalar x) {
  return sin_cos(x).cos;
}

// The same for fixed point (vforce/fixed/q_functions.hpp): integer-only, and likewise constant
// in cost. Overloads, so that the templates above serve float and double only.
template <typename Raw, int F>
[[nodiscard]] inline fixed::Q<Raw, F> minimum(fixed::Q<Raw, F> a, fixed::Q<Raw, F> b) {
  return fixed::minimum(a, b);
}
template <typename Raw, int F>
[[nodiscard]] inline fixed::Q<Raw, F> maximum(fixed::Q<Raw, F> a, fixed::Q<Raw, F> b) {
  return fixed::maximum(a, b);
}
template <typename Raw, int F>
[[nodiscard]] inline fixed::Q<Raw, F> negate_if(fixed::Q<Raw, F> x, bool condition) {
  return fixed::negate_if(x, condition);
}
template <typename Raw, int F>
[[nodiscard]] inline fixed::Q<Raw, F> exp(fixed::Q<Raw, F> x) {
  return fixed::exp(x);
}
template <typename Raw, int F>
[[nodiscard]] inline SinCos<fixed::Q<Raw, F>> sin_cos(fixed::Q<Raw, F> x) {
  const auto both = fixed::sin_cos(x);
  return {both.sin, both.cos};
}

}  // namespace vforce::control::fixed_cost
