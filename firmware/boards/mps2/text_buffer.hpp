// A fixed-capacity line builder for result lines printed by semihosting, e.g.
// `step_insns min 7960 max 8000`. No heap and no printf: newlib's stdio allocates its buffers and
// pulls in much of the C library; this formats integers, hex and fixed-point itself. The storage
// is a member array, so a TextBuffer declared static (or as a global) has static storage and
// costs no stack. Text that does not fit is cut off and truncated() reports it; the buffer is
// always NUL-terminated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "semihosting.hpp"

namespace vforce::board::mps2 {

template <std::size_t CapacityChars>
class TextBuffer {
 public:
  static_assert(CapacityChars > 0, "a TextBuffer holds at least one character");

  // The largest `decimals` append_fixed() honours: 10^17 still fits a uint64 with room for the
  // rounding carry, and a double has only about 17 significant digits anyway.
  static constexpr int kMaxDecimals = 17;

  [[nodiscard]] const char* c_str() const { return text_; }
  [[nodiscard]] std::size_t size() const { return length_; }
  [[nodiscard]] static constexpr std::size_t capacity() { return CapacityChars; }
  [[nodiscard]] bool truncated() const { return truncated_; }

  void clear() {
    length_ = 0;
    text_[0] = '\0';
    truncated_ = false;
  }

  TextBuffer& append_char(char character) {
    if (length_ < CapacityChars) {
      text_[length_] = character;
      ++length_;
      text_[length_] = '\0';
    } else {
      truncated_ = true;
    }
    return *this;
  }

  TextBuffer& append(const char* text) {
    if (text == nullptr) {
      return append("(null)");
    }
    for (; *text != '\0'; ++text) {
      append_char(*text);
    }
    return *this;
  }

  TextBuffer& append_uint(std::uint64_t value) {
    char digits[20];  // 2^64 - 1 has 20 decimal digits
    std::size_t count = 0;
    do {
      digits[count] = static_cast<char>('0' + static_cast<int>(value % 10u));
      ++count;
      value /= 10u;
    } while (value != 0);
    while (count > 0) {
      --count;
      append_char(digits[count]);
    }
    return *this;
  }

  TextBuffer& append_int(std::int64_t value) {
    if (value < 0) {
      append_char('-');
      // Negate in unsigned arithmetic: -INT64_MIN does not fit an int64.
      return append_uint(0u - static_cast<std::uint64_t>(value));
    }
    return append_uint(static_cast<std::uint64_t>(value));
  }

  // 0x and eight digits, the way register values (CFSR, HFSR, addresses) are read.
  TextBuffer& append_hex(std::uint32_t value) { return append("0x").append_hex_digits(value, 8); }

  // The low `digits` hexadecimal digits of value (at most 16), lower case, no prefix.
  TextBuffer& append_hex_digits(std::uint64_t value, int digits) {
    for (int shift_bits = 4 * (digits > 16 ? 16 : digits) - 4; shift_bits >= 0; shift_bits -= 4) {
      const auto nibble = static_cast<unsigned>((value >> shift_bits) & 0xFu);
      append_char(static_cast<char>(nibble < 10u ? '0' + static_cast<int>(nibble)
                                                 : 'a' + static_cast<int>(nibble - 10u)));
    }
    return *this;
  }

  // `value` with `decimals` digits after the point, rounded half away from zero: "-3.25", "nan",
  // "inf", "-inf". Magnitudes of 1e19 and above (beyond a uint64 integer part) print as
  // mantissa and exponent, "1.50e+20". The digits are exact to about 15 significant figures (the
  // fraction is scaled in double arithmetic). A float argument must be cast (-Wdouble-promotion).
  TextBuffer& append_fixed(double value, int decimals) {
    if (value != value) {
      return append("nan");
    }
    if (value < 0.0) {
      append_char('-');
      value = -value;
    }
    if (value > std::numeric_limits<double>::max()) {
      return append("inf");
    }
    if (decimals < 0) {
      decimals = 0;
    }
    if (decimals > kMaxDecimals) {
      decimals = kMaxDecimals;
    }
    constexpr double kLargestFixed = 1e19;  // below 2^64 = 1.8e19
    if (value >= kLargestFixed) {
      int exponent = 0;
      while (value >= 10.0) {
        value /= 10.0;
        ++exponent;
      }
      append_fixed(value, decimals);
      append("e+");
      return append_uint(static_cast<std::uint64_t>(exponent));
    }

    std::uint64_t scale = 1;
    for (int i = 0; i < decimals; ++i) {
      scale *= 10u;
    }
    auto integer_part = static_cast<std::uint64_t>(value);  // truncates; value >= 0
    const double fraction = value - static_cast<double>(integer_part);
    auto fraction_scaled = static_cast<std::uint64_t>(fraction * static_cast<double>(scale) + 0.5);
    if (fraction_scaled >= scale) {  // rounding carried into the integer part (0.999 -> 1.00)
      fraction_scaled -= scale;
      ++integer_part;
    }
    append_uint(integer_part);
    if (decimals > 0) {
      append_char('.');
      // Leading zeros of the fraction: the digits of fraction_scaled, padded to `decimals`.
      for (std::uint64_t place = scale / 10u; place > 0; place /= 10u) {
        append_char(static_cast<char>('0' + static_cast<int>((fraction_scaled / place) % 10u)));
      }
    }
    return *this;
  }

  // Writes the text by semihosting and empties the buffer. A line needs its own '\n'.
  void flush() {
    semihosting::write0(text_);
    clear();
  }

 private:
  char text_[CapacityChars + 1] = {};
  std::size_t length_ = 0;
  bool truncated_ = false;
};

}  // namespace vforce::board::mps2
