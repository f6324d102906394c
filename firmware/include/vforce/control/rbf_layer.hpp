// Gaussian radial-basis activations over joint space, eq. (12): θ_k(q) = exp(−‖q − μ_k‖² / σ²).
// The centres μ_k lie on a regular grid spanning each joint's range (end points included); the
// networks that take q (Ĵ_mᵀ, Ĵ, Ŵ_f θ_f and the q-part of θ_d) share one activation vector.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>

#include "vforce/control/fixed_cost_math.hpp"

namespace vforce::control {

template <typename Scalar, int Joints, int Neurons>
class RbfLayer {
  static_assert(Joints >= 1 && Neurons >= 1, "an RBF layer needs joints and neurons");

 public:
  using JointVector = Eigen::Matrix<Scalar, Joints, 1>;
  using Activations = Eigen::Matrix<Scalar, Neurons, 1>;
  using Centres = Eigen::Matrix<Scalar, Joints, Neurons>;

  // exp(−80) ≈ 1.8e−35 is still a normal float, so clamping the exponent here keeps every
  // activation out of the denormal range (whose arithmetic is slow and data-dependent).
  static constexpr Scalar kMinExponent = Scalar(-80);

  RbfLayer() = default;

  // grid[j] centres along joint j over [range_lo[j], range_hi[j]]; the product of grid must equal
  // Neurons (the caller validates it). Neuron index: joint 0 is the slowest-varying digit.
  void configure(const std::array<std::uint32_t, static_cast<std::size_t>(Joints)>& grid, const JointVector& range_lo,
                 const JointVector& range_hi, Scalar width) {
    for (int k = 0; k < Neurons; ++k) {
      std::uint32_t rest = static_cast<std::uint32_t>(k);
      for (int j = Joints - 1; j >= 0; --j) {
        const std::uint32_t count = grid[static_cast<std::size_t>(j)];
        const std::uint32_t index = rest % count;
        rest /= count;
        const Scalar fraction =
            count > 1 ? static_cast<Scalar>(index) / static_cast<Scalar>(count - 1) : Scalar(0.5);
        centres_(j, k) = range_lo(j) + fraction * (range_hi(j) - range_lo(j));
      }
    }
    inverse_width_sq_ = Scalar(1) / (width * width);
  }

  void activations(const JointVector& q, Activations& theta) const {
    for (int k = 0; k < Neurons; ++k) {
      const Scalar exponent = -(q - centres_.col(k)).squaredNorm() * inverse_width_sq_;
      theta(k) = fixed_cost::exp(fixed_cost::maximum(exponent, kMinExponent));
    }
  }

  [[nodiscard]] const Centres& centres() const { return centres_; }
  [[nodiscard]] Scalar inverse_width_sq() const { return inverse_width_sq_; }

 private:
  Centres centres_ = Centres::Zero();
  Scalar inverse_width_sq_ = Scalar(1);
};

}  // namespace vforce::control
