// Q<Raw, F>: a signed fixed-point number raw·2^−F in the integer Raw (int32_t or int64_t), as
// CMSIS-DSP's q15/q31 are, with a wider product and defined edges:
//   rounding    every result that drops bits is rounded to nearest, ties towards +∞
//               (floor(x + ½ LSB)): unbiased for symmetric data up to the ties, and one add;
//   saturation  a result beyond the format is held at max() or lowest() and counted
//               (saturation_events()): never a silent wrap;
//   products    exact in twice Raw's width (int64 for int32; 128 bits for int64, by four 32×32→64
//               multiplies where the compiler has no __int128), then rounded once;
//   division    a / b = a·2^F / b rounded to nearest, by a restoring division with a fixed number
//               of steps (no data-dependent branch); b = 0 saturates by a's sign and counts.
// The same integer operations on every target, so results are bit-identical everywhere.
// Conversions from double are for constants and set-up (constexpr: folded where the argument is
// a constant); the step itself never touches floating point.
#pragma once

#include <bit>
#include <compare>  // operator<=>'s std::strong_ordering (not every libstdc++ brings it in)
#include <cstdint>
#include <limits>
#include <type_traits>

#include "vforce/fixed/saturation_events.hpp"
#include "vforce/fixed/wide_int.hpp"

namespace vforce::fixed {

template <typename Raw, int FractionBits>
class Q {
  static_assert(std::is_same_v<Raw, std::int32_t> || std::is_same_v<Raw, std::int64_t>,
                "Q holds an int32_t or an int64_t");
  static constexpr int kBits = std::numeric_limits<Raw>::digits + 1;
  static_assert(FractionBits >= 1 && FractionBits <= kBits - 2, "at least one integer and one fraction bit");

 public:
  using RawType = Raw;
  static constexpr int kFractionBits = FractionBits;
  static constexpr int kIntegerBits = kBits - 1 - FractionBits;  // besides the sign

  constexpr Q() = default;
  template <typename Integer>
    requires std::is_integral_v<Integer>
  constexpr explicit Q(Integer value) : raw_(from_integer(static_cast<std::int64_t>(value))) {}
  constexpr explicit Q(double value) : raw_(from_double(value)) {}
  constexpr explicit Q(float value) : raw_(from_double(static_cast<double>(value))) {}
  // Another format: rounded (fewer fraction bits) or exact (more), saturated and counted.
  template <typename OtherRaw, int OtherFractionBits>
  constexpr explicit Q(Q<OtherRaw, OtherFractionBits> other) : raw_(rescale<OtherFractionBits>(other.raw())) {}

  [[nodiscard]] static constexpr Q from_raw(Raw raw) {
    Q q;
    q.raw_ = raw;
    return q;
  }
  [[nodiscard]] constexpr Raw raw() const { return raw_; }

  // Exact for int32 formats; int64 ones round to double's 53 bits. For logs, tests and set-up.
  // Rounded to nearest, ties to even, as a conversion instruction would. Assembled from the bits
  // with integer operations (libgcc's __aeabi_l2d takes operand-dependent paths, and a torque goes
  // to the HAL as a double every tick).
  [[nodiscard]] constexpr explicit operator double() const {
    const std::uint64_t magnitude = magnitude_of(raw_);
    const int width = bit_width64(magnitude);  // 0 … 64
    // 53 significant bits: shifted up (exact) or down (rounded).
    const int up = clamp_int(53 - width, 0, 53);
    const int down = clamp_int(width - 53, 0, 11);
    const std::uint64_t below = magnitude & ((std::uint64_t{1} << down) - 1);
    const std::uint64_t half = (std::uint64_t{1} << down) >> 1;  // 0 when down = 0
    std::uint64_t mantissa = (magnitude >> down) << up;
    const bool round_up = (below > half) | ((below == half) & (half != 0) & ((mantissa & 1u) != 0));
    mantissa += static_cast<std::uint64_t>(round_up);
    const std::uint64_t carried = mantissa >> 53;  // rounding reached 2^53: one more bit of exponent
    mantissa >>= carried;
    const auto biased = static_cast<std::uint64_t>(width - 1 - FractionBits + 1023) + carried;
    const std::uint64_t sign = static_cast<std::uint64_t>(raw_ < 0) << 63;
    const std::uint64_t bits = sign | (biased << 52) | (mantissa & ((std::uint64_t{1} << 52) - 1));
    return std::bit_cast<double>(select<std::uint64_t>(magnitude == 0, 0u, bits));
  }
  [[nodiscard]] constexpr explicit operator float() const { return static_cast<float>(static_cast<double>(*this)); }

