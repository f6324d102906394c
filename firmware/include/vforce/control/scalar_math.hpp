// The few functions of a scalar the core needs beyond + − × ÷, for each scalar it is built with:
// float and double through <cmath>, fixed point (vforce/fixed) through its own fixed-cost
// versions. Called by these names so that one template serves every scalar.
#pragma once

#include <cmath>
#include <type_traits>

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

// For logs and set-up: the value as a double (exact for float, and for the int32 fixed formats).
template <typename Scalar>
[[nodiscard]] inline double to_double(Scalar x) {
  return static_cast<double>(x);
}

}  // namespace vforce::control
