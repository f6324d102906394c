// The constraint surface Ψ(r) = sin(a·r1 + b) − r2 = 0. The base is on the Ψ > 0 side, and
// d = ∇Ψ/‖∇Ψ‖ points there: the surface pushes the tool along +d with λ ≥ 0.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "vforce/model/rig_params.hpp"

namespace vforce::model {

class Surface {
 public:
  explicit Surface(const SurfaceParams& params) : params_(params) {}

  [[nodiscard]] double psi(const Eigen::Vector2d& r_m) const {
    return std::sin(params_.a_1_m * r_m(0) + params_.b_rad) - r_m(1);
  }
  // ∂Ψ/∂r as a column [1/m·m = 1, 1].
  [[nodiscard]] Eigen::Vector2d gradient(const Eigen::Vector2d& r_m) const {
    return {params_.a_1_m * std::cos(params_.a_1_m * r_m(0) + params_.b_rad), -1.0};
  }
  // ∂²Ψ/∂r² [1/m]: only the r1r1 entry is non-zero.
  [[nodiscard]] Eigen::Matrix2d hessian(const Eigen::Vector2d& r_m) const {
    Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
    h(0, 0) = -params_.a_1_m * params_.a_1_m * std::sin(params_.a_1_m * r_m(0) + params_.b_rad);
    return h;
  }
  // Unit normal d(r); ‖∇Ψ‖ ≥ 1 because ∂Ψ/∂r2 = −1, so this never divides by zero.
  [[nodiscard]] Eigen::Vector2d normal(const Eigen::Vector2d& r_m) const {
    return gradient(r_m).normalized();
  }
  // The point of the surface at r1.
  [[nodiscard]] Eigen::Vector2d point_at(double r1_m) const {
    return {r1_m, std::sin(params_.a_1_m * r1_m + params_.b_rad)};
  }

 private:
  SurfaceParams params_;
};

}  // namespace vforce::model
