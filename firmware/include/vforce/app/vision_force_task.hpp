// The paper's task on the planar rig, as the control loop runs it every tick: read the HAL's
// devices, form the desired image feature and force, run the controller, command the torque.
// The same task runs in the host simulator (in-process devices) and in vforce-fw (CANopen).
// Anything that keeps the controller from producing a torque commands zero torque and says why;
// what happens next (carry on, quick stop) is the caller's policy.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "vforce/control/adaptive_controller.hpp"
#include "vforce/control/force_profile.hpp"
#include "vforce/control/image_trajectory.hpp"
#include "vforce/control/planar_nominal_normal.hpp"
#include "vforce/hal/feature_camera.hpp"
#include "vforce/hal/force_sensor.hpp"
#include "vforce/hal/joint_drives.hpp"
#include "vforce/hal/seconds_ns.hpp"
#include "vforce/app/sample_limits.hpp"
#include "vforce/control/scalar_math.hpp"

namespace vforce::app {

enum class TickStatus : std::uint8_t {
  kOk = 0,
  kNotInitialised,
  kJointsUnavailable,  // drives.read() failed (see Report::device)
  kForceUnavailable,   // force_sensor.read() failed
  kForceSaturated,     // the force reading is clipped: λ is unknown
  kCameraUnavailable,  // camera.read() failed (no frame yet, or a fault)
  kControllerFault,    // the step refused (see Report::step)
  kCommandRefused,     // drives.command_torque() refused (see Report::device)
  kPathEnded,          // x_d(t) left the image path: the task is over (see Report::trajectory)
  // A finite sample the rig cannot produce (sample_limits.hpp): a sensor, bus or wiring fault.
  kForceImplausible,     // a force beyond the sensor's range, not flagged saturated
  kFeatureOutsideImage,  // a visible feature outside the image
  kFeatureFromFuture,    // an image exposed after the tick it is used at
  kJointsImplausible,    // |q̇|, or |Δq| since the previous sample, beyond the drives' speed
};

[[nodiscard]] constexpr const char* to_string(TickStatus status) {
  switch (status) {
    case TickStatus::kOk: return "ok";
    case TickStatus::kNotInitialised: return "not initialised";
    case TickStatus::kJointsUnavailable: return "joints unavailable";
    case TickStatus::kForceUnavailable: return "force sensor unavailable";
    case TickStatus::kForceSaturated: return "force sensor saturated";
    case TickStatus::kCameraUnavailable: return "camera unavailable";
    case TickStatus::kControllerFault: return "controller fault";
    case TickStatus::kCommandRefused: return "torque command refused";
    case TickStatus::kPathEnded:
      return "desired feature beyond the image path";
    case TickStatus::kForceImplausible: return "force beyond the sensor's range";
    case TickStatus::kFeatureOutsideImage: return "feature outside the image";
    case TickStatus::kFeatureFromFuture: return "feature exposed in the future";
    case TickStatus::kJointsImplausible: return "joint motion beyond the drives' speed";
  }
  return "unknown";
}

enum class SetupStatus : std::uint8_t {
  kOk = 0,
  kInvalidConfig,    // the controller's configuration (controller().config_check() names it)
  kBadWeights,       // initial weights missing, non-finite or out of their bounds
  kBadPath,          // the image path did not load (too few/many points, non-finite, not monotonic)
  kBadForceProfile,  // λ_d(t) invalid (non-finite, negative, or pulling)
  kBadPeriod,        // the nominal control period is not finite and > 0
  kBadSampleLimits,  // a plausibility limit is not finite and > 0 (check(SampleLimits) names it)
  kBadSupervision,   // ConfiguredTask only: a supervisor limit (check(SupervisorConfig) names it)
  kOutsideFixedPoint,  // ConfiguredTask only: a value or initial weight beyond the fixed-point format
};

template <typename Scalar, int Neurons, std::size_t PathCapacity,
          typename Signs = control::CorrectedSigns>
class VisionForceTask {
 public:
  static constexpr int kJoints = 2;
  static constexpr int kFeatures = 2;
  using Controller = control::AdaptiveController<Scalar, kJoints, kFeatures, Neurons, Signs>;
  using Trajectory = control::ImagePathTrajectory<Scalar, PathCapacity>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  struct Setup {
    typename Controller::Config config;
    const typename Controller::Weights* initial_weights = nullptr;
    const Vec2* path_px = nullptr;  // the desired image path, in path order
    std::size_t path_points = 0;
    control::PathSpeedProfile<Scalar> speed_profile;  // u_d(t) along the path
    control::ForceProfile<Scalar> force_profile;
    control::PlanarNominalNormal<Scalar> normal_estimate;  // d̂(q)
    Scalar period_s = Scalar(0);  // dt of the first tick (later ticks measure it)
    SampleLimits limits;          // what a sample may be (in the HAL's units: double)
  };