  [[nodiscard]] static constexpr Q max() { return from_raw(std::numeric_limits<Raw>::max()); }
  [[nodiscard]] static constexpr Q lowest() { return from_raw(std::numeric_limits<Raw>::min()); }
  [[nodiscard]] static constexpr Q lsb() { return from_raw(Raw{1}); }

  [[nodiscard]] friend constexpr Q operator+(Q a, Q b) {
    Raw sum{};
    const bool overflow = __builtin_add_overflow(a.raw_, b.raw_, &sum);
    return from_raw(saturate_if(overflow, a.raw_ < 0, sum));
  }
  [[nodiscard]] friend constexpr Q operator-(Q a, Q b) {
    Raw difference{};
    const bool overflow = __builtin_sub_overflow(a.raw_, b.raw_, &difference);
    return from_raw(saturate_if(overflow, a.raw_ < 0, difference));
  }
  [[nodiscard]] friend constexpr Q operator-(Q a) { return Q{} - a; }
  [[nodiscard]] friend constexpr Q operator+(Q a) { return a; }
  [[nodiscard]] friend constexpr Q operator*(Q a, Q b) {
    return from_raw(Wide<Raw>::multiply_shift_round(a.raw_, b.raw_, FractionBits));
  }
  [[nodiscard]] friend constexpr Q operator/(Q a, Q b) {
    return from_raw(Wide<Raw>::shift_divide_round(a.raw_, b.raw_, FractionBits));
  }
  constexpr Q& operator+=(Q b) { return *this = *this + b; }
  constexpr Q& operator-=(Q b) { return *this = *this - b; }
  constexpr Q& operator*=(Q b) { return *this = *this * b; }
  constexpr Q& operator/=(Q b) { return *this = *this / b; }

  [[nodiscard]] friend constexpr bool operator==(Q a, Q b) { return a.raw_ == b.raw_; }
  [[nodiscard]] friend constexpr auto operator<=>(Q a, Q b) { return a.raw_ <=> b.raw_; }

