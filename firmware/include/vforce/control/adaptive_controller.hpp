// The adaptive neural-network vision and force tracking controller: one control step.
//
// This file is the one place that implements the paper's equations; each is named by its number.
// The printed signs of (28) and (29)–(33) are wrong (OCR); the ones here follow from the
// Lyapunov function (38) and the closed loop (37):
//   (16)  ẋ_r = ẋ_d − αΔx + β(Ĵ_m Ĵ⁺)⁻¹ R d̂ ΔF,           Δx = x − x_d, ΔF = ∫(λ − λ_d)dt
//   (18)  ŝ_x = Ĵ q̇ − ẋ_r                                    (diagnostic)
//   (20)  q̇_r = Ĵ⁺ ẋ_r                  (ψ has no effect: with n = m there is no null space)
//   (21)  s = q̇ − q̇_r
//   (27)  τ = −Ĵᵀ K_p Δx − K_v s + Ŵ_d θ_d − Ĵ_mᵀ d̂ λ − Ŵ_f θ_f λ
//             + Ĵ_mᵀ R d̂ (κΔλ + γΔF) − K_m d̂ λ − K_f λ
//   (28)  k_mij = +k̄_m sgn(s_i d̂_j λ),  K_fi = +k_f sgn(s_i λ)       (print: −k̄ sgn(s_i d̂_j))
//   (29)  dŴ_di/dt  = −L_d s_i θ_d − k1 (Ŵ_di − Ŵ⁰_di)          (the leakage: one slice a step)
//   (30)  dŴ_mij/dt = +L_m s_i d̂_j λ θ_m − k2 (Ŵ_mij − Ŵ⁰_mij)
//   (31)  dŴ_xij/dt = +L_x Δx_i k_pi q̇_j θ_x − k3 (Ŵ_xij − Ŵ⁰_xij)
//   (32)  dŴ_fi/dt  = +L_f s_i λ θ_f − k4 (Ŵ_fi − Ŵ⁰_fi)
//         (the print lacks λ; (37) has sᵀΔW_f θ_f λ)
//         Ŵ⁰ = 0 as printed, or the initial weights (leakage_target); in (29), (30), (32) s is
//         the printed s or its motion-subspace part s_T = s − n_q (d̂ᵀĴ_m s), n_q = Ĵ⁺(Ĵ_mĴ⁺)⁻¹d̂
//         (update_direction). Why, and why UUB still holds: firmware/README.md.
//   (34)  each weight stays within its network's [lower, upper] (projection)
//   (35)–(36)  R: s_xNᵀ R d̂ = 0, s_xN = βΔF (Ĵ_m Ĵ⁺)⁻ᵀ K_p Δx + (κΔλ + γΔF) s_m,
//              s_m = Ĵ_m (q̇ − Ĵ⁺(ẋ_d − αΔx))
// What the paper leaves open:
//   θ_d: the structured regressor of dynamics_regressor.hpp.
//   q̈_r: the backward difference of q̇_r over dt through a first-order low-pass (zero on the
//        first step).
//   Sampling: the step uses λ measured at t_k (under τ_{k−1}); weights and ΔF are integrated
//        forward-Euler over dt after τ_k is formed from the values at t_k.
//   d̂: an input, the fixed estimate of the surface normal (e.g. planar_nominal_normal.hpp).
//
// Allocation-free, no exceptions, no virtual calls, no clock: dt is an input.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdint>

#include "vforce/control/adaptive_config.hpp"
#include "vforce/control/checked_inverse.hpp"
#include "vforce/control/dynamics_regressor.hpp"
#include "vforce/control/fixed_cost_math.hpp"
#include "vforce/control/force_direction_rotation.hpp"
#include "vforce/control/law_signs.hpp"
#include "vforce/control/network_weights.hpp"
#include "vforce/control/rbf_layer.hpp"
#include "vforce/control/scalar_math.hpp"
#include "vforce/control/step_signals.hpp"
#include "vforce/control/step_status.hpp"

namespace vforce::control {

template <typename Scalar, int Joints, int Features>
struct ControllerInput {
  using JointVector = Eigen::Matrix<Scalar, Joints, 1>;
  using FeatureVector = Eigen::Matrix<Scalar, Features, 1>;

