#include "vforce/model/arm_dynamics.hpp"

#include <algorithm>
#include <cmath>

namespace vforce::model {

ArmDynamics::ArmDynamics(const ArmParams& params) : params_(params) {
  const double l1 = params.link1_length_m;
  const double l2 = params.link2_length_m;
  const double m1 = params.link1_mass_kg;
  const double m2 = params.link2_mass_kg;
  const double lc1 = 0.5 * l1;
  const double lc2 = 0.5 * l2;
  const double inertia1 = m1 * l1 * l1 / 12.0;
  const double inertia2 = m2 * l2 * l2 / 12.0;
  m11_const_ = inertia1 + m1 * lc1 * lc1 + inertia2 + m2 * (l1 * l1 + lc2 * lc2);
  m12_const_ = inertia2 + m2 * lc2 * lc2;
  h_coupling_ = m2 * l1 * lc2;
  g1_moment_ = (m1 * lc1 + m2 * l1) * params.gravity_m_s2;
  g2_moment_ = m2 * lc2 * params.gravity_m_s2;
}

Eigen::Vector2d ArmDynamics::tool_position_m(const Eigen::Vector2d& q_rad) const {
  const double q12 = q_rad(0) + q_rad(1);
  return {params_.link1_length_m * std::cos(q_rad(0)) + params_.link2_length_m * std::cos(q12),
          params_.link1_length_m * std::sin(q_rad(0)) + params_.link2_length_m * std::sin(q12)};
}

Eigen::Matrix2d ArmDynamics::jacobian(const Eigen::Vector2d& q_rad) const {
  const double q12 = q_rad(0) + q_rad(1);
  const double l1 = params_.link1_length_m;
  const double l2 = params_.link2_length_m;
  Eigen::Matrix2d j;
  j << -l1 * std::sin(q_rad(0)) - l2 * std::sin(q12), -l2 * std::sin(q12),
      l1 * std::cos(q_rad(0)) + l2 * std::cos(q12), l2 * std::cos(q12);
  return j;
}

Eigen::Vector2d ArmDynamics::jacobian_dot_qdot(const Eigen::Vector2d& q_rad,
                                               const Eigen::Vector2d& dq_rad_s) const {
  // Centripetal acceleration of each link's tip: −l·ω²·(cos, sin).
  const double q12 = q_rad(0) + q_rad(1);
  const double w1 = dq_rad_s(0);
  const double w12 = dq_rad_s(0) + dq_rad_s(1);
  const double l1 = params_.link1_length_m;
  const double l2 = params_.link2_length_m;
  return {-l1 * std::cos(q_rad(0)) * w1 * w1 - l2 * std::cos(q12) * w12 * w12,
          -l1 * std::sin(q_rad(0)) * w1 * w1 - l2 * std::sin(q12) * w12 * w12};
}

Eigen::Matrix2d ArmDynamics::mass_matrix(const Eigen::Vector2d& q_rad) const {
  const double c2 = std::cos(q_rad(1));
  Eigen::Matrix2d m;
  m << m11_const_ + 2.0 * h_coupling_ * c2, m12_const_ + h_coupling_ * c2,
      m12_const_ + h_coupling_ * c2, m12_const_;
  return m;
}

Eigen::Matrix2d ArmDynamics::mass_matrix_dot(const Eigen::Vector2d& q_rad,
                                             const Eigen::Vector2d& dq_rad_s) const {
  const double dc2 = -std::sin(q_rad(1)) * dq_rad_s(1);  // d/dt cos(q2)
  Eigen::Matrix2d md;
  md << 2.0 * h_coupling_ * dc2, h_coupling_ * dc2, h_coupling_ * dc2, 0.0;
  return md;
}

Eigen::Matrix2d ArmDynamics::coriolis(const Eigen::Vector2d& q_rad,
                                      const Eigen::Vector2d& dq_rad_s) const {
  const double h = h_coupling_ * std::sin(q_rad(1));
  Eigen::Matrix2d c;
  c << -h * dq_rad_s(1), -h * (dq_rad_s(0) + dq_rad_s(1)), h * dq_rad_s(0), 0.0;
  return c;
}

Eigen::Vector2d ArmDynamics::gravity_torque_nm(const Eigen::Vector2d& q_rad) const {
  const double c1 = std::cos(q_rad(0));
  const double c12 = std::cos(q_rad(0) + q_rad(1));
  return {g1_moment_ * c1 + g2_moment_ * c12, g2_moment_ * c12};
}

Eigen::Vector2d ArmDynamics::friction_torque_nm(const Eigen::Vector2d& dq_rad_s) const {
  Eigen::Vector2d tau;
  for (Eigen::Index i = 0; i < 2; ++i) {
    const auto k = static_cast<std::size_t>(i);
    tau(i) = -params_.viscous_friction_nm_s_rad[k] * dq_rad_s(i) -
             params_.coulomb_friction_nm[k] * std::tanh(dq_rad_s(i) / params_.coulomb_smoothing_rad_s);
  }
  return tau;
}

Eigen::Vector2d ArmDynamics::limit_torque_nm(const Eigen::Vector2d& tau_nm) const {
  Eigen::Vector2d limited = tau_nm;
  for (Eigen::Index i = 0; i < 2; ++i) {
    const double limit = params_.torque_limit_nm[static_cast<std::size_t>(i)];
    if (limit > 0.0) limited(i) = std::clamp(limited(i), -limit, limit);
  }
  return limited;
}

double ArmDynamics::kinetic_energy_j(const Eigen::Vector2d& q_rad,
                                     const Eigen::Vector2d& dq_rad_s) const {
  return 0.5 * dq_rad_s.dot(mass_matrix(q_rad) * dq_rad_s);
}

double ArmDynamics::potential_energy_j(const Eigen::Vector2d& q_rad) const {
  // U with ∂U/∂q = g(q), zero at the horizontal pose.
  return g1_moment_ * std::sin(q_rad(0)) + g2_moment_ * std::sin(q_rad(0) + q_rad(1));
}

std::optional<Eigen::Vector2d> ArmDynamics::inverse_kinematics(const Eigen::Vector2d& r_m) const {
  const double l1 = params_.link1_length_m;
  const double l2 = params_.link2_length_m;
  const double cos_q2 = (r_m.squaredNorm() - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  if (!(std::abs(cos_q2) < 1.0)) return std::nullopt;  // also rejects NaN
  const double q2 = std::acos(cos_q2);
  const double q1 = std::atan2(r_m(1), r_m(0)) - std::atan2(l2 * std::sin(q2), l1 + l2 * cos_q2);
  return Eigen::Vector2d{q1, q2};
}

}  // namespace vforce::model
