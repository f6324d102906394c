// The arm's closed-form model against Orocos KDL (an independent recursive Newton–Euler
// implementation) and against its own structural properties.
#include <gtest/gtest.h>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/jntarray.hpp>
#include <random>

#include "support/paper_rig.hpp"
#include "vforce/model/arm_dynamics.hpp"

namespace vforce::model {
namespace {

using sim::testing::paper_true_arm;  // the paper's rig, shared with the plant's tests

// The same arm as a KDL chain: joints about z, links along their x axis, gravity along −y.
// KDL takes a segment's inertia in its tip frame, so the centre of mass sits at −l/2.
KDL::Chain kdl_chain(const ArmParams& arm) {
  KDL::Chain chain;
  const auto add_link = [&](double length_m, double mass_kg) {
    const double izz = mass_kg * length_m * length_m / 12.0;
    chain.addSegment(KDL::Segment(
        KDL::Joint(KDL::Joint::RotZ), KDL::Frame(KDL::Vector(length_m, 0.0, 0.0)),
        KDL::RigidBodyInertia(mass_kg, KDL::Vector(-0.5 * length_m, 0.0, 0.0),
                              KDL::RotationalInertia(0.0, izz, izz, 0.0, 0.0, 0.0))));
  };
  add_link(arm.link1_length_m, arm.link1_mass_kg);
  add_link(arm.link2_length_m, arm.link2_mass_kg);
  return chain;
}

KDL::JntArray to_kdl(const Eigen::Vector2d& v) {
  KDL::JntArray a(2);
  a(0) = v(0);
  a(1) = v(1);
  return a;
}

struct RandomState {
  Eigen::Vector2d q_rad;
  Eigen::Vector2d dq_rad_s;
};

std::vector<RandomState> random_states(std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-3.14159, 3.14159);
  std::uniform_real_distribution<double> speed(-5.0, 5.0);
  std::vector<RandomState> states;
  for (std::size_t i = 0; i < count; ++i) {
    states.push_back({{angle(rng), angle(rng)}, {speed(rng), speed(rng)}});
  }
  return states;
}

TEST(ArmDynamics, MatchesKdlAtRandomStates) {
  const ArmParams arm = paper_true_arm();
  const ArmDynamics model(arm);
  const KDL::Chain chain = kdl_chain(arm);
  KDL::ChainDynParam kdl(chain, KDL::Vector(0.0, -arm.gravity_m_s2, 0.0));
  KDL::ChainFkSolverPos_recursive kdl_fk(chain);

  for (const RandomState& s : random_states(200, 7)) {
    KDL::JntSpaceInertiaMatrix kdl_mass(2);
    KDL::JntArray kdl_coriolis(2);
    KDL::JntArray kdl_gravity(2);
    ASSERT_GE(kdl.JntToMass(to_kdl(s.q_rad), kdl_mass), 0);
    ASSERT_GE(kdl.JntToCoriolis(to_kdl(s.q_rad), to_kdl(s.dq_rad_s), kdl_coriolis), 0);
    ASSERT_GE(kdl.JntToGravity(to_kdl(s.q_rad), kdl_gravity), 0);
    KDL::Frame tip;
    ASSERT_GE(kdl_fk.JntToCart(to_kdl(s.q_rad), tip), 0);

    const Eigen::Matrix2d mass = model.mass_matrix(s.q_rad);
    const Eigen::Vector2d c_dq = model.coriolis(s.q_rad, s.dq_rad_s) * s.dq_rad_s;
    const Eigen::Vector2d gravity = model.gravity_torque_nm(s.q_rad);
    const Eigen::Vector2d tool = model.tool_position_m(s.q_rad);
    for (unsigned i = 0; i < 2; ++i) {
      for (unsigned j = 0; j < 2; ++j) EXPECT_NEAR(mass(i, j), kdl_mass(i, j), 1e-9);
      EXPECT_NEAR(c_dq(i), kdl_coriolis(i), 1e-9);
      EXPECT_NEAR(gravity(i), kdl_gravity(i), 1e-9);
      EXPECT_NEAR(tool(i), tip.p(static_cast<int>(i)), 1e-12);
    }
  }
}

TEST(ArmDynamics, MassMatrixDotMinusTwoCoriolisIsSkewSymmetric) {
  const ArmDynamics model(paper_true_arm());
  for (const RandomState& s : random_states(200, 11)) {
    const Eigen::Matrix2d n =
        model.mass_matrix_dot(s.q_rad, s.dq_rad_s) - 2.0 * model.coriolis(s.q_rad, s.dq_rad_s);
    EXPECT_LT((n + n.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    // And skew-symmetry is not trivial: N itself is not zero away from q̇ = 0.
    EXPECT_GT(n.cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(ArmDynamics, DerivativesMatchCentralDifferences) {
  const ArmDynamics model(paper_true_arm());
  constexpr double kH = 1e-6;
  for (const RandomState& s : random_states(50, 13)) {
    // Ṁ along q̇, and J̇q̇ as the second derivative of h along the motion.
    const Eigen::Vector2d step = kH * s.dq_rad_s;
    const Eigen::Matrix2d mass_dot_fd =
        (model.mass_matrix(s.q_rad + step) - model.mass_matrix(s.q_rad - step)) / (2.0 * kH);
    EXPECT_LT((mass_dot_fd - model.mass_matrix_dot(s.q_rad, s.dq_rad_s)).cwiseAbs().maxCoeff(), 1e-6);

    Eigen::Matrix2d jacobian_fd;
    for (Eigen::Index j = 0; j < 2; ++j) {
      Eigen::Vector2d dq = Eigen::Vector2d::Zero();
      dq(j) = kH;
      jacobian_fd.col(j) =
          (model.tool_position_m(s.q_rad + dq) - model.tool_position_m(s.q_rad - dq)) / (2.0 * kH);
    }
    EXPECT_LT((jacobian_fd - model.jacobian(s.q_rad)).cwiseAbs().maxCoeff(), 1e-8);

    const Eigen::Vector2d jdot_qdot_fd =
        (model.jacobian(s.q_rad + step) - model.jacobian(s.q_rad - step)) / (2.0 * kH) * s.dq_rad_s;
    EXPECT_LT((jdot_qdot_fd - model.jacobian_dot_qdot(s.q_rad, s.dq_rad_s)).cwiseAbs().maxCoeff(), 1e-6);

    // g(q) is the gradient of the potential energy.
    Eigen::Vector2d gravity_fd;
    for (Eigen::Index j = 0; j < 2; ++j) {
      Eigen::Vector2d dq = Eigen::Vector2d::Zero();
      dq(j) = kH;
      gravity_fd(j) =
          (model.potential_energy_j(s.q_rad + dq) - model.potential_energy_j(s.q_rad - dq)) / (2.0 * kH);
    }
    EXPECT_LT((gravity_fd - model.gravity_torque_nm(s.q_rad)).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(ArmDynamics, InverseKinematicsRoundTripsOnTheElbowBranch) {
  const ArmDynamics model(paper_true_arm());
  for (const RandomState& s : random_states(100, 17)) {
    const Eigen::Vector2d q{s.q_rad(0), 0.05 + std::abs(s.q_rad(1)) * 0.95};  // q2 ∈ (0, π)
    const auto solved = model.inverse_kinematics(model.tool_position_m(q));
    ASSERT_TRUE(solved.has_value());
    EXPECT_LT((model.tool_position_m(*solved) - model.tool_position_m(q)).norm(), 1e-12);
    EXPECT_GT((*solved)(1), 0.0);
  }
  EXPECT_FALSE(model.inverse_kinematics({1.0, 0.0}).has_value());  // beyond l1 + l2 = 0.955 m
  EXPECT_FALSE(model.inverse_kinematics({0.1, 0.0}).has_value());  // inside |l1 − l2| = 0.145 m
}

TEST(ArmDynamics, FrictionOpposesMotionAndTorqueLimitClips) {
  ArmParams arm = paper_true_arm();
  arm.viscous_friction_nm_s_rad = {0.5, 0.2};
  arm.coulomb_friction_nm = {1.0, 0.0};
  arm.torque_limit_nm = {10.0, 0.0};
  const ArmDynamics model(arm);
  const Eigen::Vector2d friction = model.friction_torque_nm({2.0, -1.0});
  EXPECT_NEAR(friction(0), -0.5 * 2.0 - 1.0 * std::tanh(2.0 / 1e-3), 1e-12);
  EXPECT_NEAR(friction(1), 0.2, 1e-12);
  const Eigen::Vector2d limited = model.limit_torque_nm({-25.0, 300.0});
  EXPECT_EQ(limited(0), -10.0);
  EXPECT_EQ(limited(1), 300.0);  // 0 = no limit on joint 2
}

}  // namespace
}  // namespace vforce::model