  std::int64_t t_ns = 0;  // this tick's time
  Scalar dt_s = Scalar(0);  // since the previous tick
  JointVector q_rad = JointVector::Zero();
  JointVector dq_rad_s = JointVector::Zero();
  FeatureVector x_px = FeatureVector::Zero();  // newest image feature
  std::int64_t feature_exposure_ns = 0;        // when it was exposed
  bool feature_valid = false;                  // delivered and inside the image
  Scalar lambda_n = Scalar(0);                 // measured contact force magnitude
  FeatureVector normal_estimate = FeatureVector::Zero();  // d̂, unit, Cartesian
  FeatureVector xd_px = FeatureVector::Zero();
  FeatureVector dxd_px_s = FeatureVector::Zero();
  Scalar lambda_d_n = Scalar(0);
};

// What a step computed, for logs and tests (valid when the status is kOk).
template <typename Scalar, int Joints, int Features>
struct ControllerDiagnostics {
  Eigen::Matrix<Scalar, Joints, 1> s = Eigen::Matrix<Scalar, Joints, 1>::Zero();  // (21)
  Eigen::Matrix<Scalar, Features, 1> dx_px = Eigen::Matrix<Scalar, Features, 1>::Zero();
  Eigen::Matrix<Scalar, Features, 1> s_xn = Eigen::Matrix<Scalar, Features, 1>::Zero();  // (36)
  Scalar dlambda_n = Scalar(0);      // Δλ = λ − λ_d
  Scalar dforce_ns = Scalar(0);      // ΔF at this tick, before this step's integration [N·s]
  Scalar rotation_sin = Scalar(0);   // of R's angle (the step does not form the angle itself)
  Scalar rotation_cos = Scalar(1);
  [[nodiscard]] double rotation_angle_rad() const {
    return std::atan2(static_cast<double>(rotation_sin), static_cast<double>(rotation_cos));
  }
  bool torque_limited = false;       // τ was clipped to the torque limit
  std::uint32_t saturation_events = 0;  // fixed point: results held at the format's bound
};

template <typename Scalar, int Joints, int Features>
struct ControllerOutput {
  Eigen::Matrix<Scalar, Joints, 1> tau_nm = Eigen::Matrix<Scalar, Joints, 1>::Zero();
  StepStatus status = StepStatus::kNotInitialised;
  ControllerDiagnostics<Scalar, Joints, Features> diagnostics;
};

// Which network a projection hit or a norm refers to.
enum class Network : std::uint8_t { kM = 0, kX = 1, kF = 2, kD = 3 };
inline constexpr int kNetworkCount = 4;

enum class InitStatus : std::uint8_t {
  kOk = 0,
  kInvalidConfig,           // see config_check() for the key
  kInitialWeightsNotFinite,
  kInitialWeightsOutOfBounds,  // an initial weight lies outside its projection bounds
};

template <typename Scalar, int Joints, int Features, int Neurons, typename Signs = CorrectedSigns>
class AdaptiveController {
  static_assert(Joints >= Features, "the law needs n ≥ m (Ĵ⁺ is a right inverse)");
  static_assert(Features >= 1 && Features <= 4, "fixed-size inverses are closed-form up to 4×4");

 public:
  using Config = AdaptiveConfig<Scalar, Joints, Features>;
  using Weights = NetworkWeights<Scalar, Joints, Features, Neurons>;
  using Input = ControllerInput<Scalar, Joints, Features>;
  using Output = ControllerOutput<Scalar, Joints, Features>;
  using JointVector = Eigen::Matrix<Scalar, Joints, 1>;
  using FeatureVector = Eigen::Matrix<Scalar, Features, 1>;
  using Activations = Eigen::Matrix<Scalar, Neurons, 1>;
  static constexpr int kRegressorBlocks = dynamics_regressor_blocks(Joints);

