// θ_d(q, q̇, q̇_r, q̈_r) of eq. (25), the activation of the network Ŵ_d·θ_d that stands in for
// M(q)q̈_r + C(q, q̇)q̇_r + g(q). The paper leaves θ_d's form open; we use the structure every
// rigid arm has, with RBFs of q where the unknown functions of q are:
//   M(q)q̈_r        = Σ_j M_·j(q)·q̈_rj            → θ(q)·q̈_rj           (n blocks of K)
//   C(q, q̇)q̇_r     = Σ_jk c_·jk(q)·q̇_k·q̇_rj      → θ(q)·q̇_k·q̇_rj       (n² blocks of K)
//   g(q)                                           → θ(q)                 (1 block of K)
// (C is linear in q̇ for a rigid arm.) Block order: q̈_r blocks j = 0…n−1, then q̇⊗q̇_r blocks in
// order (j, k) = (0,0), (0,1), …, (n−1,n−1), i.e. block index n + j·n + k, then gravity.
#pragma once

#include <Eigen/Core>

#include "vforce/control/network_weights.hpp"

namespace vforce::control {

// θ_d is θ(q) scaled block by block: block b = θ·factor_b. The factors, in block order. The
// controller works with them and θ directly (Ŵ_d·θ_d = Σ_b factor_b·Ŵ_d,b·θ), never forming θ_d.
template <typename Scalar, int Joints>
[[nodiscard]] Eigen::Matrix<Scalar, dynamics_regressor_blocks(Joints), 1> dynamics_regressor_factors(
    const Eigen::Matrix<Scalar, Joints, 1>& dq, const Eigen::Matrix<Scalar, Joints, 1>& dq_r,
    const Eigen::Matrix<Scalar, Joints, 1>& ddq_r) {
  Eigen::Matrix<Scalar, dynamics_regressor_blocks(Joints), 1> factors;
  for (int j = 0; j < Joints; ++j) factors(j) = ddq_r(j);
  for (int j = 0; j < Joints; ++j) {
    for (int k = 0; k < Joints; ++k) factors(Joints + j * Joints + k) = dq(k) * dq_r(j);
  }
  factors(Joints + Joints * Joints) = Scalar(1);
  return factors;
}

// θ_d itself (for tests and diagnostics).
template <typename Scalar, int Joints, int Neurons>
void dynamics_regressor(const Eigen::Matrix<Scalar, Neurons, 1>& theta,
                        const Eigen::Matrix<Scalar, Joints, 1>& dq,
                        const Eigen::Matrix<Scalar, Joints, 1>& dq_r,
                        const Eigen::Matrix<Scalar, Joints, 1>& ddq_r,
                        Eigen::Matrix<Scalar, dynamics_regressor_size(Joints, Neurons), 1>& theta_d) {
  const auto factors = dynamics_regressor_factors<Scalar, Joints>(dq, dq_r, ddq_r);
  for (int b = 0; b < dynamics_regressor_blocks(Joints); ++b) {
    theta_d.template segment<Neurons>(b * Neurons) = theta * factors(b);
  }
}

}  // namespace vforce::control