  struct Report {
    TickStatus status = TickStatus::kNotInitialised;
    hal::DeviceStatus device = hal::DeviceStatus::kOk;
    control::StepStatus step = control::StepStatus::kOk;
    control::TrajectoryStatus trajectory = control::TrajectoryStatus::kOk;
    typename Controller::Output output;  // τ commanded (zero unless status is kOk)
    Scalar lambda_n = Scalar(0);         // measured ‖f‖
    Vec2 x_px = Vec2::Zero();            // the measured feature (when it reached the controller)
    Vec2 xd_px = Vec2::Zero();
    Scalar lambda_d_n = Scalar(0);
  };

  // Errors: see SetupStatus. On error the task refuses to tick (kNotInitialised).
  [[nodiscard]] SetupStatus init(const Setup& setup) {
    initialised_ = false;
    if (!(control::is_finite(setup.period_s) && setup.period_s > Scalar(0))) return SetupStatus::kBadPeriod;
    if (setup.initial_weights == nullptr) return SetupStatus::kBadWeights;
    switch (controller_.init(setup.config, *setup.initial_weights)) {
      case control::InitStatus::kOk: break;
      case control::InitStatus::kInvalidConfig: return SetupStatus::kInvalidConfig;
      default: return SetupStatus::kBadWeights;
    }
    if (trajectory_.load(setup.path_px, setup.path_points) != control::TrajectoryStatus::kOk) {
      return SetupStatus::kBadPath;
    }
    trajectory_.set_speed_profile(setup.speed_profile);
    if (setup.force_profile.validate() != control::ForceProfileStatus::kOk) {
      return SetupStatus::kBadForceProfile;
    }
    force_profile_ = setup.force_profile;
    normal_estimate_ = setup.normal_estimate;
    if (check(setup.limits) != nullptr) return SetupStatus::kBadSampleLimits;
    limits_ = setup.limits;
    period_s_ = setup.period_s;
    period_double_s_ = static_cast<double>(setup.period_s);
    has_started_ = false;
    has_joints_ = false;
    initialised_ = true;
    return SetupStatus::kOk;
  }

