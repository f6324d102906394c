// d̂(q): the controller's fixed estimate of the surface normal, for the planar two-link rig. It is
// the unit normal of the nominal surface Ψ̂(r) = sin(â·r1 + b̂) − r2 at the nominal forward
// kinematics ĥ(q). The network Ŵ_f·θ_f learns what this misses (17).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "vforce/control/fixed_cost_math.hpp"

namespace vforce::control {

template <typename Scalar>
class PlanarNominalNormal {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  PlanarNominalNormal() = default;
  PlanarNominalNormal(Scalar link1_m, Scalar link2_m, Scalar a_1_m, Scalar b_rad)
      : link1_m_(link1_m), link2_m_(link2_m), a_1_m_(a_1_m), b_rad_(b_rad) {}

  [[nodiscard]] Vec2 operator()(const Vec2& q_rad) const {
    const Scalar r1_m = link1_m_ * fixed_cost::cos(q_rad(0)) + link2_m_ * fixed_cost::cos(q_rad(0) + q_rad(1));
    // ∇Ψ̂ = (â·cos(â·r1 + b̂), −1): its norm is ≥ 1, so the division is always safe.
    const Vec2 gradient(a_1_m_ * fixed_cost::cos(a_1_m_ * r1_m + b_rad_), Scalar(-1));
    return gradient / gradient.norm();
  }

 private:
  Scalar link1_m_ = Scalar(0);
  Scalar link2_m_ = Scalar(0);
  Scalar a_1_m_ = Scalar(0);
  Scalar b_rad_ = Scalar(0);
};

}  // namespace vforce::control
