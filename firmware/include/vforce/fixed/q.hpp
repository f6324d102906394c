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
  [[nodiscard]] constexpr explicit operator double() const {
    return static_cast<double>(raw_) / static_cast<double>(Wide<Raw>::power_of_two(FractionBits));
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
    const Raw bound = negative ? std::numeric_limits<Raw>::min() : std::numeric_limits<Raw>::max();
    return overflow ? bound : value;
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
  // Round to nearest, ties up; NaN counts as a saturation and becomes 0.
  [[nodiscard]] static constexpr Raw from_double(double value) {
    const double scaled = value * static_cast<double>(Wide<Raw>::power_of_two(FractionBits));
    // 2^(kBits−1) is exact in double: the first value beyond the format.
    const double limit = static_cast<double>(std::numeric_limits<Raw>::max() / 2 + 1) * 2.0;
    if (!(scaled == scaled)) {
      count_saturation(true);
      return 0;
    }
    if (scaled >= limit - 0.5) {
      count_saturation(true);
      return std::numeric_limits<Raw>::max();
    }
    if (scaled < -limit - 0.5) {
      count_saturation(true);
      return std::numeric_limits<Raw>::min();
    }
    // floor(scaled + 0.5) without <cmath> (constexpr), and without forming scaled + 0.5, which
    // double rounds: 0.5 − 2^−54 + 0.5 becomes 1, and an odd integer in [2^52, 2^53) plus 0.5 is
    // a tie that goes to the even neighbour. Truncation towards zero instead, then the fraction
    // (scaled − trunc(scaled), always exact) moves it by one where it is half or more away.
    auto truncated = static_cast<std::int64_t>(scaled);
    const double fraction = scaled - static_cast<double>(truncated);  // in (−1, 1)
    truncated += static_cast<std::int64_t>(fraction >= 0.5) - static_cast<std::int64_t>(fraction < -0.5);
    if (truncated > static_cast<std::int64_t>(std::numeric_limits<Raw>::max())) {
      count_saturation(true);
      return std::numeric_limits<Raw>::max();
    }
    return static_cast<Raw>(truncated);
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
  if (shift >= 0) {
    const int up = shift < kBits - 1 ? shift : kBits - 1;
    const Raw limit = std::numeric_limits<Raw>::max() >> up;
    const bool high = raw > limit;
    const bool low = raw < -limit - 1;
    count_saturation(high || low);
    const auto shifted = static_cast<Raw>(static_cast<std::make_unsigned_t<Raw>>(raw) << up);
    return Q<Raw, F>::from_raw(high ? std::numeric_limits<Raw>::max() : (low ? std::numeric_limits<Raw>::min() : shifted));
  }
  // floor(raw/2^down + ½) = (raw >> down) + bit (down − 1); from down = kBits on, |raw|/2^down
  // < ½ and the result is 0.
  const int down = -shift < kBits - 1 ? -shift : kBits - 1;
  const auto rounded = static_cast<Raw>((raw >> down) + ((raw >> (down - 1)) & 1));
  return Q<Raw, F>::from_raw(-shift >= kBits ? Raw{0} : rounded);
}

// The shift that brings a magnitude of `raw` into [½, 1): the s with 2^(F−1) ≤ |raw|·2^s < 2^F
// (s = F for 0). Bit width by count-leading-zeros: no loop.
template <typename Raw, int F>
[[nodiscard]] constexpr int normalising_shift(Raw magnitude_raw) {
  using Unsigned = std::make_unsigned_t<Raw>;
  const auto magnitude = static_cast<Unsigned>(magnitude_raw);
  const int width = static_cast<int>(std::bit_width(magnitude));
  return width == 0 ? F : F - width;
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