  // Validates the configuration and the initial weights; the controller refuses to step until
  // this returns kOk. Errors: kInvalidConfig (config_check() names the key),
  // kInitialWeightsNotFinite, kInitialWeightsOutOfBounds. The initial weights are copied into
  // the adaptive state and also kept by reference as the leakage's target Ŵ⁰ (as a CMSIS-DSP
  // instance keeps its coefficients): they must outlive the controller and stay unchanged.
  [[nodiscard]] InitStatus init(const Config& config, const Weights& initial_weights) {
    initialised_ = false;
    config_check_ = validate<Scalar, Joints, Features, Neurons>(config);
    if (!config_check_.ok()) return InitStatus::kInvalidConfig;
    if (!all_finite(initial_weights)) return InitStatus::kInitialWeightsNotFinite;
    if (!within(initial_weights.w_m, config.bounds_m) || !within(initial_weights.w_x, config.bounds_x) ||
        !inside(initial_weights.w_f, config.bounds_f) || !inside(initial_weights.w_d, config.bounds_d)) {
      return InitStatus::kInitialWeightsOutOfBounds;
    }
    config_ = config;
    weights_ = initial_weights;
    prior_ = &initial_weights;
    rbf_.configure(config.rbf_grid, config.rbf_lower_rad, config.rbf_upper_rad, config.rbf_width);
    force_integral_ns_ = Scalar(0);
    previous_dq_r_ = JointVector::Zero();
    ddq_r_filtered_ = JointVector::Zero();
    has_previous_ = false;
    leak_phase_ = 0;
    projection_hits_ = {};
    initialised_ = true;
    return InitStatus::kOk;
  }
  // A temporary cannot be the leakage's target.
  InitStatus init(const Config& config, const Weights&& initial_weights) = delete;

  // One control tick. On any status but kOk: τ = 0 and no state changes. A probe sees the
  // step's values by name (step_signals.hpp); without one, nothing watches.
  [[nodiscard]] Output step(const Input& in) {
    NoProbe probe;
    return step(in, probe);
  }
  template <typename Probe>
  [[nodiscard]] Output step(const Input& in, Probe& probe) {
    if constexpr (kFixedPoint<Scalar>) {
      const std::uint32_t before = fixed::saturation_events();
      Output out = step_in_scalar(in, probe);
      out.diagnostics.saturation_events = fixed::saturation_events() - before;
      return out;
    } else {
      return step_in_scalar(in, probe);
    }
  }

