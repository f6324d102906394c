// The double-width integer steps behind Q: a product rounded back by a shift, a shifted dividend
// divided, a change of format. Everything is exact before the one rounding, and written with
// integer operations that every target has (32×32→64 multiplies on a 32-bit core), so the result
// is the same bit for bit on every target. None branches on the data: the division runs a fixed
// number of shift-and-subtract steps, and saturation is a select.
#pragma once

#include <bit>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "vforce/fixed/saturation_events.hpp"

namespace vforce::fixed {

// Selects by masks. GCC turns a ternary (or a return under an if) whose arm has work to skip
// into a branch on Thumb-2; a mask leaves it nothing to skip. It also sees through a mask made
// from a comparison's bool (0 − b) where the select is nested: masks from sign bits it keeps.
template <typename T>
[[nodiscard]] constexpr std::make_unsigned_t<T> sign_mask(T v) {  // all ones where v < 0
  return static_cast<std::make_unsigned_t<T>>(v >> std::numeric_limits<T>::digits);
}
// All ones where a < b, else 0, for any two values: the sign of a − b, corrected where that
// difference overflows (the signs differ: then a's sign decides). Hacker's Delight 2–12.
template <typename T>
[[nodiscard]] constexpr std::make_unsigned_t<T> less_mask(T a, T b) {
  using U = std::make_unsigned_t<T>;
  const auto ua = static_cast<U>(a);
  const auto ub = static_cast<U>(b);
  const U difference = ua - ub;
  return sign_mask(static_cast<T>(difference ^ ((ua ^ ub) & (difference ^ ua))));
}
template <typename T>
[[nodiscard]] constexpr T select_by_mask(std::make_unsigned_t<T> mask, T if_set, T if_clear) {
  using U = std::make_unsigned_t<T>;
  return static_cast<T>(static_cast<U>(if_clear) ^ ((static_cast<U>(if_set) ^ static_cast<U>(if_clear)) & mask));
}
template <typename T>
[[nodiscard]] constexpr T select(bool condition, T if_true, T if_false) {
  using U = std::make_unsigned_t<T>;
  return select_by_mask<T>(U{0} - static_cast<U>(condition), if_true, if_false);
}
// |v| of a two's complement integer, as unsigned (|lowest| fits): flip and add one by the sign.
template <typename T>
[[nodiscard]] constexpr std::uint64_t magnitude_of(T v) {
  const auto sign = static_cast<std::uint64_t>(static_cast<std::int64_t>(v) >> 63);
  return (static_cast<std::uint64_t>(static_cast<std::int64_t>(v)) ^ sign) - sign;
}

// The smaller and the larger of two small ints (|a − b| < 2^31), and a clamp, by the sign of the
// difference: GCC compiles a ternary on them, even select(), to a branch where it nests.
[[nodiscard]] constexpr int min_int(int a, int b) {
  const int d = a - b;
  return b + (d & (d >> 31));
}
[[nodiscard]] constexpr int max_int(int a, int b) {
  const int d = a - b;
  return a - (d & (d >> 31));
}
[[nodiscard]] constexpr int clamp_int(int v, int lo, int hi) { return min_int(max_int(v, lo), hi); }

// std::bit_width of a 64-bit value from its 32-bit halves, without a branch: on a 32-bit core
// GCC tests the high half and branches (CLZ of a 32-bit half needs none: 0 gives 32).
[[nodiscard]] constexpr int bit_width64(std::uint64_t v) {
  const int high = static_cast<int>(std::bit_width(static_cast<std::uint32_t>(v >> 32)));
  const int low = static_cast<int>(std::bit_width(static_cast<std::uint32_t>(v)));
  const int has_high = (high + 31) >> 5;  // 1 for a width of 1 … 32, 0 for 0
  return low + has_high * (high + 32 - low);
}

// An unsigned 128-bit integer as two halves (targets without __int128 have no wider type).
struct U128 {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
};

// a·b in full, unsigned, from four 32×32→64 products.
[[nodiscard]] constexpr U128 multiply_wide(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t a0 = a & 0xFFFFFFFFu;
  const std::uint64_t a1 = a >> 32;
  const std::uint64_t b0 = b & 0xFFFFFFFFu;
  const std::uint64_t b1 = b >> 32;
  const std::uint64_t p00 = a0 * b0;
  const std::uint64_t p01 = a0 * b1;
  const std::uint64_t p10 = a1 * b0;
  const std::uint64_t p11 = a1 * b1;
  const std::uint64_t middle = (p00 >> 32) + (p01 & 0xFFFFFFFFu) + (p10 & 0xFFFFFFFFu);  // < 2^34
  return {p11 + (p01 >> 32) + (p10 >> 32) + (middle >> 32), (middle << 32) | (p00 & 0xFFFFFFFFu)};
}

// a·b in full, two's complement: the unsigned product of the bit patterns, less b·2^64 where
// a < 0 and a·2^64 where b < 0. Those are masked by the sign bits: GCC turns `a < 0 ? ub : 0`
// into a branch on Thumb-2.
[[nodiscard]] constexpr U128 multiply_wide_signed(std::int64_t a, std::int64_t b) {
  const auto ua = static_cast<std::uint64_t>(a);
  const auto ub = static_cast<std::uint64_t>(b);
  U128 p = multiply_wide(ua, ub);
  p.hi -= (ub & (0u - (ua >> 63))) + (ua & (0u - (ub >> 63)));
  return p;
}

// Quotient and remainder of n / d for n < d·2^Steps (the caller checks), in Steps restoring
// steps; d ≥ 1. Unsigned N of 2·Steps bits at most (Steps = 32: N is uint64_t).
struct Quotient64 {
  std::uint64_t quotient;
  std::uint64_t remainder;
};
// n = n_hi·2^64 + n_lo with n_hi < d.
[[nodiscard]] constexpr Quotient64 divide_128_by_64(U128 n, std::uint64_t d) {
  std::uint64_t r = n.hi;
  std::uint64_t q = 0;
  for (int bit = 63; bit >= 0; --bit) {
    const std::uint64_t carry = r >> 63;  // r ≥ 2^63: the shifted r exceeds 64 bits, so ≥ d
    r = (r << 1) | ((n.lo >> bit) & 1u);
    const std::uint64_t take = carry | static_cast<std::uint64_t>(r >= d);
    r -= d & (0 - take);
    q = (q << 1) | take;
  }
  return {q, r};
}
// n < d·2^32.
[[nodiscard]] constexpr Quotient64 divide_64_by_32(std::uint64_t n, std::uint32_t d) {
  std::uint64_t r = n >> 32;
  std::uint64_t q = 0;
  for (int bit = 31; bit >= 0; --bit) {
    r = (r << 1) | ((n >> bit) & 1u);  // < 2·d < 2^33: no carry out of 64 bits
    const std::uint64_t take = static_cast<std::uint64_t>(r >= d);
    r -= d & (0 - take);
    q = (q << 1) | take;
  }
  return {q, r};
}

template <typename Raw>
struct Wide;

template <>
struct Wide<std::int32_t> {
  [[nodiscard]] static constexpr std::int32_t power_of_two(int bits) { return std::int32_t{1} << bits; }

