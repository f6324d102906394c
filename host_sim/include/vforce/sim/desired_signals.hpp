// x_d(t) and λ_d(t) as the adaptive task forms them (setup::ScenarioTask and
// app::VisionForceTask): the image path in the controller's scalar, the speed profile from the
// start pixel at the task's rate, the force profile. For a run whose controller runs elsewhere
// (over CAN, in the master), so that its ticks are scored against the same x_d and λ_d.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <tuple>
#include <type_traits>
#include <vector>

#include "vforce/control/force_profile.hpp"
#include "vforce/control/image_trajectory.hpp"
#include "vforce/setup/controller_setup.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/setup/scenario_task.hpp"

namespace vforce::sim {

class DesiredSignals {
 public:
  void init(const setup::Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px) {
    scalar_ = scenario.controller.scalar;
    app::with_controller_scalar(scalar_, [&](auto scalar) { signals(scalar).init(scenario, path_px); });
  }
  // At t_ns since the first tick (NaN where the task would have none).
  void sample(std::int64_t t_ns, Eigen::Vector2d& xd_px, double& lambda_d_n) const {
    app::with_controller_scalar(scalar_, [&](auto scalar) { signals(scalar).sample(t_ns, xd_px, lambda_d_n); });
  }

 private:
  template <typename Scalar>
  struct Signals {
    control::ImagePathTrajectory<Scalar, setup::kImagePathCapacity> path;
    control::ForceProfile<Scalar> force;
    bool loaded = false;

    void init(const setup::Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px) {
      std::vector<Eigen::Matrix<Scalar, 2, 1>> points;
      points.reserve(path_px.size());
      for (const Eigen::Vector2d& p : path_px) points.emplace_back(Scalar(p(0)), Scalar(p(1)));
      loaded = path.load(points.data(), points.size()) == control::TrajectoryStatus::kOk;
      path.set_speed_profile(setup::speed_profile_from<Scalar>(scenario));
      force = control::ForceProfile<Scalar>(Scalar(scenario.task.lambda_d_offset_n),
                                            Scalar(scenario.task.lambda_d_amplitude_n),
                                            Scalar(scenario.task.lambda_d_omega_rad_s));
    }
    void sample(std::int64_t t_ns, Eigen::Vector2d& xd_px, double& lambda_d_n) const {
      const Scalar t_s = Scalar(static_cast<double>(t_ns) * 1e-9);
      typename control::ImagePathTrajectory<Scalar, setup::kImagePathCapacity>::Sample desired;
      const control::TrajectoryStatus status = path.sample(t_s, desired);  // beyond the path: the end
      xd_px = loaded && status != control::TrajectoryStatus::kNonFinite
                  ? Eigen::Vector2d(desired.x_d_px.template cast<double>())
                  : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
      typename control::ForceProfile<Scalar>::Sample force_desired;
      lambda_d_n = force.sample(t_s, force_desired) == control::ForceProfileStatus::kOk
                       ? static_cast<double>(force_desired.lambda_d_n)
                       : std::numeric_limits<double>::quiet_NaN();
    }
  };

  template <typename Scalar>
  Signals<Scalar>& signals(std::type_identity<Scalar>) {
    return std::get<Signals<Scalar>>(signals_);
  }
  template <typename Scalar>
  const Signals<Scalar>& signals(std::type_identity<Scalar>) const {
    return std::get<Signals<Scalar>>(signals_);
  }

  setup::ControllerScalar scalar_ = setup::ControllerScalar::kDouble;
  // One per scalar app::with_controller_scalar can pick; the run's scalar_ is the one in use.
  std::tuple<Signals<double>, Signals<float>, Signals<app::FixedControllerScalar>> signals_;
};

}  // namespace vforce::sim