 private:
  [[nodiscard]] static constexpr Raw saturate_if(bool overflow, bool negative, Raw value) {
    count_saturation(overflow);
    const Raw bound = select(negative, std::numeric_limits<Raw>::min(), std::numeric_limits<Raw>::max());
    return select(overflow, bound, value);
  }
  [[nodiscard]] static constexpr Raw from_integer(std::int64_t value) {
    constexpr auto kMax = std::numeric_limits<Raw>::max() >> FractionBits;
    constexpr auto kMin = std::numeric_limits<Raw>::min() >> FractionBits;
    const bool high = static_cast<std::int64_t>(value) > static_cast<std::int64_t>(kMax);
    const bool low = static_cast<std::int64_t>(value) < static_cast<std::int64_t>(kMin);
    count_saturation(high || low);
    if (high) return std::numeric_limits<Raw>::max();
    if (low) return std::numeric_limits<Raw>::min();
    return static_cast<Raw>(static_cast<Raw>(value) * Wide<Raw>::power_of_two(FractionBits));
  }
  // Round to nearest, ties up; NaN counts as a saturation and becomes 0. From the IEEE-754 bits,
  // with integer operations and selects only: no 32-bit Arm core converts a double to a 64-bit
  // integer in hardware (libgcc's __aeabi_d2lz branches on the value), an FPU-less one converts
  // nothing, and so the conversion of a sample costs the same on every target and every value.
  [[nodiscard]] static constexpr Raw from_double(double value) {
    const auto bits = std::bit_cast<std::uint64_t>(value);
    const bool negative = (bits >> 63) != 0;
    const int exponent = static_cast<int>((bits >> 52) & 0x7FFu);
    const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
    const bool special = exponent == 0x7FF;  // ±∞ or NaN
    const bool nan = special & (fraction != 0);
    const bool normal = exponent != 0;
    const std::uint64_t mantissa = fraction | (static_cast<std::uint64_t>(normal) << 52);
    // |value|·2^F = mantissa·2^e (a subnormal's exponent field 0 stands for 1).
    const int e = max_int(exponent, 1) - 1075 + FractionBits;
    // e ≥ 0 only for a normal value (mantissa < 2^53): its shift fits 64 bits up to e = 11, where
    // only −2^63 (lowest() of int64) is in range.
    const int up = clamp_int(e, 0, 11);
    const std::uint64_t shifted_up = mantissa << up;
    // e < 0: floor(mantissa/2^d) and the remainder's rounding; from d = 63 on the quotient is 0 and
    // the remainder (mantissa < 2^53) stays below half: 0, as it must be.
    const int down = clamp_int(-e, 1, 63);
    const std::uint64_t quotient = mantissa >> down;
    const std::uint64_t remainder = mantissa & ((std::uint64_t{1} << down) - 1);
    const std::uint64_t half = std::uint64_t{1} << (down - 1);
    // Ties towards +∞: a positive value's magnitude rounds up at half, a negative one's above it.
    const bool round_up = (remainder > half) | (!negative & (remainder == half));
    const std::uint64_t magnitude = select(e >= 0, shifted_up, quotient + static_cast<std::uint64_t>(round_up));
    // The largest magnitude of each sign: max() and |lowest()| = max() + 1.
    const auto limit = static_cast<std::uint64_t>(std::numeric_limits<Raw>::max()) + static_cast<std::uint64_t>(negative);
    const bool overflow = special | (e > 11) | (magnitude > limit);
    count_saturation(nan | overflow);
    const std::uint64_t sign = 0u - static_cast<std::uint64_t>(negative);
    const auto in_range = static_cast<Raw>(static_cast<std::make_signed_t<std::uint64_t>>((magnitude ^ sign) - sign));
    const Raw bound = select(negative, std::numeric_limits<Raw>::min(), std::numeric_limits<Raw>::max());
    return select(nan, Raw{0}, select(overflow, bound, in_range));
  }
  template <int OtherFractionBits, typename OtherRaw>
  [[nodiscard]] static constexpr Raw rescale(OtherRaw raw) {
    return Wide<Raw>::template rescale<OtherRaw>(raw, OtherFractionBits, FractionBits);
  }

