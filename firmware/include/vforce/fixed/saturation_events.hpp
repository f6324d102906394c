// The count of fixed-point results that were held at a format's bound (Q's saturation). One
// counter per thread on hosted targets (the sweep may run draws on threads), one per program on
// bare metal (a single control loop; thread_local would need TLS support from the start-up code).
// The controller reads it around each step and reports the difference.
#pragma once

#include <cstdint>
#include <type_traits>

#if defined(__STDC_HOSTED__) && __STDC_HOSTED__ && !(defined(__arm__) && !defined(__linux__))
#define VFORCE_FIXED_THREAD_LOCAL thread_local
#else
#define VFORCE_FIXED_THREAD_LOCAL
#endif

namespace vforce::fixed {

namespace detail {
struct SaturationCounter {
  static inline VFORCE_FIXED_THREAD_LOCAL std::uint32_t events = 0;
};
}  // namespace detail

// Adds one if `saturated` (no branch). Wraps after 2^32 events: a reader compares differences.
constexpr void count_saturation(bool saturated) {
  if (!std::is_constant_evaluated()) detail::SaturationCounter::events += static_cast<std::uint32_t>(saturated);
}
[[nodiscard]] inline std::uint32_t saturation_events() { return detail::SaturationCounter::events; }

}  // namespace vforce::fixed
