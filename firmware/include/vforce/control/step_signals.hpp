// The named values of one control step, for a probe that watches them: the range analysis behind
// the fixed-point format (vforce-sim ranges) runs the double controller with a probe that records
// each value's extremes. The step calls probe(signal, value) for each; the default probe,
// NoProbe, does nothing and compiles away.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace vforce::control {

enum class StepSignal : std::uint8_t {
  // inputs
  kJointAngle, kJointRate, kFeature, kForce, kNormal, kDesiredFeature, kDesiredFeatureRate,
  kDesiredForce, kTimeStep,
  // (12)–(15), (20)
  kActivations, kJmTranspose, kJx, kWfTheta, kJxPseudoInverse, kImageToTask, kTaskToImage,
  // errors, (16), (18), (21), (35)–(36)
  kImageError, kForceError, kForceIntegral, kFreeMotionRate, kSM, kSXN, kRotatedNormal,
  kReferenceImageRate, kReferenceJointRate, kSlidingVector, kReferenceJointAcceleration,
  kRegressorFactors, kWdThetaD,
  // (27), (28)
  kRobustM, kRobustF, kTorqueUnclipped,
  // (29)–(34)
  kNormalPart, kNormalMotion, kAdaptationVector, kUpdateD, kUpdateM, kUpdateX, kUpdateF,
  kIncrementD, kIncrementM, kIncrementX, kIncrementF, kWeightsD, kWeightsM, kWeightsX, kWeightsF,
  kCount,
};
inline constexpr std::size_t kStepSignalCount = static_cast<std::size_t>(StepSignal::kCount);

struct StepSignalInfo {
  const char* name;     // as the range table prints it
  const char* meaning;  // what it is, by the paper's symbols
};

// One row per signal, in the enum's order (a static_assert below holds the count).
inline constexpr std::array<StepSignalInfo, kStepSignalCount> kStepSignals{{
    {"q_rad", "q, joint angles"},
    {"dq_rad_s", "q̇, joint rates"},
    {"x_px", "x, image feature"},
    {"lambda_n", "λ, measured force"},
    {"normal", "d̂, normal estimate"},
    {"xd_px", "x_d"},
    {"dxd_px_s", "ẋ_d"},
    {"lambda_d_n", "λ_d"},
    {"dt_s", "Δt"},
    {"theta", "θ(q), RBF activations (12)"},
    {"jm_t", "Ĵ_mᵀ (13)"},
    {"jx", "Ĵ (14)"},
    {"wf_theta", "Ŵ_f θ_f (15)"},
    {"jx_pinv", "Ĵ⁺"},
    {"image_to_task", "Ĵ_m Ĵ⁺"},
    {"task_to_image", "(Ĵ_m Ĵ⁺)⁻¹"},
    {"dx_px", "Δx = x − x_d"},
    {"dlambda_n", "Δλ = λ − λ_d"},
    {"dforce_ns", "ΔF = ∫Δλ dt"},
    {"xdot_free", "ẋ_d − αΔx"},
    {"s_m", "s_m (36)"},
    {"s_xn", "s_xN (36)"},
    {"r_d_hat", "R d̂ (35)"},
    {"xdot_r", "ẋ_r (16)"},
    {"dq_r", "q̇_r (20)"},
    {"s", "s (21)"},
    {"ddq_r", "q̈_r, filtered"},
    {"factors", "θ_d's block factors (25)"},
    {"wd_theta_d", "Ŵ_d θ_d"},
    {"k_m", "K_m (28)"},
    {"k_f", "K_f (28)"},
    {"tau_nm", "τ before the limit (27)"},
    {"normal_part", "d̂ᵀ Ĵ_m s"},
    {"normal_motion", "n_q = Ĵ⁺(Ĵ_m Ĵ⁺)⁻¹ d̂"},
    {"s_adapt", "s̃, what drives (29), (30), (32)"},
    {"update_d", "−Δt L_d s̃ (29), per block factor 1"},
    {"update_m", "Δt L_m d̂_j λ s̃ (30)"},
    {"update_x", "Δt L_x q̇_j K_p Δx (31)"},
    {"update_f", "Δt L_f λ s̃ (32)"},
    {"increment_d", "ΔŴ_d per step (29)"},
    {"increment_m", "ΔŴ_m per step (30)"},
    {"increment_x", "ΔŴ_x per step (31)"},
    {"increment_f", "ΔŴ_f per step (32)"},
    {"weights_d", "Ŵ_d"},
    {"weights_m", "Ŵ_m"},
    {"weights_x", "Ŵ_x"},
    {"weights_f", "Ŵ_f"},
}};
static_assert(kStepSignals.back().name != nullptr, "one row per StepSignal");

[[nodiscard]] constexpr const StepSignalInfo& step_signal_info(StepSignal signal) {
  return kStepSignals[static_cast<std::size_t>(signal)];
}

// The probe of a step that nobody watches.
struct NoProbe {
  template <typename Value>
  constexpr void operator()(StepSignal, const Value&) const {}
};

}  // namespace vforce::control
