// Physical parameters of the simulated rig. Plain aggregates: the scenario loader fills them and
// validates every field; the models below take them by const reference and never re-check.
#pragma once

#include <array>
#include <cstdint>

namespace vforce::model {

// Planar two-link arm in a vertical plane: uniform rods, centre of mass at l/2, I = m·l²/12.
struct ArmParams {
  double link1_length_m = 0.50;
  double link2_length_m = 0.45;
  double link1_mass_kg = 2.5;
  double link2_mass_kg = 2.0;
  double gravity_m_s2 = 9.81;  // along −r2
  std::array<double, 2> viscous_friction_nm_s_rad{0.0, 0.0};  // [Nm·s/rad]
  std::array<double, 2> coulomb_friction_nm{0.0, 0.0};        // [Nm]
  // Coulomb friction is tanh-regularised below this joint speed so RK4 sees a smooth field.
  double coulomb_smoothing_rad_s = 1e-3;
  std::array<double, 2> torque_limit_nm{0.0, 0.0};  // [Nm]; 0 = no limit
};

// Ψ(r) = sin(a·r1 + b) − r2; the base (origin) lies on the Ψ > 0 side.
struct SurfaceParams {
  double a_1_m = 1.2;   // [1/m]
  double b_rad = 0.25;  // [rad]
};

enum class ContactModel : std::uint8_t {
  kRigid,      // λ is a Lagrange multiplier, Baumgarte-stabilised
  kCompliant,  // normal spring-damper on penetration
};

struct ContactParams {
  ContactModel model = ContactModel::kRigid;
  // false: the tool may leave the surface when the required λ would be negative (a real surface);
  // true: the tool is held on it (a groove), used to test the constraint solver on its own.
  bool bilateral = false;
  double baumgarte_omega_rad_s = 200.0;  // drift of Ψ is critically damped at this rate
  double stiffness_n_m = 1e5;            // compliant model only
  double damping_n_s_m = 500.0;          // compliant model only
};

// Pinhole camera looking along the plane's normal:
// x = c + (f·k/Z)·diag(1, −1)·Rot(θc)·(r − o), then optional radial distortion.
struct CameraParams {
  double focal_length_m = 0.012;
  double pixel_density_px_m = 1e5;  // [px/m] on the sensor
  double depth_m = 1.2;
  double rotation_rad = 0.30;  // about the optical axis
  std::array<double, 2> principal_point_px{320.0, 240.0};
  std::array<double, 2> image_size_px{640.0, 480.0};  // visible: 0 ≤ u < width, 0 ≤ v < height
  double radial_k1 = 0.0;  // x_dist = c + (x − c)(1 + k1·ρ²), ρ = |x − c| / (f·k) [normalised]
};

// How the true camera delivers frames (the nominal model has no such thing).
struct CameraStreamParams {
  double frame_rate_hz = 1000.0;
  double latency_s = 0.0;  // exposure to delivery
  double pixel_noise_std_px = 0.0;
  std::uint64_t noise_seed = 1;
};

struct EncoderParams {
  bool ideal = true;  // ideal: q and q̇ as the plant has them
  std::uint32_t counts_per_rev = 1u << 19;
  // q̇ from the backward difference of counts, then a first-order low-pass at this cut-off.
  double velocity_filter_hz = 200.0;
};

struct ForceSensorParams {
  double mount_angle_rad = 0.0;  // sensor x axis relative to link 2
  std::array<double, 2> bias_n{0.0, 0.0};
  double noise_std_n = 0.0;
  double range_n = 200.0;  // per axis; beyond it the reading clips and is flagged saturated
  std::uint64_t noise_seed = 2;
};

// A physical rig: what the true plant is, or what the controller is told (nominal).
struct RigParams {
  ArmParams arm;
  SurfaceParams surface;
  CameraParams camera;
};

}  // namespace vforce::model
