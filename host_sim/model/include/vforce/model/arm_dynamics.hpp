// Rigid-body model of the planar two-link arm in a vertical plane, in closed form.
//   M(q)q̈ + C(q, q̇)q̇ + g(q) = τ + τ_friction + J_mᵀ(q)f
// C is the Christoffel form, so Ṁ − 2C is skew-symmetric (the paper's ½Ṁ + S with S skew).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "vforce/model/rig_params.hpp"

namespace vforce::model {

class ArmDynamics {
 public:
  explicit ArmDynamics(const ArmParams& params);

  // Forward kinematics r = h(q) [m] and its Jacobian J_m = ∂h/∂q [m/rad].
  [[nodiscard]] Eigen::Vector2d tool_position_m(const Eigen::Vector2d& q_rad) const;
  [[nodiscard]] Eigen::Matrix2d jacobian(const Eigen::Vector2d& q_rad) const;
  // J̇_m(q, q̇)·q̇ [m/s²]: the tool acceleration at q̈ = 0.
  [[nodiscard]] Eigen::Vector2d jacobian_dot_qdot(const Eigen::Vector2d& q_rad,
                                                  const Eigen::Vector2d& dq_rad_s) const;

  [[nodiscard]] Eigen::Matrix2d mass_matrix(const Eigen::Vector2d& q_rad) const;  // [kg·m²]
  [[nodiscard]] Eigen::Matrix2d mass_matrix_dot(const Eigen::Vector2d& q_rad,
                                                const Eigen::Vector2d& dq_rad_s) const;
  [[nodiscard]] Eigen::Matrix2d coriolis(const Eigen::Vector2d& q_rad,
                                         const Eigen::Vector2d& dq_rad_s) const;
  [[nodiscard]] Eigen::Vector2d gravity_torque_nm(const Eigen::Vector2d& q_rad) const;
  // Joint friction acting on the arm (opposes motion): −b·q̇ − F_c·tanh(q̇ / ε).
  [[nodiscard]] Eigen::Vector2d friction_torque_nm(const Eigen::Vector2d& dq_rad_s) const;
  // τ clipped to the joint torque limit (where one is set).
  [[nodiscard]] Eigen::Vector2d limit_torque_nm(const Eigen::Vector2d& tau_nm) const;

  [[nodiscard]] double kinetic_energy_j(const Eigen::Vector2d& q_rad,
                                        const Eigen::Vector2d& dq_rad_s) const;
  [[nodiscard]] double potential_energy_j(const Eigen::Vector2d& q_rad) const;

  // Joint angles that put the tool at r on the elbow branch q2 ∈ (0, π); empty when r is out of
  // reach or on the boundary of the workspace (a singular pose).
  [[nodiscard]] std::optional<Eigen::Vector2d> inverse_kinematics(const Eigen::Vector2d& r_m) const;

  [[nodiscard]] const ArmParams& params() const { return params_; }

 private:
  ArmParams params_;
  // Constant groups of the closed form (uniform rods, centre of mass at l/2, I = m·l²/12).
  double m11_const_;   // I1 + m1·lc1² + I2 + m2·(l1² + lc2²)       [kg·m²]
  double m12_const_;   // I2 + m2·lc2²                              [kg·m²]
  double h_coupling_;  // m2·l1·lc2                                 [kg·m²]
  double g1_moment_;   // (m1·lc1 + m2·l1)·g                        [N·m]
  double g2_moment_;   // m2·lc2·g                                  [N·m]
};

}  // namespace vforce::model