  [[nodiscard]] static constexpr std::int32_t fit(std::int64_t value) {
    const std::uint64_t high = less_mask<std::int64_t>(std::numeric_limits<std::int32_t>::max(), value);
    const std::uint64_t low = less_mask<std::int64_t>(value, std::numeric_limits<std::int32_t>::min());
    count_saturation(((high | low) & 1u) != 0);
    return static_cast<std::int32_t>(select_by_mask<std::int64_t>(
        high, std::numeric_limits<std::int32_t>::max(),
        select_by_mask<std::int64_t>(low, std::numeric_limits<std::int32_t>::min(), value)));
  }
  // round(a·b / 2^shift), saturated. |a·b| ≤ 2^62: adding half an LSB cannot overflow.
  [[nodiscard]] static constexpr std::int32_t multiply_shift_round(std::int32_t a, std::int32_t b, int shift) {
    const std::int64_t product = static_cast<std::int64_t>(a) * b;
    return fit((product + (std::int64_t{1} << (shift - 1))) >> shift);
  }
  // round(a·2^shift / b), saturated; b = 0 saturates by a's sign (0/0 gives max()).
  [[nodiscard]] static constexpr std::int32_t shift_divide_round(std::int32_t a, std::int32_t b, int shift) {
    const bool negative = (a < 0) != (b < 0);
    const std::uint64_t n = magnitude(a) << shift;  // < 2^62
    const std::uint64_t d = magnitude(b);
    const bool too_big = (d == 0) | ((n >> 32) >= d);  // quotient ≥ 2^32
    const std::uint64_t safe_d = select<std::uint64_t>(too_big, 1u, d);
    const Quotient64 qr = divide_64_by_32(select<std::uint64_t>(too_big, 0u, n), static_cast<std::uint32_t>(safe_d));
    // Ties towards +∞: a positive quotient rounds up at 2r ≥ d, a negative one at 2r > d.
    const std::uint64_t twice_r = qr.remainder << 1;
    const bool up = (twice_r > safe_d) | (!negative & (twice_r == safe_d));
    const std::uint64_t rounded = qr.quotient + static_cast<std::uint64_t>(up);  // ≤ 2^32
    const std::uint64_t sign = 0u - static_cast<std::uint64_t>(negative);
    const auto value = static_cast<std::int64_t>((rounded ^ sign) - sign);
    count_saturation(too_big);
    // too_big divided 0: value is 0, and fit counts nothing more.
    const std::int32_t bound = select(negative, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max());
    return select(too_big, bound, fit(value));
  }
  // An int64 raw shifted up is first held just beyond int32 (where fit still saturates it the
  // same way): else rescale_to_int64 would saturate it at int64 and count, and fit count again.
  template <typename From>
  [[nodiscard]] static constexpr std::int32_t rescale(From raw, int from_bits, int to_bits) {
    constexpr std::int64_t kAbove = std::int64_t{std::numeric_limits<std::int32_t>::max()} + 1;
    constexpr std::int64_t kBelow = std::int64_t{std::numeric_limits<std::int32_t>::min()} - 1;
    auto v = static_cast<std::int64_t>(raw);
    if (to_bits > from_bits) v = select(v > kAbove, kAbove, select(v < kBelow, kBelow, v));
    return fit(rescale_to_int64(v, from_bits, to_bits));
  }
  [[nodiscard]] static constexpr std::uint64_t magnitude(std::int32_t v) { return magnitude_of(v); }
  // v·2^(to − from), rounded when that drops bits; saturated to int64 (and counted).
  [[nodiscard]] static constexpr std::int64_t rescale_to_int64(std::int64_t v, int from_bits, int to_bits) {
    if (to_bits >= from_bits) {
      const int up = to_bits - from_bits;
      const std::int64_t limit = std::numeric_limits<std::int64_t>::max() >> up;
      const bool high = v > limit;
      const bool low = v < -limit - 1;
      count_saturation(high || low);
      return select(high, std::numeric_limits<std::int64_t>::max(),
                    select(low, std::numeric_limits<std::int64_t>::min(),
                           static_cast<std::int64_t>(static_cast<std::uint64_t>(v) << up)));
    }
    const int down = from_bits - to_bits;  // floor(v/2^down + ½) = (v >> down) + bit (down − 1)
    return (v >> down) + ((v >> (down - 1)) & 1);
  }
};

template <>
struct Wide<std::int64_t> {
  [[nodiscard]] static constexpr std::int64_t power_of_two(int bits) { return std::int64_t{1} << bits; }

