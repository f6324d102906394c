#include "vforce/sim/plant.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

namespace vforce::sim {
namespace {

// Bisection halvings that place an impact within h·2⁻⁶⁰ of the true instant: below double
// resolution of any substep, and a fixed count so every run takes the same path.
constexpr int kImpactBisections = 60;
// Newton iterations that move q onto Ψ = 0 after an impact (quadratic convergence from ~1e-10 m).
constexpr int kProjectionIterations = 3;

PlantState add(const PlantState& s, double h, const Eigen::Vector2d& dq, const Eigen::Vector2d& ddq) {
  return {s.q_rad + h * dq, s.dq_rad_s + h * ddq};
}

}  // namespace

Plant::Plant(const model::ArmParams& arm, const model::SurfaceParams& surface, const model::ContactParams& contact,
             const PlantState& initial, bool start_in_contact)
    : arm_(arm),
      surface_(surface),
      contact_(contact),
      state_(initial),
      in_contact_(start_in_contact && contact.model == model::ContactModel::kRigid) {
  lambda_n_ = rates(state_, tau_held_nm_, in_contact_).lambda_n;
  if (!contact_.bilateral) lambda_n_ = std::max(lambda_n_, 0.0);
  if (!rigid()) in_contact_ = lambda_n_ > 0.0;
}

Eigen::RowVector2d Plant::constraint_row(const Eigen::Vector2d& q_rad) const {
  return surface_.gradient(arm_.tool_position_m(q_rad)).transpose() * arm_.jacobian(q_rad);
}

Plant::Rates Plant::rates(const PlantState& s, const Eigen::Vector2d& tau_nm,
                          bool constrained) const {
  const Eigen::Vector2d& q = s.q_rad;
  const Eigen::Vector2d& dq = s.dq_rad_s;
  const Eigen::Matrix2d mass = arm_.mass_matrix(q);
  const Eigen::Vector2d free_torque = arm_.limit_torque_nm(tau_nm) + arm_.friction_torque_nm(dq) -
                                      arm_.coriolis(q, dq) * dq - arm_.gravity_torque_nm(q);
  const Eigen::Matrix2d mass_inv = mass.inverse();  // 2×2, positive definite
  const Eigen::Vector2d r = arm_.tool_position_m(q);
  const Eigen::Matrix2d jac = arm_.jacobian(q);
  const Eigen::Vector2d grad = surface_.gradient(r);
  const Eigen::Vector2d normal = grad / grad.norm();
  const Eigen::Vector2d contact_torque_per_n = jac.transpose() * normal;  // J_mᵀ·d [Nm/N]

  double lambda = 0.0;
  if (rigid() && constrained) {
    const Eigen::RowVector2d g_row = grad.transpose() * jac;
    const Eigen::Vector2d dr = jac * dq;
    const double psi = surface_.psi(r);
    const double psi_dot = g_row * dq;
    const double g_dot_dq = dr.dot(surface_.hessian(r) * dr) + grad.dot(arm_.jacobian_dot_qdot(q, dq));
    const double omega = contact_.baumgarte_omega_rad_s;
    const double target_psi_ddot = -2.0 * omega * psi_dot - omega * omega * psi;
    // G·M⁻¹·J_mᵀd > 0 away from singular poses; at one the constraint cannot be held, λ = 0.
    const double effective = g_row * mass_inv * contact_torque_per_n;
    if (effective > 1e-12) {
      lambda = (target_psi_ddot - g_dot_dq - g_row * mass_inv * free_torque) / effective;
    }
  } else if (!rigid()) {
    const double grad_norm = grad.norm();
    const double penetration_m = -surface_.psi(r) / grad_norm;
    if (penetration_m > 0.0) {
      const double penetration_rate_m_s = -(grad.dot(jac * dq)) / grad_norm;
      lambda = std::max(0.0, contact_.stiffness_n_m * penetration_m +
                                 contact_.damping_n_s_m * penetration_rate_m_s);
    }
  }
  return {dq, mass_inv * (free_torque + contact_torque_per_n * lambda), lambda};
}

PlantState Plant::rk4(const PlantState& s, const Eigen::Vector2d& tau_nm, double h_s,
                      bool constrained) const {
  const Rates k1 = rates(s, tau_nm, constrained);
  const Rates k2 = rates(add(s, 0.5 * h_s, k1.dq_rad_s, k1.ddq_rad_s2), tau_nm, constrained);
  const Rates k3 = rates(add(s, 0.5 * h_s, k2.dq_rad_s, k2.ddq_rad_s2), tau_nm, constrained);
  const Rates k4 = rates(add(s, h_s, k3.dq_rad_s, k3.ddq_rad_s2), tau_nm, constrained);
  const double w = h_s / 6.0;
  return {s.q_rad + w * (k1.dq_rad_s + 2.0 * k2.dq_rad_s + 2.0 * k3.dq_rad_s + k4.dq_rad_s),
          s.dq_rad_s + w * (k1.ddq_rad_s2 + 2.0 * k2.ddq_rad_s2 + 2.0 * k3.ddq_rad_s2 + k4.ddq_rad_s2)};
}

void Plant::land_on_surface(PlantState& s) const {
  // Minimum-norm joint correction onto Ψ = 0, then a plastic impulse that removes the normal
  // velocity: Δq̇ = −M⁻¹Gᵀ(Gq̇)/(GM⁻¹Gᵀ).
  for (int i = 0; i < kProjectionIterations; ++i) {
    const Eigen::RowVector2d g_row = constraint_row(s.q_rad);
    s.q_rad -= g_row.transpose() * (surface_.psi(arm_.tool_position_m(s.q_rad)) / g_row.squaredNorm());
  }
  const Eigen::RowVector2d g_row = constraint_row(s.q_rad);
  const double approach_speed = g_row * s.dq_rad_s;
  if (approach_speed < 0.0) {
    const Eigen::Vector2d mass_inv_gt = arm_.mass_matrix(s.q_rad).inverse() * g_row.transpose();
    s.dq_rad_s -= mass_inv_gt * (approach_speed / (g_row * mass_inv_gt));
  }
}

void Plant::integrate(const Eigen::Vector2d& tau_nm, double h_s) {
  tau_held_nm_ = tau_nm;
  if (rigid() && in_contact_ && !contact_.bilateral &&
      rates(state_, tau_nm, true).lambda_n < 0.0) {
    in_contact_ = false;  // the surface would have to pull: the tool lifts off
    ++separations_;
  }

  if (!rigid() || in_contact_) {
    state_ = rk4(state_, tau_nm, h_s, in_contact_);
  } else {
    const PlantState free_end = rk4(state_, tau_nm, h_s, false);
    if (surface_.psi(arm_.tool_position_m(free_end.q_rad)) >= 0.0) {
      state_ = free_end;
    } else {
      // Impact inside this step: find the last instant still on the free side.
      double free_s = 0.0;
      double hit_s = h_s;
      for (int i = 0; i < kImpactBisections; ++i) {
        const double mid_s = 0.5 * (free_s + hit_s);
        const PlantState mid = rk4(state_, tau_nm, mid_s, false);
        (surface_.psi(arm_.tool_position_m(mid.q_rad)) < 0.0 ? hit_s : free_s) = mid_s;
      }
      PlantState landed = free_s > 0.0 ? rk4(state_, tau_nm, free_s, false) : state_;
      land_on_surface(landed);
      in_contact_ = true;
      ++impacts_;
      state_ = h_s - free_s > 0.0 ? rk4(landed, tau_nm, h_s - free_s, true) : landed;
    }
  }

  lambda_n_ = rates(state_, tau_nm, in_contact_).lambda_n;
  if (!contact_.bilateral) lambda_n_ = std::max(lambda_n_, 0.0);
  if (!rigid()) in_contact_ = lambda_n_ > 0.0;
}

Eigen::Vector2d Plant::contact_force_world_n() const {
  return surface_.normal(tool_position_m()) * lambda_n_;
}

Eigen::Vector2d Plant::tool_position_m() const { return arm_.tool_position_m(state_.q_rad); }

double Plant::psi() const { return surface_.psi(tool_position_m()); }

double Plant::total_energy_j() const {
  return arm_.kinetic_energy_j(state_.q_rad, state_.dq_rad_s) + arm_.potential_energy_j(state_.q_rad);
}

}  // namespace vforce::sim