  // One tick at t_ns (the time of this tick's SYNC or simulated instant). A probe, if given, sees
  // the controller's step by name (control/step_signals.hpp).
  Report tick(hal::JointDrives<kJoints>& drives, hal::ForceSensor& force_sensor,
              hal::FeatureCamera& camera, std::int64_t t_ns) {
    control::NoProbe probe;
    return tick(drives, force_sensor, camera, t_ns, probe);
  }
  template <typename Probe>
  Report tick(hal::JointDrives<kJoints>& drives, hal::ForceSensor& force_sensor,
              hal::FeatureCamera& camera, std::int64_t t_ns, Probe& probe) {
    Report report;
    if (!initialised_) return stop(drives, report, TickStatus::kNotInitialised);
    if (!has_started_) {
      start_ns_ = t_ns;
      previous_ns_ = t_ns;
      has_started_ = true;
    }
    const Scalar dt_s = t_ns > previous_ns_ ? control::seconds_of_ns<Scalar>(t_ns - previous_ns_) : period_s_;
    previous_ns_ = t_ns;
    const Scalar t_s = control::seconds_of_ns<Scalar>(t_ns - start_ns_);

    hal::JointSample<kJoints> joints;
    report.device = drives.read(joints);
    if (report.device != hal::DeviceStatus::kOk) return stop(drives, report, TickStatus::kJointsUnavailable);
    hal::ForceSample force;
    report.device = force_sensor.read(force);
    if (report.device != hal::DeviceStatus::kOk) return stop(drives, report, TickStatus::kForceUnavailable);
    if (force.saturated) return stop(drives, report, TickStatus::kForceSaturated);
    hal::FeatureSample feature;
    report.device = camera.read(feature);
    if (report.device != hal::DeviceStatus::kOk) return stop(drives, report, TickStatus::kCameraUnavailable);
    if (const TickStatus judged = judge(joints, force, feature, t_ns); judged != TickStatus::kOk) {
      return stop(drives, report, judged);
    }

    typename Trajectory::Sample desired;
    report.trajectory = trajectory_.sample(t_s, desired);
    // Never a silent hold at the path's end: there is no desired feature to track any more.
    if (report.trajectory != control::TrajectoryStatus::kOk)
      return stop(drives, report, TickStatus::kPathEnded);
    typename control::ForceProfile<Scalar>::Sample force_desired;
    (void)force_profile_.sample(t_s, force_desired);  // validated at init; t is finite

    // The controller's input lives in the task, not on the stack: 30 scalars the step's callers
    // need not hold (on the M7 in double, 240 bytes of the 2 KiB stack budget).
    typename Controller::Input& in = input_;
    in.t_ns = t_ns;
    in.dt_s = dt_s;
    in.q_rad = Vec2(Scalar(joints.q_rad[0]), Scalar(joints.q_rad[1]));
    in.dq_rad_s = Vec2(Scalar(joints.dq_rad_s[0]), Scalar(joints.dq_rad_s[1]));
    in.x_px = Vec2(Scalar(feature.x_px[0]), Scalar(feature.x_px[1]));
    in.feature_exposure_ns = feature.exposure_ns;
    in.feature_valid = feature.visible;
    // Frictionless contact: the force is along the normal, so λ = ‖f‖ in any frame.
    in.lambda_n = control::planar_magnitude<Scalar>(force.force_n[0], force.force_n[1]);
    in.normal_estimate = normal_estimate_(in.q_rad);
    in.xd_px = desired.x_d_px;
    in.dxd_px_s = desired.dx_d_px_s;
    in.lambda_d_n = force_desired.lambda_d_n;
    report.lambda_n = in.lambda_n;
    report.x_px = in.x_px;
    report.xd_px = in.xd_px;
    report.lambda_d_n = in.lambda_d_n;

    report.output = controller_.step(in, probe);
    report.step = report.output.status;
    if (report.step != control::StepStatus::kOk) return stop(drives, report, TickStatus::kControllerFault);
    const std::array<double, kJoints> tau_nm{static_cast<double>(report.output.tau_nm(0)),
                                             static_cast<double>(report.output.tau_nm(1))};
    report.device = drives.command_torque(tau_nm);
    if (report.device != hal::DeviceStatus::kOk) {
      report.output.tau_nm.setZero();
      report.status = TickStatus::kCommandRefused;
      return report;
    }
    report.status = TickStatus::kOk;
    return report;
  }

  [[nodiscard]] const Controller& controller() const { return controller_; }

 private:
  // The samples against the rig's limits (sample_limits.hpp): kOk, or which is implausible. The
  // joints are judged against the last sample that passed, so that after an implausible one the
  // next must be plausible from where the joints were. Out of line: its locals would join the
  // tick's frame, which lies below the controller's step (the M7's step stack budget is 2 KiB).
  [[gnu::noinline]] TickStatus judge(const hal::JointSample<kJoints>& joints, const hal::ForceSample& force,
                                     const hal::FeatureSample& feature, std::int64_t t_ns) {
    if (!joints_plausible(joints, has_joints_ ? &last_joints_ : nullptr, limits_, period_double_s_)) {
      return TickStatus::kJointsImplausible;
    }
    last_joints_ = joints;
    has_joints_ = true;
    if (!force_plausible(force, limits_)) return TickStatus::kForceImplausible;
    if (!feature_in_image(feature, limits_)) return TickStatus::kFeatureOutsideImage;
    if (!feature_not_from_future(feature, t_ns)) return TickStatus::kFeatureFromFuture;
    return TickStatus::kOk;
  }

  // Zero torque, and the reason. (A refused zero command changes nothing: there is no torque.)
  Report& stop(hal::JointDrives<kJoints>& drives, Report& report, TickStatus status) {
    report.output.tau_nm.setZero();
    report.status = status;
    (void)drives.command_torque({0.0, 0.0});
    return report;
  }

  Controller controller_{};
  typename Controller::Input input_{};  // this tick's, see tick()
  Trajectory trajectory_{};
  control::ForceProfile<Scalar> force_profile_{};
  control::PlanarNominalNormal<Scalar> normal_estimate_{};
  Scalar period_s_ = Scalar(0);
  double period_double_s_ = 0.0;  // the same, in the HAL's units, for judge()
  SampleLimits limits_{};
  hal::JointSample<kJoints> last_joints_{};  // the last plausible joint sample
  bool has_joints_ = false;
  std::int64_t start_ns_ = 0;
  std::int64_t previous_ns_ = 0;
  bool has_started_ = false;
  bool initialised_ = false;
};

}  // namespace vforce::app
