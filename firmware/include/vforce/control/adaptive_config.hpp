// The adaptive controller's configuration, and its validation. Validated once, at init(); the
// step never re-checks it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>

#include "vforce/control/scalar_math.hpp"

namespace vforce::control {

// R of (35)–(36).
enum class RotationMode : std::uint8_t {
  kPrinted,   // R·d̂ ⟂ s_xN exactly (the smallest such rotation); R = I when s_xN vanishes
  kSmoothed,  // the rotation angle shrinks continuously to 0 as ‖s_xN‖ falls below a boundary
  kIdentity,  // R = I
};

// sgn(·) in (28) and K_f.
enum class SwitchingMode : std::uint8_t {
  kSign,           // sgn(x) as printed
  kBoundaryLayer,  // sat(x / φ): linear inside |x| < φ, removes chatter
};

// What the leakage (σ-modification) of (29)–(33) pulls each weight towards.
enum class LeakageTarget : std::uint8_t {
  kZero,     // −k·Ŵ as printed: erodes whatever the offline fit put into the weights
  kInitial,  // −k·(Ŵ − Ŵ(0)): leaks back towards the initial (offline-fitted) weights
};

// Which part of the sliding vector s drives the s-driven laws (29), (30), (32).
enum class UpdateDirection : std::uint8_t {
  kFull,  // s as printed
  // s_T = s − n_q·(d̂ᵀĴ_m s), n_q = Ĵ⁺(Ĵ_mĴ⁺)⁻¹d̂: s without its component along the joint motion
  // that would move the tool along d̂, which the surface forbids and the force integral of (16)
  // keeps asking for (s_N ≈ −βΔF·n_q never vanishes, so s·λ integrates a bias).
  kMotion,
};

// Lower and upper bound of every element of one network's weights: the projection (34).
template <typename Scalar>
struct WeightBounds {
  Scalar lower;
  Scalar upper;
};

template <typename Scalar, int Joints, int Features>
struct AdaptiveConfig {
  using JointVector = Eigen::Matrix<Scalar, Joints, 1>;
  using FeatureVector = Eigen::Matrix<Scalar, Features, 1>;

  // (16), (27): gains of the paper's section IV.
  Scalar alpha = Scalar(0.6);   // image error convergence rate [1/s]
  Scalar beta = Scalar(0.01);   // force-integral feedback into the reference velocity
  Scalar gamma = Scalar(15);    // force-integral gain
  Scalar kappa = Scalar(0.5);   // force-error gain
  FeatureVector kp = FeatureVector::Constant(Scalar(3.8e-3));  // K_p diagonal
  JointVector kv = JointVector::Constant(Scalar(200));        // K_v diagonal [Nm·s/rad]

  // (29)–(33): leakage k [1/s] and adaptation rates L of Ŵ_d, Ŵ_m, Ŵ_x, Ŵ_f.
  Scalar k1 = Scalar(0.001), k2 = Scalar(0.001), k3 = Scalar(0.001), k4 = Scalar(0.001);
  Scalar l_d = Scalar(0.01), l_m = Scalar(0.01), l_x = Scalar(0.01), l_f = Scalar(0.01);
  LeakageTarget leakage_target = LeakageTarget::kZero;
  UpdateDirection update_direction = UpdateDirection::kFull;

  // (28): robust terms K_m (k̄_m) and K_f (k_f).
  Scalar km_bar = Scalar(0.001);
  Scalar kf = Scalar(0.001);
  SwitchingMode switching = SwitchingMode::kSign;
  Scalar switching_boundary = Scalar(1);  // φ of sat(x / φ), in the units of s_i·d̂_j·λ

  RotationMode rotation = RotationMode::kPrinted;
  Scalar rotation_boundary = Scalar(1);  // ‖s_xN‖ below which the smoothed R blends towards I

  // (12): the shared Gaussian layer.
  std::array<std::uint32_t, static_cast<std::size_t>(Joints)> rbf_grid{};
  JointVector rbf_lower_rad = JointVector::Zero();
  JointVector rbf_upper_rad = JointVector::Zero();
  Scalar rbf_width = Scalar(1.1);

  // (34): per-network projection bounds.
  WeightBounds<Scalar> bounds_m{Scalar(-1e3), Scalar(1e3)};
  WeightBounds<Scalar> bounds_x{Scalar(-1e6), Scalar(1e6)};
  WeightBounds<Scalar> bounds_f{Scalar(-1e3), Scalar(1e3)};
  WeightBounds<Scalar> bounds_d{Scalar(-1e4), Scalar(1e4)};

