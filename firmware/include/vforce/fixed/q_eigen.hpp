// Eigen's traits for Q, so that fixed-size Eigen matrices of Q use Eigen's generic (non-SIMD)
// kernels: products, transposes, determinants and the closed-form inverses up to 4×4. Eigen
// finds sqrt, abs and friends for Q by argument-dependent lookup (q_functions.hpp).
#pragma once

#include <Eigen/Core>

#include "vforce/fixed/q.hpp"
#include "vforce/fixed/q_functions.hpp"

namespace Eigen {

template <typename Raw, int F>
struct NumTraits<vforce::fixed::Q<Raw, F>> : GenericNumTraits<vforce::fixed::Q<Raw, F>> {
  using Q = vforce::fixed::Q<Raw, F>;
  using Real = Q;
  using NonInteger = Q;
  using Literal = Q;
  using Nested = Q;
  enum {
    IsComplex = 0,
    IsInteger = 0,  // a fraction, for Eigen's purposes (division is defined)
    IsSigned = 1,
    RequireInitialization = 0,
    ReadCost = 1,
    AddCost = 2,
    MulCost = 8,
  };
  static constexpr Q epsilon() { return Q::lsb(); }
  static constexpr Q dummy_precision() { return Q::from_raw(Raw{1} << 8); }
  static constexpr Q highest() { return Q::max(); }
  static constexpr Q lowest() { return Q::lowest(); }
  static constexpr int digits10() { return (F * 3) / 10; }
  static constexpr int digits() { return std::numeric_limits<Raw>::digits; }
};

}  // namespace Eigen
