// The offline fit of the controller's initial network weights, and the weight blob the firmware
// loads them from (format: firmware/include/vforce/control/weight_blob.hpp).
//
// Every network takes the shared activation θ(q) of the firmware's RbfLayer, configured from
// controller.adaptive (rbf_grid, rbf_q1_range_rad, rbf_q2_range_rad, rbf_width). The fitted
// functions of q, for a rig model "fitted" (the nominal one, or the true one for a perfectly
// calibrated baseline):
//   Jm  Ĵ_mᵀ(i,j) = row i of w_m[j]·θ  ≈ J_m(q)ᵀ(i,j) = ∂h_j/∂q_i             [m/rad]
//   J   Ĵ(i,j)    = row i of w_x[j]·θ  ≈ (J_I(h(q))·J_m(q))(i,j) = ∂x_i/∂q_j  [px/rad]
//   f   Ŵ_f θ                          ≈ J_m(q)ᵀ(d(h(q)) − d̂(q))              [m = Nm/N]
//       d: unit normal of the fitted surface at the fitted forward kinematics h(q);
//       d̂: the controller's fixed estimate, the nominal surface's normal at the nominal h(q).
//   M   block j < n of row i of w_d    ≈ M(q)(i,j)                             [kg·m²]
//   C   block n + j·n + k of row i     ≈ c_ijk(q), C(q, q̇)(i,j) = Σ_k c_ijk(q)·q̇_k  [kg·m²]
//   g   last block of row i            ≈ g_i(q)                                [N·m]
// so that Ŵ_d θ_d (θ_d from dynamics_regressor.hpp) ≈ M(q)q̈_r + C(q, q̇)q̇_r + g(q).
//
// The fit is one ridge least-squares problem: Φ holds θ(q)ᵀ for every q of a training grid over the
// RBF ranges, Y the targets (24 functions: 4 + 4 + 2 + 4 + 8 + 2), and
//   (ΦᵀΦ + ρI)·W = ΦᵀY,   ρ = ridge_relative · trace(ΦᵀΦ)/K,
// solved once (LDLT) for all targets. ρ relative to the mean diagonal of ΦᵀΦ makes the choice
// independent of the grid density and of the activations' scale. FitOptions::ridge_relative
// documents the default and what it does.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vforce/app/paper_task.hpp"
#include "vforce/control/network_weights.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/model/rig_params.hpp"
#include "vforce/setup/scenario.hpp"

