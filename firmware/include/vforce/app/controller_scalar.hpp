// Which scalar the controller runs in, as the task file and a scenario name it, and the one
// switch from that code to a C++ type.
#pragma once

#include <cstdint>
#include <type_traits>

#include "vforce/fixed/q.hpp"

namespace vforce::app {

// The scalar type the controller runs in: IEEE double or float, or fixed point.
enum class ControllerScalar : std::uint8_t { kDouble = 1, kFloat = 2, kFixed = 3 };

// The fixed-point format of kFixed (docs/fixed-point-ranges.md: the ranges it holds).
using FixedControllerScalar = fixed::Q23_40;

// The type of each ControllerScalar, for code that picks an instantiation at run time:
// run(std::type_identity<Scalar>{}) with the scalar's type (double for an unknown code).
template <typename Run>
decltype(auto) with_controller_scalar(ControllerScalar scalar, Run&& run) {
  switch (scalar) {
    case ControllerScalar::kFloat: return run(std::type_identity<float>{});
    case ControllerScalar::kFixed: return run(std::type_identity<FixedControllerScalar>{});
    case ControllerScalar::kDouble: break;
  }
  return run(std::type_identity<double>{});
}
[[nodiscard]] constexpr const char* controller_scalar_name(ControllerScalar scalar) {
  switch (scalar) {
    case ControllerScalar::kFloat: return "float";
    case ControllerScalar::kFixed: return "fixed";
    case ControllerScalar::kDouble: break;
  }
  return "double";
}

}  // namespace vforce::app
