// The true plant: the arm of ArmDynamics in contact with the Surface.
// Rigid contact: λ is the Lagrange multiplier that keeps Ψ(h(q)) = 0, solved at every RK4 stage
// with Baumgarte stabilisation (Ψ̈ + 2ωΨ̇ + ω²Ψ = 0). Unilateral: when the required λ would be
// negative the tool separates and flies free until it hits the surface again (plastic impact,
// located by bisection). Compliant contact: a normal spring-damper on the penetration depth.
// The plant has no clock: time advances only when integrate() is called.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "vforce/model/arm_dynamics.hpp"
#include "vforce/model/rig_params.hpp"
#include "vforce/model/surface.hpp"

namespace vforce::sim {

struct PlantState {
  Eigen::Vector2d q_rad = Eigen::Vector2d::Zero();
  Eigen::Vector2d dq_rad_s = Eigen::Vector2d::Zero();
};

class Plant {
 public:
  // start_in_contact: the initial pose is taken to lie on the surface (rigid model).
  Plant(const model::ArmParams& arm, const model::SurfaceParams& surface, const model::ContactParams& contact,
        const PlantState& initial, bool start_in_contact);

  // Advances the plant by h_s seconds with the joint torque held constant (one RK4 step, split
  // at an impact).
  void integrate(const Eigen::Vector2d& tau_nm, double h_s);
  // The joints are stopped dead (a holding brake): the velocity becomes zero, the pose stays.
  void stop_motion() { state_.dq_rad_s.setZero(); }

  [[nodiscard]] const PlantState& state() const { return state_; }
  [[nodiscard]] bool in_contact() const { return in_contact_; }
  // Contact force magnitude λ [N] at the current state under the torque last applied; the force
  // on the tool is f = d·λ.
  [[nodiscard]] double lambda_n() const { return lambda_n_; }
  [[nodiscard]] Eigen::Vector2d contact_force_world_n() const;
  [[nodiscard]] Eigen::Vector2d tool_position_m() const;
  [[nodiscard]] double psi() const;  // Ψ at the tool
  [[nodiscard]] double total_energy_j() const;
  [[nodiscard]] std::uint64_t impacts() const { return impacts_; }
  [[nodiscard]] std::uint64_t separations() const { return separations_; }
  [[nodiscard]] const model::ArmDynamics& arm() const { return arm_; }
  [[nodiscard]] const model::Surface& surface() const { return surface_; }

 private:
  struct Rates {
    Eigen::Vector2d dq_rad_s;
    Eigen::Vector2d ddq_rad_s2;
    double lambda_n;
  };

  [[nodiscard]] Rates rates(const PlantState& s, const Eigen::Vector2d& tau_nm,
                            bool constrained) const;
  [[nodiscard]] PlantState rk4(const PlantState& s, const Eigen::Vector2d& tau_nm, double h_s,
                               bool constrained) const;
  // G = ∂Ψ/∂q = ∇Ψᵀ·J_m, a row.
  [[nodiscard]] Eigen::RowVector2d constraint_row(const Eigen::Vector2d& q_rad) const;
  void land_on_surface(PlantState& s) const;
  [[nodiscard]] bool rigid() const { return contact_.model == model::ContactModel::kRigid; }

  model::ArmDynamics arm_;
  model::Surface surface_;
  model::ContactParams contact_;
  PlantState state_;
  bool in_contact_;
  Eigen::Vector2d tau_held_nm_ = Eigen::Vector2d::Zero();
  double lambda_n_ = 0.0;
  std::uint64_t impacts_ = 0;
  std::uint64_t separations_ = 0;
};

}  // namespace vforce::sim
