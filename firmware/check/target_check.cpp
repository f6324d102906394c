// The compile check of firmware/ and hal/ for every target (built on the host and the cross
// targets alike, and on the bare-metal Cortex-M7 and Cortex-M3 of presets m7 and m3 beside the
// boards' images): every header of the core, the controller and the control task instantiated
// for float and double, and the rig's CANopen master in its cycle. Nothing here runs; the warnings policy (-Werror,
// -Wdouble-promotion, ...) applies to all of it. Linked by no one: a static library.
#include <cstddef>
#include <cstdint>

#include "vforce/app/configured_task.hpp"
#include "vforce/app/paper_task.hpp"
#include "vforce/app/rig_cycle.hpp"
#include "vforce/app/supervisor.hpp"
#include "vforce/app/task_config.hpp"
#include "vforce/app/task_config_file.hpp"
#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/adaptive_config.hpp"
#include "vforce/control/adaptive_config_fields.hpp"
#include "vforce/control/blob_codec.hpp"
#include "vforce/control/adaptive_controller.hpp"
#include "vforce/control/dynamics_regressor.hpp"
#include "vforce/control/force_direction_rotation.hpp"
#include "vforce/control/force_profile.hpp"
#include "vforce/control/image_trajectory.hpp"
#include "vforce/control/joint_hold_pd.hpp"
#include "vforce/control/law_signs.hpp"
#include "vforce/control/network_weights.hpp"
#include "vforce/control/planar_nominal_normal.hpp"
#include "vforce/control/rbf_layer.hpp"
#include "vforce/control/step_status.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/fixed/q.hpp"
#include "vforce/fixed/q_functions.hpp"
#include "vforce/hal/can/bus_budget.hpp"
#include "vforce/hal/can/can_frame.hpp"
#include "vforce/hal/can/can_transport.hpp"
#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/hal/canopen/byte_order.hpp"
#include "vforce/hal/canopen/cia402.hpp"
#include "vforce/hal/canopen/cob_id.hpp"
#include "vforce/hal/canopen/drive_units.hpp"
#include "vforce/hal/canopen/emcy.hpp"
#include "vforce/hal/canopen/heartbeat_monitor.hpp"
#include "vforce/hal/canopen/master_config.hpp"
#include "vforce/hal/canopen/nmt.hpp"
#include "vforce/hal/canopen/rig_devices.hpp"
#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/hal/canopen/rig_master.hpp"
#include "vforce/hal/canopen/sdo.hpp"
#include "vforce/hal/canopen/sdo_client.hpp"
#include "vforce/hal/device_status.hpp"
#include "vforce/hal/feature_camera.hpp"
#include "vforce/hal/force_sensor.hpp"
#include "vforce/hal/joint_drives.hpp"
#include "vforce/hal/seconds_ns.hpp"
// Not vforce/hal/can/socketcan_transport.hpp: Linux only (vforce_hal_linux compiles it).

namespace vforce::check {

inline constexpr int kNeurons = 40;                 // the paper's network
inline constexpr std::size_t kPathCapacity = 1024;  // as the host simulator's task

template <typename Scalar>
using Controller = control::AdaptiveController<Scalar, 2, 2, kNeurons>;
template <typename Scalar>
using Task = app::VisionForceTask<Scalar, kNeurons, kPathCapacity>;

}  // namespace vforce::check

// Every member of these, for both scalar types.
template class vforce::control::AdaptiveController<float, 2, 2, vforce::check::kNeurons>;
template class vforce::control::AdaptiveController<double, 2, 2, vforce::check::kNeurons>;
template class vforce::control::ImagePathTrajectory<float, vforce::check::kPathCapacity>;
template class vforce::control::ImagePathTrajectory<double, vforce::check::kPathCapacity>;
template class vforce::control::ForceProfile<float>;
template class vforce::control::ForceProfile<double>;
template class vforce::control::PlanarNominalNormal<float>;
template class vforce::control::PlanarNominalNormal<double>;
template class vforce::control::JointHoldPd<float, 2>;
template class vforce::control::JointHoldPd<double, 2>;
template class vforce::app::VisionForceTask<float, vforce::check::kNeurons,
                                            vforce::check::kPathCapacity>;
