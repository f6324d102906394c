// The weights of the four networks, stored as the paper indexes them (eqs. 13–15, 17, 25):
//   Ĵ_mᵀ(q)   n×m, column j = Ŵ_m[j]·θ(q)      Ŵ_m[j]: n×K   (row i of Ŵ_m[j] is Ŵ_mij)
//   Ĵ(q)      m×n, column j = Ŵ_x[j]·θ(q)      Ŵ_x[j]: m×K   (row i of Ŵ_x[j] is Ŵ_xij)
//   Ŵ_f·θ_f   n,   Ŵ_f: n×K                     (row i is Ŵ_fi)
//   Ŵ_d·θ_d   n,   Ŵ_d: n×P, P = K·(n + n² + 1) (row i is Ŵ_di; θ_d: see dynamics_regressor.hpp)
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>

namespace vforce::control {

// θ_d's blocks of K for n joints: n (q̈_r part) + n² (q̇ ⊗ q̇_r part) + 1 (gravity); its length
// K times that.
constexpr int dynamics_regressor_blocks(int joints) { return joints + joints * joints + 1; }
constexpr int dynamics_regressor_size(int joints, int neurons) {
  return neurons * dynamics_regressor_blocks(joints);
}

template <typename Scalar, int Joints, int Features, int Neurons>
struct NetworkWeights {
  static constexpr int kRegressorSize = dynamics_regressor_size(Joints, Neurons);
  using JmColumnWeights = Eigen::Matrix<Scalar, Joints, Neurons>;
  using JxColumnWeights = Eigen::Matrix<Scalar, Features, Neurons>;
  using ForceWeights = Eigen::Matrix<Scalar, Joints, Neurons>;
  using DynamicsWeights = Eigen::Matrix<Scalar, Joints, kRegressorSize>;

  std::array<JmColumnWeights, static_cast<std::size_t>(Features)> w_m{};  // Ĵ_mᵀ network, one matrix per column j
  std::array<JxColumnWeights, static_cast<std::size_t>(Joints)> w_x{};  // Ĵ network, one matrix per column j
  ForceWeights w_f = ForceWeights::Zero();      // Ŵ_f
  DynamicsWeights w_d = DynamicsWeights::Zero();  // Ŵ_d

  void set_zero() {
    for (auto& w : w_m) w.setZero();
    for (auto& w : w_x) w.setZero();
    w_f.setZero();
    w_d.setZero();
  }
};

}  // namespace vforce::control