  Raw raw_ = 0;
};

template <typename T>
inline constexpr bool kIsQ = false;
template <typename Raw, int F>
inline constexpr bool kIsQ<Q<Raw, F>> = true;

// x·2^shift: exact for shift ≥ 0 up to saturation (counted), rounded to nearest (ties up) for
// shift < 0, 0 beyond the format. A shift by a computed amount, not a branch.
template <typename Raw, int F>
[[nodiscard]] constexpr Q<Raw, F> scaled_by_power_of_two(Q<Raw, F> x, int shift) {
  constexpr int kBits = std::numeric_limits<Raw>::digits + 1;
  const Raw raw = x.raw();
  // Up: exact unless beyond the format (held and counted).
  const int up = clamp_int(shift, 0, kBits - 1);
  const Raw limit = std::numeric_limits<Raw>::max() >> up;
  const bool high = raw > limit;
  const bool low = raw < -limit - 1;
  const auto shifted_up = static_cast<Raw>(static_cast<std::make_unsigned_t<Raw>>(raw) << up);
  const Raw held = select(high, std::numeric_limits<Raw>::max(), select(low, std::numeric_limits<Raw>::min(), shifted_up));
  // Down: floor(raw/2^down + ½) = (raw >> down) + bit (down − 1); from down = kBits on,
  // |raw|/2^down < ½ and the result is 0.
  const int down = clamp_int(-shift, 1, kBits - 1);
  const auto rounded = static_cast<Raw>((raw >> down) + ((raw >> (down - 1)) & 1));
  const Raw shifted_down = select(-shift >= kBits, Raw{0}, rounded);
  count_saturation((shift > 0) & (high | low));
  // Both computed, one kept by the sign of the shift as a mask (a select on `shift >= 0` became
  // a branch around one of the two).
  return Q<Raw, F>::from_raw(select_by_mask<Raw>(sign_mask(static_cast<Raw>(shift)), shifted_down, held));
}

// The shift that brings a magnitude of `raw` into [½, 1): the s with 2^(F−1) ≤ |raw|·2^s < 2^F
// (s = F for 0). Bit width by count-leading-zeros: no loop.
template <typename Raw, int F>
[[nodiscard]] constexpr int normalising_shift(Raw magnitude_raw) {
  using Unsigned = std::make_unsigned_t<Raw>;
  const auto magnitude = static_cast<std::uint64_t>(static_cast<Unsigned>(magnitude_raw));
  return F - bit_width64(magnitude);  // 0 has width 0: F
}

// Seconds from a count of nanoseconds, ns·2^F/10⁹ rounded: by one multiply with 2^(F+s)/10⁹ (s
// the largest shift that keeps it below 2^63) instead of a division, for int64 formats of up
// to 40 fraction bits. Its error before the rounding is below |ns|/2^(s+1) LSB: 4·10⁻⁴ LSB at an
// hour (3.6·10¹² ns) in Q23.40.
template <int F>
[[nodiscard]] constexpr Q<std::int64_t, F> from_nanoseconds(std::int64_t ns) {
  static_assert(F >= 1 && F <= 40, "2^(F+52)/10^9 must stay below 2^63");
  constexpr int kShift = 92 - F;
  constexpr Quotient64 kDivided = divide_128_by_64(U128{std::uint64_t{1} << (F + kShift - 64), 0}, 1'000'000'000u);
  constexpr auto kMultiplier = static_cast<std::int64_t>(kDivided.quotient + (2 * kDivided.remainder >= 1'000'000'000u));
  return Q<std::int64_t, F>::from_raw(Wide<std::int64_t>::multiply_shift_round(ns, kMultiplier, kShift));
}

// The formats the controller is built with (see docs/fixed-point.md for the ranges behind them).
using Q23_40 = Q<std::int64_t, 40>;  // ±8.4e6, LSB 9.1e−13

}  // namespace vforce::fixed

// What std::numeric_limits says of a Q: exact, bounded, no infinity or NaN; max_exponent 0 marks a
// range below double's (code that checks a double against a scalar's range compares with max()).
template <typename Raw, int F>
class std::numeric_limits<vforce::fixed::Q<Raw, F>> {
  using Q = vforce::fixed::Q<Raw, F>;

 public:
  static constexpr bool is_specialized = true;
  static constexpr bool is_signed = true;
  static constexpr bool is_integer = false;
  static constexpr bool is_exact = true;
  static constexpr bool has_infinity = false;
  static constexpr bool has_quiet_NaN = false;
  static constexpr bool has_signaling_NaN = false;
  static constexpr bool is_iec559 = false;
  static constexpr bool is_bounded = true;
  static constexpr bool is_modulo = false;
  static constexpr int digits = std::numeric_limits<Raw>::digits;
  static constexpr int radix = 2;
  static constexpr int max_exponent = 0;
  static constexpr int min_exponent = 0;
  static constexpr Q min() noexcept { return Q::lsb(); }
  static constexpr Q max() noexcept { return Q::max(); }
  static constexpr Q lowest() noexcept { return Q::lowest(); }
  static constexpr Q epsilon() noexcept { return Q::lsb(); }
  static constexpr Q round_error() noexcept { return Q::from_raw(Raw{1}); }
};
