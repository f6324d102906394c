// The desired contact force λ_d(t) = offset + amplitude·sin(ω·t) [N] and its rate
// dλ_d/dt = amplitude·ω·cos(ω·t) [N/s] (the paper: λ_d = 20 + 5·sin 2t N). λ is the magnitude of
// the contact force along the surface normal, positive when the tool presses on the surface; the
// tool cannot pull on a surface, so a valid profile never goes below zero.
// Header-only, allocation- and exception-free; time is an input.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "vforce/control/fixed_cost_math.hpp"
#include "vforce/control/scalar_math.hpp"

namespace vforce::control {

enum class ForceProfileStatus : std::uint8_t {
  kOk,                 // valid / carried out
  kNonFinite,          // a NaN/inf parameter or time, or a peak (offset + amplitude, amplitude·ω)
                       // that overflows
  kNegativeParameter,  // offset, amplitude or ω below zero
  kPulls,              // offset < amplitude: the minimum offset − amplitude is a pull
};

[[nodiscard]] constexpr const char* status_name(ForceProfileStatus status) {
  switch (status) {
    case ForceProfileStatus::kOk:
      return "ok";
    case ForceProfileStatus::kNonFinite:
      return "non-finite";
    case ForceProfileStatus::kNegativeParameter:
      return "negative parameter";
    case ForceProfileStatus::kPulls:
      return "profile goes negative (pull)";
  }
  return "unknown";
}

template <typename Scalar>
struct DesiredForce {
  Scalar lambda_d_n = Scalar(0);     // λ_d(t)
  Scalar dlambda_d_n_s = Scalar(0);  // dλ_d/dt
};

template <typename Scalar>
class ForceProfile {
  static_assert(std::is_floating_point_v<Scalar> || kFixedPoint<Scalar>, "a real scalar");

 public:
  using Sample = DesiredForce<Scalar>;

  // λ_d ≡ 0: valid, asks for no force.
  constexpr ForceProfile() = default;
  // Stored as given; call validate() (sample() also checks) before use.
  constexpr ForceProfile(Scalar offset_n, Scalar amplitude_n, Scalar omega_rad_s)
      : offset_n_(offset_n), amplitude_n_(amplitude_n), omega_rad_s_(omega_rad_s) {}

  // Returns, checking in this order,
  //   kNonFinite         offset, amplitude or ω is NaN/inf, or offset + amplitude (the peak
  //                      force) or amplitude·ω (the peak rate) overflows;
  //   kNegativeParameter offset, amplitude or ω < 0 (a negative amplitude or ω is only a phase
  //                      shift of a positive one; rejecting it keeps one spelling per profile);
  //   kPulls             offset < amplitude: λ_d would dip below zero, asking the tool to pull.
  //                      offset == amplitude is accepted: λ_d touches 0 N (the tool grazes the
  //                      surface), which a caller that needs contact margin must check itself;
  //   kOk                otherwise.
  [[nodiscard]] ForceProfileStatus validate() const {
    if (!is_finite(offset_n_) || !is_finite(amplitude_n_) || !is_finite(omega_rad_s_) ||
        !is_finite(offset_n_ + amplitude_n_) || !is_finite(amplitude_n_ * omega_rad_s_)) {
      return ForceProfileStatus::kNonFinite;
    }
    if (offset_n_ < Scalar(0) || amplitude_n_ < Scalar(0) || omega_rad_s_ < Scalar(0)) {
      return ForceProfileStatus::kNegativeParameter;
    }
    if (offset_n_ < amplitude_n_) {
      return ForceProfileStatus::kPulls;
    }
    return ForceProfileStatus::kOk;
  }

  // λ_d(t_s) and dλ_d/dt into `out`. Returns validate()'s error if the profile is invalid, then
  // kNonFinite if t_s (or ω·t_s) is NaN/inf; on any error both outputs are zero (ask for no force).
  // The validation is re-run every call (a handful of comparisons) so that an invalid profile can
  // never produce a command. In float, sin(ω·t) loses absolute phase accuracy as ω·t grows
  // (ulp(ω·t) ≈ 1e-6 rad at 10 rad, ≈ 5e-4 rad at 1e4 rad); that is the caller's time format.
  [[nodiscard]] ForceProfileStatus sample(Scalar t_s, Sample& out) const {
    out.lambda_d_n = Scalar(0);
    out.dlambda_d_n_s = Scalar(0);
    const ForceProfileStatus status = validate();
    if (status != ForceProfileStatus::kOk) {
      return status;
    }
    const Scalar phase_rad = omega_rad_s_ * t_s;
    if (!is_finite(t_s) || !is_finite(phase_rad)) {  // ω·t can overflow for absurd t
      return ForceProfileStatus::kNonFinite;
    }
    const fixed_cost::SinCos<Scalar> phase = fixed_cost::sin_cos(phase_rad);
    out.lambda_d_n = offset_n_ + amplitude_n_ * phase.sin;
    out.dlambda_d_n_s = amplitude_n_ * omega_rad_s_ * phase.cos;
    return ForceProfileStatus::kOk;
  }

  [[nodiscard]] constexpr Scalar offset_n() const { return offset_n_; }
  [[nodiscard]] constexpr Scalar amplitude_n() const { return amplitude_n_; }
  [[nodiscard]] constexpr Scalar omega_rad_s() const { return omega_rad_s_; }

 private:
  Scalar offset_n_ = Scalar(0);
  Scalar amplitude_n_ = Scalar(0);
  Scalar omega_rad_s_ = Scalar(0);
};

}  // namespace vforce::control