 private:
  // Inlined into step(): one frame, as before there were two paths (the M7's step stack budget).
  template <typename Probe>
  [[nodiscard]] [[gnu::always_inline]] inline Output step_in_scalar(const Input& in, Probe& probe) {
    Output out;
    out.status = check_input(in);
    if (out.status != StepStatus::kOk) return out;
    const Config& c = config_;
    auto& diag = out.diagnostics;

    // (12)–(15): shared activations and the estimated Jacobians.
    rbf_.activations(in.q_rad, theta_);
    Eigen::Matrix<Scalar, Joints, Features> jm_t;  // Ĵ_mᵀ
    for (int j = 0; j < Features; ++j) jm_t.col(j) = apply(weights_.w_m[static_cast<std::size_t>(j)], theta_);
    Eigen::Matrix<Scalar, Features, Joints> jx;  // Ĵ
    for (int j = 0; j < Joints; ++j) jx.col(j) = apply(weights_.w_x[static_cast<std::size_t>(j)], theta_);
    const JointVector wf_theta = apply(weights_.w_f, theta_);
    probe(StepSignal::kJointAngle, in.q_rad);
    probe(StepSignal::kJointRate, in.dq_rad_s);
    probe(StepSignal::kFeature, in.x_px);
    probe(StepSignal::kForce, in.lambda_n);
    probe(StepSignal::kNormal, in.normal_estimate);
    probe(StepSignal::kDesiredFeature, in.xd_px);
    probe(StepSignal::kDesiredFeatureRate, in.dxd_px_s);
    probe(StepSignal::kDesiredForce, in.lambda_d_n);
    probe(StepSignal::kTimeStep, in.dt_s);
    probe(StepSignal::kActivations, theta_);
    probe(StepSignal::kJmTranspose, jm_t);
    probe(StepSignal::kJx, jx);
    probe(StepSignal::kWfTheta, wf_theta);

    // Ĵ⁺ = Ĵᵀ(ĴĴᵀ)⁻¹ and (Ĵ_m Ĵ⁺)⁻¹, each guarded against singularity.
    const CheckedInverse<Scalar, Joints, Features> pinv = right_pseudo_inverse(jx, c.singularity_threshold);
    if (!pinv.invertible) return singular(out);
    const Eigen::Matrix<Scalar, Joints, Features>& jx_pinv = pinv.matrix;
    const Eigen::Matrix<Scalar, Features, Features> image_to_task = jm_t.transpose() * jx_pinv;
    const CheckedInverse<Scalar, Features, Features> inverse = checked_inverse(image_to_task, c.singularity_threshold);
    if (!inverse.invertible) return singular(out);
    const Eigen::Matrix<Scalar, Features, Features>& task_to_image = inverse.matrix;
    probe(StepSignal::kJxPseudoInverse, jx_pinv);
    probe(StepSignal::kImageToTask, image_to_task);
    probe(StepSignal::kTaskToImage, task_to_image);

    // Errors.
    const FeatureVector& d_hat = in.normal_estimate;
    const FeatureVector dx = in.x_px - in.xd_px;
    const Scalar lambda = in.lambda_n;
    const Scalar dlambda = lambda - in.lambda_d_n;
    const Scalar dforce = force_integral_ns_;

    // (36): s_xN, then R·d̂ by (35).
    const FeatureVector xdot_free = in.dxd_px_s - c.alpha * dx;  // ẋ_d − αΔx
    const FeatureVector s_m = jm_t.transpose() * (in.dq_rad_s - jx_pinv * xdot_free);
    const FeatureVector s_xn = c.beta * dforce * (task_to_image.transpose() * c.kp.cwiseProduct(dx)) +
                               (c.kappa * dlambda + c.gamma * dforce) * s_m;
    FeatureVector r_d_hat = d_hat;
    Scalar rotation_sin = Scalar(0);
    Scalar rotation_cos = Scalar(1);
    if constexpr (Features == 2) {
      const RotatedNormal<Scalar> rotated = rotate_normal<Scalar>(d_hat, s_xn, c.rotation, c.rotation_boundary);
      r_d_hat = rotated.direction;
      rotation_sin = rotated.sin_angle;
      rotation_cos = rotated.cos_angle;
    }

    // (16), (20), (21).
    const FeatureVector xdot_r = xdot_free + c.beta * (task_to_image * r_d_hat) * dforce;
    const JointVector dq_r = jx_pinv * xdot_r;
    const JointVector s = in.dq_rad_s - dq_r;
    probe(StepSignal::kImageError, dx);
    probe(StepSignal::kForceError, dlambda);
    probe(StepSignal::kForceIntegral, dforce);
    probe(StepSignal::kFreeMotionRate, xdot_free);
    probe(StepSignal::kSM, s_m);
    probe(StepSignal::kSXN, s_xn);
    probe(StepSignal::kRotatedNormal, r_d_hat);
    probe(StepSignal::kReferenceImageRate, xdot_r);
    probe(StepSignal::kReferenceJointRate, dq_r);
    probe(StepSignal::kSlidingVector, s);

    // q̈_r, then θ_d of (25).
    JointVector ddq_r = ddq_r_filtered_;
    if (has_previous_) {
      const Scalar tau_filter_s = Scalar(1) / (Scalar(6.283185307179586) * c.ddq_r_filter_hz);
      const Scalar blend = in.dt_s / (in.dt_s + tau_filter_s);
      ddq_r += blend * ((dq_r - previous_dq_r_) / in.dt_s - ddq_r_filtered_);
    }
    const auto factors = dynamics_regressor_factors<Scalar, Joints>(in.dq_rad_s, dq_r, ddq_r);
    probe(StepSignal::kReferenceJointAcceleration, ddq_r);
    probe(StepSignal::kRegressorFactors, factors);
    JointVector wd_theta_d = JointVector::Zero();  // Ŵ_d·θ_d = Σ_b factor_b·(Ŵ_d,b·θ)
    for (int b = 0; b < kRegressorBlocks; ++b) {
      wd_theta_d += factors(b) * apply(weights_.w_d.template middleCols<Neurons>(b * Neurons), theta_);
    }

    // (28): robust terms.
    Eigen::Matrix<Scalar, Joints, Features> k_m;
    JointVector k_f;
    for (int i = 0; i < Joints; ++i) {
      for (int j = 0; j < Features; ++j) {
        k_m(i, j) = Scalar(Signs::kRobustM) * c.km_bar * switching(s(i) * d_hat(j) * lambda);
      }
      k_f(i) = Scalar(Signs::kRobustF) * c.kf * switching(s(i) * lambda);
    }

    // (27).
    JointVector tau = -jx.transpose() * c.kp.cwiseProduct(dx) - c.kv.cwiseProduct(s) +
                      wd_theta_d - jm_t * d_hat * lambda - wf_theta * lambda +
                      jm_t * r_d_hat * (c.kappa * dlambda + c.gamma * dforce) -
                      k_m * d_hat * lambda - k_f * lambda;
    probe(StepSignal::kWdThetaD, wd_theta_d);
    probe(StepSignal::kRobustM, k_m);
    probe(StepSignal::kRobustF, k_f);
    probe(StepSignal::kTorqueUnclipped, tau);
    if (!tau.allFinite()) {
      out.status = StepStatus::kNonFiniteOutput;
      return out;
    }
    const JointVector tau_limited = tau.cwiseMax(-c.torque_limit_nm).cwiseMin(c.torque_limit_nm);
    diag.torque_limited = tau_limited != tau;

    // (29)–(34).
    const Scalar dt = in.dt_s;
    adapt_weights(AdaptationSignals{s, jm_t, jx_pinv, task_to_image, factors, dx, d_hat,
                                    in.dq_rad_s, lambda, dt}, probe);

    force_integral_ns_ += dlambda * dt;
    previous_dq_r_ = dq_r;
    ddq_r_filtered_ = ddq_r;
    has_previous_ = true;

    out.tau_nm = tau_limited;
    diag.s = s;
    diag.dx_px = dx;
    diag.s_xn = s_xn;
    diag.dlambda_n = dlambda;
    diag.dforce_ns = dforce;
    diag.rotation_sin = rotation_sin;
    diag.rotation_cos = rotation_cos;
    return out;
  }

