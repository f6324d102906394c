// The two inverses of the step, each guarded against singularity: A⁻¹ of a small square matrix,
// and the right pseudo-inverse Ĵ⁺ = Ĵᵀ(ĴĴᵀ)⁻¹. In floating point, as written. In fixed point the
// magnitudes would not fit one format (at the paper's camera ĴĴᵀ reaches 5·10⁵ and its
// determinant 5·10¹⁰, while (Ĵ_m Ĵ⁺)'s determinant is 10⁻⁶), so the matrix is first brought to
// entries in [½, 1) by a power of two, inverted there, and the result scaled back: the scaling is
// exact in floating point, and in fixed point only the last shift rounds.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <cstdint>

#include "vforce/control/scalar_math.hpp"

namespace vforce::control {

template <typename Scalar, int Rows, int Cols>
struct CheckedInverse {
  Eigen::Matrix<Scalar, Rows, Cols> matrix;
  bool invertible;
};

// |det A| against the determinant a well-conditioned matrix of A's size would have:
// |det A| > threshold · (‖A‖_F² / Size)^(Size/2). Unchanged when A is scaled.
template <typename Scalar, int Size>
[[nodiscard]] bool invertible(const Eigen::Matrix<Scalar, Size, Size>& a, Scalar threshold) {
  const Scalar mean_sq = a.squaredNorm() / Scalar(Size);
  Scalar scale = Scalar(1);
  for (int i = 0; i < Size; ++i) scale *= square_root(mean_sq);
  return absolute(a.determinant()) > threshold * scale;
}

namespace detail {

// The power of two that brings m's largest entry into [½, 1) (fixed point only).
template <typename Scalar, int Rows, int Cols>
[[nodiscard]] int normalising_shift(const Eigen::Matrix<Scalar, Rows, Cols>& m) {
  using Raw = typename Scalar::RawType;
  // The OR of the magnitudes has the bit width of the largest: no comparison, so no branch.
  std::uint64_t any = 0;
  for (int i = 0; i < Rows * Cols; ++i) any |= fixed::magnitude_of(m.data()[i].raw());
  return fixed::normalising_shift<Raw, Scalar::kFractionBits>(static_cast<Raw>(any));
}

template <typename Scalar, int Rows, int Cols>
[[nodiscard]] Eigen::Matrix<Scalar, Rows, Cols> scaled(const Eigen::Matrix<Scalar, Rows, Cols>& m, int shift) {
  Eigen::Matrix<Scalar, Rows, Cols> out;
  for (int i = 0; i < Rows * Cols; ++i) out.data()[i] = fixed::scaled_by_power_of_two(m.data()[i], shift);
  return out;
}

}  // namespace detail

template <typename Scalar, int Size>
[[nodiscard]] CheckedInverse<Scalar, Size, Size> checked_inverse(const Eigen::Matrix<Scalar, Size, Size>& a,
                                                                 Scalar threshold) {
  if constexpr (kFixedPoint<Scalar>) {
    const int shift = detail::normalising_shift(a);  // a' = a·2^s, A⁻¹ = a'⁻¹·2^s
    const Eigen::Matrix<Scalar, Size, Size> normalised = detail::scaled(a, shift);
    if (!invertible(normalised, threshold)) return {Eigen::Matrix<Scalar, Size, Size>::Zero(), false};
    const Eigen::Matrix<Scalar, Size, Size> inverse = normalised.inverse();
    return {detail::scaled(inverse, shift), true};
  } else {
    if (!invertible(a, threshold)) return {Eigen::Matrix<Scalar, Size, Size>::Zero(), false};
    return {a.inverse(), true};
  }
}

// Ĵ⁺ = Ĵᵀ(ĴĴᵀ)⁻¹ for a Features × Joints Ĵ of full row rank (Features ≤ Joints).
template <typename Scalar, int Features, int Joints>
[[nodiscard]] CheckedInverse<Scalar, Joints, Features> right_pseudo_inverse(
    const Eigen::Matrix<Scalar, Features, Joints>& jx, Scalar threshold) {
  if constexpr (kFixedPoint<Scalar>) {
    // Ĵ' = Ĵ·2^s: Ĵ'ᵀ(Ĵ'Ĵ'ᵀ)⁻¹ = Ĵ⁺·2^−s.
    const int shift = detail::normalising_shift(jx);
    const Eigen::Matrix<Scalar, Features, Joints> normalised = detail::scaled(jx, shift);
    const CheckedInverse<Scalar, Features, Features> gram_inverse =
        checked_inverse<Scalar, Features>(normalised * normalised.transpose(), threshold);
    if (!gram_inverse.invertible) return {Eigen::Matrix<Scalar, Joints, Features>::Zero(), false};
    return {detail::scaled<Scalar, Joints, Features>(normalised.transpose() * gram_inverse.matrix, shift), true};
  } else {
    const Eigen::Matrix<Scalar, Features, Features> gram = jx * jx.transpose();
    if (!invertible(gram, threshold)) return {Eigen::Matrix<Scalar, Joints, Features>::Zero(), false};
    return {jx.transpose() * gram.inverse(), true};
  }
}

}  // namespace vforce::control