  // What the paper leaves open, and the safety envelope.
  Scalar ddq_r_filter_hz = Scalar(50);        // q̈_r: backward difference of q̇_r through a low-pass
  std::int64_t feature_max_age_ns = 50'000'000;  // older image features stop the controller
  Scalar dt_max_s = Scalar(0.1);               // a longer step means the loop has stalled
  JointVector torque_limit_nm = JointVector::Constant(Scalar(100));
  // Ĵ and Ĵ_m·Ĵ⁺ count as singular when |det| < this × their size (‖A‖²_F / m)^(m/2).
  Scalar singularity_threshold = Scalar(1e-4);
};

// The first invalid field, by its key name (nullptr when the configuration is valid).
struct ConfigCheck {
  const char* key = nullptr;
  const char* reason = nullptr;
  [[nodiscard]] bool ok() const { return key == nullptr; }
};

namespace detail {

template <typename Scalar>
[[nodiscard]] bool positive(Scalar v) {
  return is_finite(v) && v > Scalar(0);
}
template <typename Scalar>
[[nodiscard]] bool non_negative(Scalar v) {
  return is_finite(v) && v >= Scalar(0);
}
template <typename Derived>
[[nodiscard]] bool all_positive(const Eigen::MatrixBase<Derived>& v) {
  using Scalar = typename Derived::Scalar;
  return v.allFinite() && (v.array() > Scalar(0)).all();
}
template <typename Scalar>
[[nodiscard]] bool ordered(const WeightBounds<Scalar>& b) {
  return is_finite(b.lower) && is_finite(b.upper) && b.lower < b.upper;
}

}  // namespace detail

// Validates every field; Neurons is the controller's compiled network size.
template <typename Scalar, int Joints, int Features, int Neurons>
[[nodiscard]] ConfigCheck validate(const AdaptiveConfig<Scalar, Joints, Features>& c) {
  using detail::all_positive;
  using detail::non_negative;
  using detail::ordered;
  using detail::positive;
  const auto bad = [](const char* key, const char* reason) { return ConfigCheck{key, reason}; };
  if (!positive(c.alpha)) return bad("alpha", "must be finite and > 0");
  if (!positive(c.beta)) return bad("beta", "must be finite and > 0");
  if (!positive(c.gamma)) return bad("gamma", "must be finite and > 0");
  if (!positive(c.kappa)) return bad("kappa", "must be finite and > 0");
  if (!all_positive(c.kp)) return bad("kp", "every element must be finite and > 0");
  if (!all_positive(c.kv)) return bad("kv", "every element must be finite and > 0");
  if (!non_negative(c.k1)) return bad("k1", "must be finite and >= 0");
  if (!non_negative(c.k2)) return bad("k2", "must be finite and >= 0");
  if (!non_negative(c.k3)) return bad("k3", "must be finite and >= 0");
  if (!non_negative(c.k4)) return bad("k4", "must be finite and >= 0");
  if (!non_negative(c.l_d)) return bad("l_d", "must be finite and >= 0");
  if (!non_negative(c.l_m)) return bad("l_m", "must be finite and >= 0");
  if (!non_negative(c.l_x)) return bad("l_x", "must be finite and >= 0");
  if (!non_negative(c.l_f)) return bad("l_f", "must be finite and >= 0");
  if (!non_negative(c.km_bar)) return bad("km_bar", "must be finite and >= 0");
  if (!non_negative(c.kf)) return bad("kf", "must be finite and >= 0");
  if (!positive(c.switching_boundary)) return bad("switching_boundary", "must be finite and > 0");
  if (!positive(c.rotation_boundary)) return bad("rotation_boundary", "must be finite and > 0");
  // Enumerations too: a configuration decoded from a file may hold any number.
  if (c.leakage_target > LeakageTarget::kInitial) return bad("leakage_target", "not a known target");
  if (c.update_direction > UpdateDirection::kMotion) return bad("update_direction", "not a known direction");
  if (c.switching > SwitchingMode::kBoundaryLayer) return bad("switching", "not a known mode");
  if (c.rotation > RotationMode::kIdentity) return bad("rotation", "not a known mode");
  if (Features != 2 && c.rotation != RotationMode::kIdentity) {
    return bad("rotation", "only identity is defined for other than 2 image features");
  }
  std::uint64_t neurons = 1;
  for (const std::uint32_t count : c.rbf_grid) {
    if (count == 0) return bad("rbf_grid", "every axis needs at least one centre");
    neurons *= count;
  }
  if (neurons != static_cast<std::uint64_t>(Neurons)) {
    return bad("rbf_grid", "the product of the grid must equal the compiled neuron count");
  }
  if (!c.rbf_lower_rad.allFinite() || !c.rbf_upper_rad.allFinite() ||
      !(c.rbf_lower_rad.array() < c.rbf_upper_rad.array()).all()) {
    return bad("rbf_range", "each joint's lower bound must be finite and below its upper bound");
  }
  if (!positive(c.rbf_width)) return bad("rbf_width", "must be finite and > 0");
  if (!ordered(c.bounds_m)) return bad("bounds_m", "lower must be below upper, both finite");
  if (!ordered(c.bounds_x)) return bad("bounds_x", "lower must be below upper, both finite");
  if (!ordered(c.bounds_f)) return bad("bounds_f", "lower must be below upper, both finite");
  if (!ordered(c.bounds_d)) return bad("bounds_d", "lower must be below upper, both finite");
  if (!positive(c.ddq_r_filter_hz)) return bad("ddq_r_filter_hz", "must be finite and > 0");
  if (c.feature_max_age_ns <= 0) return bad("feature_max_age_ns", "must be > 0");
  if (!positive(c.dt_max_s)) return bad("dt_max_s", "must be finite and > 0");
  if (!all_positive(c.torque_limit_nm)) {
    return bad("torque_limit_nm", "every element must be finite and > 0");
  }
  if (!positive(c.singularity_threshold) || !(c.singularity_threshold < Scalar(1))) {
    return bad("singularity_threshold", "must be in (0, 1)");
  }
  return {};
}

}  // namespace vforce::control