 public:

  [[nodiscard]] const Config& config() const { return config_; }
  [[nodiscard]] const Weights& weights() const { return weights_; }
  [[nodiscard]] const ConfigCheck& config_check() const { return config_check_; }
  [[nodiscard]] bool initialised() const { return initialised_; }
  [[nodiscard]] Scalar force_integral_ns() const { return force_integral_ns_; }
  // Cumulative count of weight elements the projection (34) held at a bound, per network.
  [[nodiscard]] const std::array<std::uint64_t, kNetworkCount>& projection_hits() const {
    return projection_hits_;
  }
  // Frobenius norm of each network's weights (for logs; not needed by the step). Fixed-point
  // weights are summed in double: their squares need not fit the format.
  [[nodiscard]] std::array<Scalar, kNetworkCount> weight_norms() const {
    if constexpr (kFixedPoint<Scalar>) {
      const auto norm = [](const auto& w) {
        double sum = 0.0;
        for (Eigen::Index i = 0; i < w.size(); ++i) sum += static_cast<double>(w.data()[i]) * static_cast<double>(w.data()[i]);
        return sum;
      };
      double m2 = 0.0;
      double x2 = 0.0;
      for (const auto& w : weights_.w_m) m2 += norm(w);
      for (const auto& w : weights_.w_x) x2 += norm(w);
      return {Scalar(std::sqrt(m2)), Scalar(std::sqrt(x2)), Scalar(std::sqrt(norm(weights_.w_f))),
              Scalar(std::sqrt(norm(weights_.w_d)))};
    } else {
      Scalar m2 = Scalar(0);
      Scalar x2 = Scalar(0);
      for (const auto& w : weights_.w_m) m2 += w.squaredNorm();
      for (const auto& w : weights_.w_x) x2 += w.squaredNorm();
      return {std::sqrt(m2), std::sqrt(x2), weights_.w_f.norm(), weights_.w_d.norm()};
    }
  }

 private:
  [[nodiscard]] StepStatus check_input(const Input& in) const {
    if (!initialised_) return StepStatus::kNotInitialised;
    if (!in.q_rad.allFinite() || !in.dq_rad_s.allFinite() || !in.x_px.allFinite() ||
        !is_finite(in.lambda_n) || !in.normal_estimate.allFinite() || !in.xd_px.allFinite() ||
        !in.dxd_px_s.allFinite() || !is_finite(in.lambda_d_n)) {
      return StepStatus::kNonFiniteInput;
    }
    if (!(in.dt_s > Scalar(0)) || !(in.dt_s <= config_.dt_max_s)) return StepStatus::kBadTimeStep;
    // The law divides by nothing of d̂ but takes it as a unit normal (R, n_q, the projection of s):
    // a finite d̂ far from unit length (1e289 in one fuzzed step) runs the step to a clipped torque
    // and leaves NaN weights behind.
    if (!(absolute(in.normal_estimate.squaredNorm() - Scalar(1)) <= Scalar(1e-3))) return StepStatus::kNormalNotUnit;
    if (!in.feature_valid) return StepStatus::kFeatureNotVisible;
    if (in.t_ns - in.feature_exposure_ns > config_.feature_max_age_ns) return StepStatus::kFeatureStale;
    return StepStatus::kOk;
  }

