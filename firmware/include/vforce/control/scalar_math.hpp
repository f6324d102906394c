// The few functions of a scalar the core needs beyond + − × ÷, for each scalar it is built with:
// float and double through <cmath>, fixed point (vforce/fixed) through its own fixed-cost
// versions. Called by these names so that one template serves every scalar.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "vforce/hal/seconds_ns.hpp"
#include "vforce/fixed/q.hpp"
#include "vforce/fixed/q_eigen.hpp"
#include "vforce/fixed/q_functions.hpp"

namespace vforce::control {

template <typename Scalar>
inline constexpr bool kFixedPoint = fixed::kIsQ<Scalar>;

// Fixed point has no NaN or infinity: every value is finite (its overflow saturates, counted).
template <typename Scalar>
[[nodiscard]] inline bool is_finite(Scalar x) {
  if constexpr (kFixedPoint<Scalar>) {
    static_cast<void>(x);
    return true;
  } else {
    return std::isfinite(x);
  }
}

template <typename Scalar>
[[nodiscard]] inline Scalar absolute(Scalar x) {
  if constexpr (kFixedPoint<Scalar>) {
    return fixed::abs(x);
  } else {
    return std::fabs(x);
  }
}

template <typename Scalar>
[[nodiscard]] inline Scalar square_root(Scalar x) {
  if constexpr (kFixedPoint<Scalar>) {
    return fixed::sqrt(x);
  } else {
    return std::sqrt(x);
  }
}

// A time in seconds from a count of nanoseconds (a tick's time, its Δt), and the magnitude of a
// planar force: in float and double through double, as the HAL delivers them; in fixed point
// from the integer time and in the format (no floating-point work in a fixed-point tick).
template <typename Scalar>
[[nodiscard]] inline Scalar seconds_of_ns(std::int64_t ns) {
  if constexpr (kFixedPoint<Scalar>) {
    return fixed::from_nanoseconds<Scalar::kFractionBits>(ns);
  } else {
    return Scalar(hal::ns_to_seconds(ns));
  }
}
// (Not std::hypot: it branches on its arguments' size; a force sensor's range cannot overflow.)
template <typename Scalar>
[[nodiscard]] inline Scalar planar_magnitude(double x, double y) {
  if constexpr (kFixedPoint<Scalar>) {
    const Scalar qx(x);
    const Scalar qy(y);
    return fixed::sqrt(qx * qx + qy * qy);
  } else {
    return Scalar(std::sqrt(x * x + y * y));
  }
}

// For logs and set-up: the value as a double (exact for float, and for the int32 fixed formats).
template <typename Scalar>
[[nodiscard]] inline double to_double(Scalar x) {
  return static_cast<double>(x);
}

}  // namespace vforce::control
