// R·d̂ of (35)–(36) for two image features. The rotation R is chosen so that s_xNᵀ·R·d̂ = 0: the
// force action along R·d̂ then does no work against the cross term s_xN that the Lyapunov
// derivative (41) would otherwise keep. In the plane, R·d̂ is a unit vector orthogonal to s_xN;
// of the two, the one with (R·d̂)·d̂ ≥ 0 (the smaller rotation) is taken.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "vforce/control/adaptive_config.hpp"
#include "vforce/control/fixed_cost_math.hpp"

namespace vforce::control {

template <typename Scalar>
struct RotatedNormal {
  Eigen::Matrix<Scalar, 2, 1> direction;  // R·d̂ (unit)
  Scalar sin_angle;                       // of the rotation from d̂ to R·d̂ (d̂ × R·d̂)
  Scalar cos_angle;                       // (d̂ · R·d̂ ≥ 0)
  // The angle, in [−π/2, π/2]: for logs (libm's atan2 branches on its arguments; the control
  // step needs only the direction).
  [[nodiscard]] Scalar angle_rad() const { return std::atan2(sin_angle, cos_angle); }
};

// d_hat must be a unit vector. boundary is used by kSmoothed only: there the rotation is blended
// from I to the printed R by w = min(1, ‖s_xN‖ / boundary) (normalised linear interpolation, so
// the angle grows monotonically with w), because while tracking s_xN is tiny and its direction
// arbitrary, and the printed R then swings R·d̂ towards the tangent from one tick to the next.
template <typename Scalar>
[[nodiscard]] RotatedNormal<Scalar> rotate_normal(const Eigen::Matrix<Scalar, 2, 1>& d_hat,
                                                  const Eigen::Matrix<Scalar, 2, 1>& s_xn,
                                                  RotationMode mode, Scalar boundary) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  if (mode == RotationMode::kIdentity) return {d_hat, Scalar(0), Scalar(1)};  // (configuration)
  // Below this ‖s_xN‖ its direction is rounding noise: R = I (the printed law has no preference).
  // Computed either way and then selected, without a branch, so that the step costs the same
  // whatever s_xN is; the divisor stays ≥ the threshold, so the unused result is finite.
  const Scalar kNegligible = Scalar(1e-12);
  const Scalar s_norm = s_xn.norm();
  const Scalar negligible = static_cast<Scalar>(!(s_norm > kNegligible));  // 1 or 0
  const Scalar divisor = fixed_cost::maximum(s_norm, kNegligible);
  Vec2 orthogonal(-s_xn(1) / divisor, s_xn(0) / divisor);
  const bool farther = orthogonal.dot(d_hat) < Scalar(0);  // take the nearer of the two
  orthogonal = Vec2(fixed_cost::negate_if(orthogonal(0), farther), fixed_cost::negate_if(orthogonal(1), farther));

  Vec2 direction = orthogonal;
  if (mode == RotationMode::kSmoothed) {
    const Scalar w = fixed_cost::minimum(s_norm / boundary, Scalar(1));
    // ‖(1 − w)·d̂ + w·o‖ ≥ 1/√2 because d̂·o ≥ 0: the normalisation never divides by ~0.
    direction = ((Scalar(1) - w) * d_hat + w * orthogonal).normalized();
  }
  const Scalar kept = Scalar(1) - negligible;
  direction = negligible * d_hat + kept * direction;
  const Scalar cross = d_hat(0) * direction(1) - d_hat(1) * direction(0);
  return {direction, kept * cross, negligible + kept * d_hat.dot(direction)};
}

}  // namespace vforce::control