  [[nodiscard]] Output& singular(Output& out) const {
    out.status = StepStatus::kSingularJacobian;
    return out;
  }

  [[nodiscard]] Scalar switching(Scalar x) const {
    if (config_.switching == SwitchingMode::kBoundaryLayer) {
      const Scalar ratio = x / config_.switching_boundary;
      return ratio > Scalar(1) ? Scalar(1) : (ratio < Scalar(-1) ? Scalar(-1) : ratio);
    }
    return static_cast<Scalar>((x > Scalar(0)) - (x < Scalar(0)));
  }

  // W·x for the networks' short, wide W (Joints or Features rows, up to 280 columns), column by
  // column into a few accumulators. Eigen's general matrix-vector kernel is blocked for SIMD
  // packets; on a scalar FPU (the Cortex-M7) its bookkeeping costs several times the work.
  template <typename Matrix, typename Vector>
  [[nodiscard]] static Eigen::Matrix<Scalar, Matrix::RowsAtCompileTime, 1> apply(const Matrix& w, const Vector& x) {
    Eigen::Matrix<Scalar, Matrix::RowsAtCompileTime, 1> y = w.col(0) * x(0);
#pragma GCC unroll 4
    for (Eigen::Index col = 1; col < Matrix::ColsAtCompileTime; ++col) y += w.col(col) * x(col);
    return y;
  }

  // What the update laws (29)–(33) are driven by at this step (references into step()'s frame).
  struct AdaptationSignals {
    const JointVector& s;                                            // (21)
    const Eigen::Matrix<Scalar, Joints, Features>& jm_t;             // Ĵ_mᵀ
    const Eigen::Matrix<Scalar, Joints, Features>& jx_pinv;          // Ĵ⁺
    const Eigen::Matrix<Scalar, Features, Features>& task_to_image;  // (Ĵ_m Ĵ⁺)⁻¹
    const Eigen::Matrix<Scalar, kRegressorBlocks, 1>& factors;       // θ_d's block factors
    const FeatureVector& dx_px;
    const FeatureVector& d_hat;
    const JointVector& dq_rad_s;
    Scalar lambda_n;
    Scalar dt_s;
  };