namespace vforce::setup {

// The paper's networks: 2 joints, 2 image features, 40 neurons (8 × 5 grid over q), as the
// firmware builds them.
inline constexpr int kPaperJoints = app::kPaperJoints;
inline constexpr int kPaperFeatures = app::kPaperFeatures;
inline constexpr int kPaperNeurons = app::kPaperNeurons;
using PaperNetworkWeights =
    control::NetworkWeights<double, kPaperJoints, kPaperFeatures, kPaperNeurons>;

struct FitOptions {
  // Training grid: points along q1 × q2 over the RBF ranges, end points included.
  std::array<std::uint32_t, 2> training_grid{61, 61};
  // Validation grids (end points included): the whole RBF ranges, and the task region.
  std::array<std::uint32_t, 2> validation_grid{241, 241};
  std::array<std::uint32_t, 2> task_grid{101, 101};
  // The task region: contains the paper's start pose q ≈ (0.39, 2.05) rad.
  std::array<double, 2> task_q1_range_rad{0.0, 1.0};
  std::array<double, 2> task_q2_range_rad{1.5, 2.5};
  // ρ = ridge_relative · trace(ΦᵀΦ)/K. Measured (nominal rig of paper.yaml, 61 × 61 training
  // grid; RMS errors full range / task region):
  //   rbf_width 1.1 (the paper's): cond(ΦᵀΦ) = 4.0e5, so the ridge is only a guard. From
  //     ridge_relative = 0 up to 1e-5 every error and weight is the same to 2–3 digits (Jm 7.51e-3 /
  //     3.88e-3 m/rad, J 7.51 / 3.88 px/rad, g 0.128 / 0.088 Nm; max |w_x| = 719): the error is
  //     the 40-neuron basis's, not the regularisation's. 1e-3 starts to trade the full range for
  //     the task region (Jm 7.82e-3 / 3.05e-3).
  //   rbf_width 2.0: cond = 3.7e13. ridge_relative 0: max |w_x| = 5.1e4, max |w_m| = 53 (weights
  //     cancelling each other); 1e-8: |w_x| 7.9e3, |w_m| 8.3 at a Jm error of 1.16e-3 / 7.2e-4
  //     instead of 1.08e-3 / 7.9e-4.
  //   rbf_width 3.0: ΦᵀΦ is singular to double precision. ridge_relative 0: |w_m| = 1.8e3 and
  //     |w_x| = 1.9e6, beyond the controller's default weight bounds (1e3, 1e6); 1e-8: |w_m| 21,
  //     |w_x| 2.2e4.
  // The default 1e-8 leaves the paper's fit unchanged and keeps wide layouts' weights bounded.
  double ridge_relative = 1e-8;
};

// Error of one group of fitted functions over a set of joint configurations, all elements pooled.
struct FitErrorStats {
  double rms = 0.0;             // √(mean of squared errors)
  double max_abs = 0.0;         // largest absolute error
  double max_abs_target = 0.0;  // largest |target|, for scale
  std::size_t samples = 0;      // number of (configuration, element) pairs
};

struct FitGroupReport {
  std::string name;  // "Jm", "J", "f", "M", "C", "g"
  std::string unit;  // "m/rad", "px/rad", "m", "kg*m^2", "kg*m^2", "N*m"
  FitErrorStats full_range;   // validation grid over the RBF ranges
  FitErrorStats task_region;  // validation grid over the task region
};

struct FitReport {
  std::array<FitGroupReport, 6> groups;  // Jm, J, f, M, C, g
  std::size_t training_points = 0;
  double gram_trace = 0.0;               // trace(ΦᵀΦ)
  double gram_condition = 0.0;           // λ_max/λ_min of ΦᵀΦ before the ridge term (∞: singular)
  double ridge_rho = 0.0;                // ρ actually added
  // Largest |weight| of each network, to compare with controller.adaptive.bounds_m, bounds_x,
  // bounds_f and bounds_d (the controller refuses initial weights outside them).
  double max_abs_w_m = 0.0;
  double max_abs_w_x = 0.0;
  double max_abs_w_f = 0.0;
  double max_abs_w_d = 0.0;
};

struct FitResult {
  std::optional<PaperNetworkWeights> weights;  // set on success
  FitReport report;
  std::string error;  // otherwise: what was wrong (names the scenario key where there is one)
};

// Fits the initial weights to the rig model `fitted`; d̂ comes from `nominal`. camera_offset_m is
// o of the fitted camera (it matters only with radial distortion, where J_I depends on r).
// Errors: gains.rbf_grid does not have kPaperNeurons neurons, a bad RBF range or width, or bad
// options.
[[nodiscard]] FitResult fit_initial_weights(const model::RigParams& fitted, const model::RigParams& nominal,
                                            const Eigen::Vector2d& camera_offset_m,
                                            const AdaptiveGains& gains,
                                            const FitOptions& options = {});

// The fit report, one line per group (RMS and max over the full range and the task region).
[[nodiscard]] std::string fit_report_text(const FitReport& report);

struct CameraOffsetResult {
  std::optional<Eigen::Vector2d> offset_m;  // set on success
  std::string error;
};

// The camera offset o for a fit to `fitted`, solved the way the simulator solves the true
// camera's: the start pose q0 is where the true arm puts the tool on the true surface at
// task.start_r1_m, and o makes the fitted camera see the fitted forward kinematics h(q0) at
// task.start_pixel_px. For fitted = scenario.truth this is exactly the simulator's offset.
[[nodiscard]] CameraOffsetResult camera_offset_for_fit(const Scenario& scenario,
                                                       const model::RigParams& fitted);

// The weight blob of `weights` (format version 1; values stored as float64).
[[nodiscard]] std::vector<std::uint8_t> encode_weight_blob(const PaperNetworkWeights& weights);

// Writes the blob of `weights` to path; false (and error set) when the file cannot be written.
[[nodiscard]] bool write_weight_blob_file(const std::string& path,
                                          const PaperNetworkWeights& weights, std::string& error);

struct WeightBlobFileRead {
  std::optional<PaperNetworkWeights> weights;  // set on success
  control::WeightBlobStatus status = control::WeightBlobStatus::kOk;  // the loader's verdict
  std::string error;  // empty on success: the file could not be read, or the loader's status
};

// Reads a blob file and decodes it with the firmware's loader.
[[nodiscard]] WeightBlobFileRead read_weight_blob_file(const std::string& path);

}  // namespace vforce::setup