  // round(a·b / 2^shift), saturated. Where the compiler has a 128-bit integer (64-bit hosts and
  // aarch64) the product is one instruction; the result is the same as the four-multiply one's,
  // which 32-bit targets run (the two agree on every input: both are exact).
  [[nodiscard]] static constexpr std::int64_t multiply_shift_round(std::int64_t a, std::int64_t b, int shift) {
#if defined(__SIZEOF_INT128__)
    __extension__ using Int128 = __int128;
    const Int128 rounded = (static_cast<Int128>(a) * b + (Int128{1} << (shift - 1))) >> shift;
    const bool fits = rounded >= std::numeric_limits<std::int64_t>::min() && rounded <= std::numeric_limits<std::int64_t>::max();
    count_saturation(!fits);
    return fits ? static_cast<std::int64_t>(rounded)
                : (rounded < 0 ? std::numeric_limits<std::int64_t>::min() : std::numeric_limits<std::int64_t>::max());
#else
    return multiply_shift_round_portable(a, b, shift);
#endif
  }
  // The same with 32×32→64 multiplies only.
  [[nodiscard]] static constexpr std::int64_t multiply_shift_round_portable(std::int64_t a, std::int64_t b, int shift) {
    U128 p = multiply_wide_signed(a, b);
    const std::uint64_t half = std::uint64_t{1} << (shift - 1);
    const std::uint64_t lo = p.lo + half;
    p.hi += static_cast<std::uint64_t>(lo < half);  // carry
    p.lo = lo;
    // p / 2^shift fits in int64 when the bits from 63 + shift up are all the sign.
    const auto top = static_cast<std::int64_t>(p.hi) >> (shift - 1);
    const bool fits = top == 0 || top == -1;
    count_saturation(!fits);
    const std::uint64_t value = (p.lo >> shift) | (p.hi << (64 - shift));
    const std::int64_t bound = select(static_cast<std::int64_t>(p.hi) < 0, std::numeric_limits<std::int64_t>::min(),
                                      std::numeric_limits<std::int64_t>::max());
    return select(fits, static_cast<std::int64_t>(value), bound);
  }
  // round(a·2^shift / b), saturated; b = 0 saturates by a's sign (0/0 gives max()).
  [[nodiscard]] static constexpr std::int64_t shift_divide_round(std::int64_t a, std::int64_t b, int shift) {
    const bool negative = (a < 0) != (b < 0);
    const std::uint64_t ua = magnitude(a);
    const std::uint64_t d = magnitude(b);
    const U128 n{ua >> (64 - shift), ua << shift};
    const bool too_big = (d == 0) | (n.hi >= d);  // quotient ≥ 2^64
    const std::uint64_t safe_d = select<std::uint64_t>(too_big, 1u, d);
    const std::uint64_t keep = 0u - static_cast<std::uint64_t>(!too_big);
    const Quotient64 qr = divide_128_by_64(U128{n.hi & keep, n.lo & keep}, safe_d);
    // Ties towards +∞, as for int32. 2r may exceed 64 bits: compare r with d − r instead.
    const std::uint64_t rest = safe_d - qr.remainder;
    const bool up = (qr.remainder > rest) | (!negative & (qr.remainder == rest));
    const std::uint64_t rounded = qr.quotient + static_cast<std::uint64_t>(up);
    const bool wrapped = up & (rounded == 0);  // 2^64
    const std::uint64_t limit = (std::uint64_t{1} << 63) - static_cast<std::uint64_t>(!negative);
    const bool saturated = too_big | wrapped | (rounded > limit);
    count_saturation(saturated);
    const std::uint64_t sign = 0u - static_cast<std::uint64_t>(negative);
    const std::int64_t bound = select(negative, std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max());
    return select(saturated, bound, static_cast<std::int64_t>((rounded ^ sign) - sign));
  }
  template <typename From>
  [[nodiscard]] static constexpr std::int64_t rescale(From raw, int from_bits, int to_bits) {
    return Wide<std::int32_t>::rescale_to_int64(static_cast<std::int64_t>(raw), from_bits, to_bits);
  }
  [[nodiscard]] static constexpr std::uint64_t magnitude(std::int64_t v) { return magnitude_of(v); }
};

}  // namespace vforce::fixed
