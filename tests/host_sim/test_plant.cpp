// The true plant: energy, constraint, statics and the unilateral contact.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "support/paper_rig.hpp"
#include "vforce/sim/plant.hpp"

namespace vforce::sim {
namespace {

using testing::paper_true_arm;
using testing::paper_true_surface;

constexpr double kSubstepS = 1e-4;

// A pose with the tool on the surface at r1.
PlantState on_surface(const model::ArmParams& arm, const model::SurfaceParams& surface, double r1_m) {
  const auto q = model::ArmDynamics(arm).inverse_kinematics(model::Surface(surface).point_at(r1_m));
  EXPECT_TRUE(q.has_value());
  return {*q, Eigen::Vector2d::Zero()};
}

// The torque that presses the tool on the surface with force_n (along −d) and holds gravity.
Eigen::Vector2d pressing_torque(const Plant& plant, double force_n) {
  const Eigen::Vector2d q = plant.state().q_rad;
  const Eigen::Vector2d d = plant.surface().normal(plant.tool_position_m());
  return plant.arm().gravity_torque_nm(q) - plant.arm().jacobian(q).transpose() * d * force_n;
}

void run(Plant& plant, const Eigen::Vector2d& tau_nm, double duration_s) {
  const auto steps = static_cast<int>(std::llround(duration_s / kSubstepS));
  for (int i = 0; i < steps; ++i) plant.integrate(tau_nm, kSubstepS);
}

TEST(Plant, FreeMotionConservesTotalEnergy) {
  // The surface sits at r2 ≈ 1 m, beyond the arm's 0.955 m reach: free motion under gravity.
  const model::SurfaceParams far_surface{0.01, 1.5707963267948966};
  Plant plant(paper_true_arm(), far_surface, model::ContactParams{}, {{0.8, 0.6}, {1.0, -2.0}}, false);
  const double energy0 = plant.total_energy_j();
  double worst_relative = 0.0;
  for (int i = 0; i < 100000; ++i) {  // 10 s
    plant.integrate(Eigen::Vector2d::Zero(), kSubstepS);
    worst_relative = std::max(worst_relative, std::abs(plant.total_energy_j() - energy0) / std::abs(energy0));
  }
  EXPECT_LT(worst_relative, 1e-6);
  EXPECT_EQ(plant.impacts(), 0u);
  EXPECT_GT(std::abs(plant.state().dq_rad_s(0)), 0.0);  // it did move
}

TEST(Plant, SlidingOnRigidSurfaceWithoutGravityConservesKineticEnergyAndStaysOnIt) {
  model::ArmParams arm = paper_true_arm();
  arm.gravity_m_s2 = 0.0;
  model::ContactParams contact;
  contact.bilateral = true;  // held on the surface whatever λ it takes
  const model::SurfaceParams surface = paper_true_surface();
  PlantState start = on_surface(arm, surface, 0.20);
  // A tangential tool velocity of 0.05 m/s, mapped to joint space.
  const model::ArmDynamics model(arm);
  const Eigen::Vector2d grad = model::Surface(surface).gradient(model.tool_position_m(start.q_rad));
  const Eigen::Vector2d tangent = Eigen::Vector2d(-grad(1), grad(0)).normalized();
  start.dq_rad_s = model.jacobian(start.q_rad).inverse() * (0.05 * tangent);

  Plant plant(arm, surface, contact, start, true);
  const double kinetic0 = plant.total_energy_j();  // U = 0 without gravity
  const Eigen::Vector2d tool0 = plant.tool_position_m();
  double worst_relative = 0.0;
  double worst_psi = 0.0;
  for (int i = 0; i < 20000; ++i) {  // 2 s
    plant.integrate(Eigen::Vector2d::Zero(), kSubstepS);
    worst_relative = std::max(worst_relative, std::abs(plant.total_energy_j() - kinetic0) / kinetic0);
    worst_psi = std::max(worst_psi, std::abs(plant.psi()));
  }
  EXPECT_LT(worst_relative, 1e-6);
  EXPECT_LT(worst_psi, 1e-9);
  EXPECT_GT((plant.tool_position_m() - tool0).norm(), 0.09);  // slid about 0.1 m
  EXPECT_GT(std::abs(plant.lambda_n()), 1e-6);                 // the surface did bend the path
}

TEST(Plant, HoldingAPoseInContactGivesTheAnalyticContactForce) {
  const model::ArmParams arm = paper_true_arm();
  Plant plant(arm, paper_true_surface(), model::ContactParams{}, on_surface(arm, paper_true_surface(), 0.2), true);
  const Eigen::Vector2d q0 = plant.state().q_rad;
  // τ = g(q) − J_mᵀd·λ₀ balances gravity and λ₀ exactly: the surface must push back with λ₀.
  constexpr double kLambda0N = 12.0;
  const Eigen::Vector2d tau = pressing_torque(plant, kLambda0N);
  run(plant, tau, 0.1);
  EXPECT_NEAR(plant.lambda_n(), kLambda0N, 1e-9 * kLambda0N);
  EXPECT_LT((plant.state().q_rad - q0).norm(), 1e-9);
  const Eigen::Vector2d f = plant.contact_force_world_n();
  EXPECT_NEAR(f.norm(), kLambda0N, 1e-9);
  EXPECT_LT(f(1), 0.0);  // the surface above the tool pushes it down, towards the base
  EXPECT_TRUE(plant.in_contact());
}

TEST(Plant, CompliantContactSettlesAtTheSpringDeflection) {
  const model::ArmParams arm = paper_true_arm();
  model::ContactParams contact;
  contact.model = model::ContactModel::kCompliant;
  contact.stiffness_n_m = 1e5;
  contact.damping_n_s_m = 800.0;
  Plant plant(arm, paper_true_surface(), contact, on_surface(arm, paper_true_surface(), 0.2), true);
  // Pressing with a constant torque is tangentially unstable on a compliant surface (the pose
  // drifts), so the press is re-aimed along the current normal at every step.
  constexpr double kLambda0N = 12.0;
  for (int i = 0; i < 3000; ++i) plant.integrate(pressing_torque(plant, kLambda0N), kSubstepS);
  EXPECT_TRUE(plant.in_contact());
  EXPECT_NEAR(plant.lambda_n(), kLambda0N, 1e-3);
  const double grad_norm = plant.surface().gradient(plant.tool_position_m()).norm();
  EXPECT_NEAR(-plant.psi() / grad_norm, kLambda0N / contact.stiffness_n_m, 2e-6);  // 0.12 mm
}

TEST(Plant, PullingAwaySeparatesAndPushingBackReestablishesContact) {
  model::ArmParams arm = paper_true_arm();
  arm.gravity_m_s2 = 0.0;
  const model::SurfaceParams surface = paper_true_surface();
  Plant plant(arm, surface, model::ContactParams{}, on_surface(arm, surface, 0.2), true);

  // Pull: a tool force along +d, away from the surface, which it cannot pull back.
  run(plant, pressing_torque(plant, -5.0), 0.05);
  EXPECT_FALSE(plant.in_contact());
  EXPECT_EQ(plant.lambda_n(), 0.0);
  EXPECT_EQ(plant.separations(), 1u);
  EXPECT_GT(plant.psi(), 1e-4);  // left the surface by more than 0.1 mm

  // Push back towards the surface until it hits, then keep pressing.
  for (int i = 0; i < 3000 && plant.impacts() == 0; ++i) plant.integrate(pressing_torque(plant, 5.0), kSubstepS);
  ASSERT_EQ(plant.impacts(), 1u);
  EXPECT_TRUE(plant.in_contact());
  EXPECT_LT(std::abs(plant.psi()), 1e-9);
  run(plant, pressing_torque(plant, 5.0), 0.01);
  EXPECT_TRUE(plant.in_contact());
  EXPECT_GT(plant.lambda_n(), 0.0);
  EXPECT_LT(std::abs(plant.psi()), 1e-9);
}

TEST(Plant, PlasticImpactRemovesTheNormalVelocity) {
  model::ArmParams arm = paper_true_arm();
  arm.gravity_m_s2 = 0.0;
  const model::SurfaceParams surface = paper_true_surface();
  // Start 2 mm below the surface (inside, on the base side) moving up at 0.1 m/s.
  const model::Surface surf(surface);
  const Eigen::Vector2d start_m = surf.point_at(0.2) - Eigen::Vector2d(0.0, 0.002);
  const model::ArmDynamics model(arm);
  PlantState start{*model.inverse_kinematics(start_m), Eigen::Vector2d::Zero()};
  start.dq_rad_s = model.jacobian(start.q_rad).inverse() * Eigen::Vector2d(0.0, 0.1);
  Plant plant(arm, surface, model::ContactParams{}, start, false);
  const double energy0 = plant.total_energy_j();
  for (int i = 0; i < 300 && plant.impacts() == 0; ++i) {  // hits after about 20 ms
    plant.integrate(Eigen::Vector2d::Zero(), kSubstepS);
  }
  ASSERT_EQ(plant.impacts(), 1u);
  EXPECT_LT(std::abs(plant.psi()), 1e-9);
  const Eigen::Vector2d tool_velocity = model.jacobian(plant.state().q_rad) * plant.state().dq_rad_s;
  const Eigen::Vector2d normal = surf.normal(plant.tool_position_m());
  EXPECT_LT(std::abs(tool_velocity.dot(normal)), 1e-6);
  EXPECT_LT(plant.total_energy_j(), energy0);  // a plastic impact dissipates
}

}  // namespace
}  // namespace vforce::sim