  // (29)–(34), forward Euler over dt. The leakage −k(Ŵ − Ŵ⁰) first, on one slice of the weights
  // a step (see leak_slice()); then every weight moves by its law and is projected:
  // Ŵ ← Π(Ŵ + a·θᵀ). Not inlined into step(), whose frame would otherwise hold its temporaries
  // too (on the M7 in double: 1,296 bytes inlined, 1,112 + 128 apart).
  template <typename Probe>
  [[gnu::noinline]] void adapt_weights(const AdaptationSignals& in, Probe& probe) {
    const Config& c = config_;
    const Scalar dt = in.dt_s;
    const Scalar lambda = in.lambda_n;
    const FeatureVector& d_hat = in.d_hat;
    // What drives (29), (30), (32): s, or s_T = s − n_q (d̂ᵀĴ_m s). n_q = Ĵ⁺(Ĵ_mĴ⁺)⁻¹d̂ is the
    // joint motion that moves the tool by d̂ as the estimates see it (d̂ᵀĴ_m n_q = 1), the
    // direction along which (16) feeds the force integral back. Selected by a factor, not a
    // branch, so that both directions cost the same.
    const Scalar normal_part = (in.jm_t * d_hat).dot(in.s);  // d̂ᵀĴ_m s
    const JointVector normal_motion = in.jx_pinv * (in.task_to_image * d_hat);
    const Scalar motion_only =
        c.update_direction == UpdateDirection::kMotion ? Scalar(1) : Scalar(0);
    const JointVector s_adapt = in.s - (motion_only * normal_part) * normal_motion;
    probe(StepSignal::kNormalPart, normal_part);
    probe(StepSignal::kNormalMotion, normal_motion);
    probe(StepSignal::kAdaptationVector, s_adapt);
    leak_slice(dt);
    // Ŵ_d by blocks as well: its block b moves with (s·factor_b)·θᵀ.
    const JointVector s_d = (Scalar(Signs::kAdaptD) * dt * c.l_d) * s_adapt;
    probe(StepSignal::kUpdateD, s_d);
    bool held_d = false;
    for (int b = 0; b < kRegressorBlocks; ++b) {
      auto block = weights_.w_d.template middleCols<Neurons>(b * Neurons);
      held_d |= adapt(block, (in.factors(b) * s_d).eval(), theta_, c.bounds_d, probe, StepSignal::kIncrementD);
    }
    probe(StepSignal::kWeightsD, weights_.w_d);
    count_projection(Network::kD, held_d);
    bool held_m = false;
    for (int j = 0; j < Features; ++j) {
      const JointVector e_m = (Scalar(Signs::kAdaptM) * dt * c.l_m * d_hat(j) * lambda) * s_adapt;
      probe(StepSignal::kUpdateM, e_m);
      held_m |= adapt(weights_.w_m[static_cast<std::size_t>(j)], e_m, theta_, c.bounds_m, probe, StepSignal::kIncrementM);
      probe(StepSignal::kWeightsM, weights_.w_m[static_cast<std::size_t>(j)]);
    }
    count_projection(Network::kM, held_m);
    const FeatureVector kp_dx = c.kp.cwiseProduct(in.dx_px);
    bool held_x = false;
    for (int j = 0; j < Joints; ++j) {
      const FeatureVector e_x = (Scalar(Signs::kAdaptX) * dt * c.l_x * in.dq_rad_s(j)) * kp_dx;
      probe(StepSignal::kUpdateX, e_x);
      held_x |= adapt(weights_.w_x[static_cast<std::size_t>(j)], e_x, theta_, c.bounds_x, probe, StepSignal::kIncrementX);
      probe(StepSignal::kWeightsX, weights_.w_x[static_cast<std::size_t>(j)]);
    }
    count_projection(Network::kX, held_x);
    const JointVector s_f = (Scalar(Signs::kAdaptF) * dt * c.l_f * lambda) * s_adapt;
    probe(StepSignal::kUpdateF, s_f);
    count_projection(Network::kF, adapt(weights_.w_f, s_f, theta_, c.bounds_f, probe, StepSignal::kIncrementF));
    probe(StepSignal::kWeightsF, weights_.w_f);
  }

  // The σ-leakage −k(Ŵ − Ŵ⁰) of (29)–(33), applied to one slice of the weights per step: the
  // neuron columns j ≡ phase (mod kLeakageSlices) of every network, with kLeakageSlices·dt·k, so
  // each weight leaks once every kLeakageSlices steps by what it would have leaked in between.
  // k·dt is about 10⁻⁶ at the paper's gains, so the staggering changes a weight by about
  // 28·(k·dt)² of its distance to the target every 8 steps (3·10⁻¹¹), and it saves a multiply-add
  // and a load per weight and step; the slices are equal (constant cost per step). The factor is clipped at 1 (reset to the target): stable for any k·dt. Written
  // w − f·(w − Ŵ⁰) so that a weight at its target stays there bit for bit.
  static constexpr int kLeakageSlices = Neurons % 8 == 0 ? 8 : 1;
  static_assert((kLeakageSlices & (kLeakageSlices - 1)) == 0,
                "the phase wraps by a mask, not a branch");

  void leak_slice(Scalar dt) {
    const Config& c = config_;
    const Scalar to_prior = c.leakage_target == LeakageTarget::kInitial ? Scalar(1) : Scalar(0);
    const Scalar slice_dt = Scalar(-Signs::kLeakage * kLeakageSlices) * dt;
    const auto factor = [slice_dt](Scalar k) {
      return fixed_cost::minimum(slice_dt * k, Scalar(1));
    };
    const Weights& prior = *prior_;
    const int phase = leak_phase_;
    leak(weights_.w_d, prior.w_d, phase, factor(c.k1), to_prior);
    for (std::size_t j = 0; j < weights_.w_m.size(); ++j)
      leak(weights_.w_m[j], prior.w_m[j], phase, factor(c.k2), to_prior);
    for (std::size_t j = 0; j < weights_.w_x.size(); ++j)
      leak(weights_.w_x[j], prior.w_x[j], phase, factor(c.k3), to_prior);
    leak(weights_.w_f, prior.w_f, phase, factor(c.k4), to_prior);
    leak_phase_ = (phase + 1) & (kLeakageSlices - 1);
  }