template class vforce::app::VisionForceTask<double, vforce::check::kNeurons,
                                            vforce::check::kPathCapacity>;
template class vforce::app::RigCycle<vforce::check::Task<float>>;
template class vforce::app::RigCycle<vforce::check::Task<double>>;
// The set-up from a task file and a weight blob, as vforce-fw does it.
template class vforce::app::ConfiguredTask<float>;
template class vforce::app::ConfiguredTask<double>;

namespace vforce::check {
// The task file's decoder and encoder (instantiated here: code is generated).
app::TaskFileCheck decode_task(const std::uint8_t* data, std::size_t size, app::TaskConfig& out) {
  return app::decode_task_file(data, size, out);
}
std::size_t encode_task(const app::TaskConfig& config, std::uint8_t* out, std::size_t capacity) {
  return app::encode_task_file(config, out, capacity);
}
}  // namespace vforce::check

namespace vforce::check {

// The controller's init and step as a board calls them (instantiated here: code is generated).
template <typename Scalar>
control::StepStatus controller_init_step(Controller<Scalar>& controller,
                                         const typename Controller<Scalar>::Config& config,
                                         const typename Controller<Scalar>::Weights& weights,
                                         const typename Controller<Scalar>::Input& input) {
  if (controller.init(config, weights) != control::InitStatus::kOk) {
    return control::StepStatus::kNotInitialised;
  }
  return controller.step(input).status;
}
template control::StepStatus controller_init_step<float>(Controller<float>&,
                                                         const Controller<float>::Config&,
                                                         const Controller<float>::Weights&,
                                                         const Controller<float>::Input&);
template control::StepStatus controller_init_step<double>(Controller<double>&,
                                                          const Controller<double>::Config&,
                                                          const Controller<double>::Weights&,
                                                          const Controller<double>::Input&);

// The weight blob's loader for both scalar types.
control::WeightBlobStatus load_weights(const std::uint8_t* data, std::size_t size,
                                       Controller<float>::Weights& out) {
  return control::load_weight_blob(data, size, out);
}
control::WeightBlobStatus load_weights(const std::uint8_t* data, std::size_t size,
                                       Controller<double>::Weights& out) {
  return control::load_weight_blob(data, size, out);
}

// The controller's fixed-point format: its arithmetic and functions (instantiated here: code is
// generated).
fixed::Q23_40 fixed_point_functions(fixed::Q23_40 x, fixed::Q23_40 y) {
  const fixed::SinCos<fixed::Q23_40> sc = fixed::sin_cos(x);
  const fixed::Q23_40 product = fixed::exp(-(x * x)) * sc.sin + sc.cos / y;
  return fixed::maximum(fixed::sqrt(fixed::abs(product)), fixed::negate_if(fixed::minimum(x, y), x < y));
}

// The rig's master on any transport, through start-up and one cycle, and the HAL devices on it.
bool rig_master_cycle(hal::CanTransport& bus, const hal::canopen::MasterConfig& config,
                      std::int64_t t_ns) {
  hal::canopen::RigMaster master(bus);
  if (!master.start(config, t_ns)) return false;
  master.poll(t_ns);
  if (!master.begin_cycle(t_ns)) return false;
  master.close_inputs(t_ns);
  hal::canopen::RigJointDrives drives(master);
  hal::JointSample<hal::canopen::RigMaster::kDrives> sample{};
  (void)drives.read(sample);
  (void)drives.command_torque({});
  master.finish_cycle(t_ns);
  master.stop({hal::canopen::MasterFault::kRequested, 0, {}, 0, t_ns}, t_ns);
  return master.phase() == hal::canopen::MasterPhase::kStopped;
}

}  // namespace vforce::check
