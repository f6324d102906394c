// Seconds → nanoseconds of the HAL's int64 clocks, checked: the one conversion for every time that
// comes from outside (a file, an argument, a fault plan). NaN, ±∞ and anything beyond ±9.2e9 s
// (int64 nanoseconds end at ±2⁶³ ns ≈ 9.22e9 s, 292 years) are refused rather than converted: a
// double beyond int64 cast to it is undefined behaviour, in practice a time in the past.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

namespace vforce::hal {

inline constexpr double kMaxSecondsAsNs = 9.2e9;

[[nodiscard]] inline std::optional<std::int64_t> seconds_to_ns(double seconds) {
  if (!(std::fabs(seconds) <= kMaxSecondsAsNs)) return std::nullopt;  // NaN fails the comparison
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

}  // namespace vforce::hal