  template <typename Matrix>
  static void leak(Matrix& w, const Matrix& prior, int phase, Scalar factor, Scalar to_prior) {
    static_assert(Matrix::ColsAtCompileTime % kLeakageSlices == 0,
                  "equal slices: the same cost every step");
    for (Eigen::Index col = phase; col < Matrix::ColsAtCompileTime; col += kLeakageSlices) {
      for (Eigen::Index row = 0; row < Matrix::RowsAtCompileTime; ++row) {
        const Scalar current = w(row, col);
        w(row, col) = current - factor * (current - to_prior * prior(row, col));
      }
    }
  }

  // w ← Π(w + a·bᵀ): one forward-Euler step of an update law (29)–(33) (its leakage aside) and
  // the projection (34), element by element in one pass (no temporary outer product, no
  // branch). Returns whether the projection held an element. NaN cannot arrive here: the inputs
  // are checked, and a non-finite τ returns before the update.
  template <typename Matrix, typename RowFactors, typename ColumnFactors, typename Probe>
  [[nodiscard]] static bool adapt(Matrix& w, const RowFactors& a, const ColumnFactors& b,
                                  const WeightBounds<Scalar>& bounds, Probe& probe, StepSignal increment) {
    static_assert(Matrix::InnerStrideAtCompileTime == 1 && !Matrix::IsRowMajor,
                  "a column's elements are adjacent");
    // Locals, not references: w's stores could alias the bounds and a, so the compiler would
    // reload them for every element.
    const Scalar lower = bounds.lower;
    const Scalar upper = bounds.upper;
    constexpr int kRows = Matrix::RowsAtCompileTime;
    std::array<Scalar, static_cast<std::size_t>(kRows)> a_local{};
    for (int row = 0; row < kRows; ++row) a_local[static_cast<std::size_t>(row)] = a(row);
    Scalar lowest = lower;
    Scalar highest = upper;
    // Four columns per loop iteration: the loop's own compare-and-branch was a fifth of the work.
#pragma GCC unroll 4
    for (Eigen::Index col = 0; col < Matrix::ColsAtCompileTime; ++col) {
      const Scalar b_col = b(col);
      Scalar* element = &w(0, col);
      for (int row = 0; row < kRows; ++row) {
        const Scalar step = a_local[static_cast<std::size_t>(row)] * b_col;
        probe(increment, step);
        const Scalar value = element[row] + step;
        lowest = fixed_cost::minimum(lowest, value);
        highest = fixed_cost::maximum(highest, value);
        element[row] = fixed_cost::minimum(fixed_cost::maximum(value, lower), upper);
      }
    }
    return (lowest < lower) | (highest > upper);
  }
  // A network's projection hits: the steps in which the projection held one of its elements.
  void count_projection(Network network, bool held) {
    projection_hits_[static_cast<std::size_t>(network)] += static_cast<std::uint64_t>(held);
  }

  template <typename Matrix>
  [[nodiscard]] static bool inside(const Matrix& w, const WeightBounds<Scalar>& bounds) {
    return (w.array() >= bounds.lower).all() && (w.array() <= bounds.upper).all();
  }
  template <typename Array>
  [[nodiscard]] static bool within(const Array& matrices, const WeightBounds<Scalar>& bounds) {
    for (const auto& w : matrices) {
      if (!inside(w, bounds)) return false;
    }
    return true;
  }
  [[nodiscard]] static bool all_finite(const Weights& w) {
    for (const auto& m : w.w_m) {
      if (!m.allFinite()) return false;
    }
    for (const auto& x : w.w_x) {
      if (!x.allFinite()) return false;
    }
    return w.w_f.allFinite() && w.w_d.allFinite();
  }

  Config config_{};
  ConfigCheck config_check_{"init", "init() has not been called"};
  Weights weights_{};
  const Weights* prior_ = nullptr;  // Ŵ⁰: the initial weights, the caller's (see init())
  RbfLayer<Scalar, Joints, Neurons> rbf_{};
  Activations theta_ = Activations::Zero();
  Scalar force_integral_ns_ = Scalar(0);
  JointVector previous_dq_r_ = JointVector::Zero();
  JointVector ddq_r_filtered_ = JointVector::Zero();
  bool has_previous_ = false;
  int leak_phase_ = 0;  // the weight slice the next step leaks (leak_slice())
  bool initialised_ = false;
  std::array<std::uint64_t, kNetworkCount> projection_hits_{};
};

}  // namespace vforce::control
