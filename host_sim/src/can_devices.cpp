#include "vforce/sim/can_devices.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

#include "vforce/control/force_profile.hpp"
#include "vforce/control/image_trajectory.hpp"
#include "vforce/model/camera_model.hpp"
#include "vforce/sim/closed_loop.hpp"
#include "vforce/sim/json_text.hpp"

namespace vforce::sim {

namespace co = hal::canopen;
namespace rig = hal::canopen::rig;

namespace {

// The scored span: score_duration_s, else the duration, else the scenario's.
double score_duration_s(const setup::Scenario& scenario, const CanDevicesOptions& options) {
  if (options.score_duration_s > 0.0) return options.score_duration_s;
  return options.duration_s > 0.0 ? options.duration_s : scenario.task.duration_s;
}

constexpr co::ObjectAddress kSyncOverflowObject{rig::kSyncCounterOverflowIndex, 0};

struct FaultName {
  DeviceFaultKind kind;
  const char* name;
  bool has_node;
};

constexpr std::array<FaultName, 7> kFaultNames{{
    {DeviceFaultKind::kHeartbeatStop, "hb-stop", true},
    {DeviceFaultKind::kSilent, "silent", true},
    {DeviceFaultKind::kDriveFault, "drive-fault", true},
    {DeviceFaultKind::kCameraStop, "camera-stop", false},
    {DeviceFaultKind::kCameraHide, "camera-hide", false},
    {DeviceFaultKind::kForceSaturate, "ft-saturate", false},
    {DeviceFaultKind::kForceZero, "ft-zero", false},
}};

const FaultName& fault_name(DeviceFaultKind kind) {
  for (const FaultName& f : kFaultNames) {
    if (f.kind == kind) return f;
  }
  return kFaultNames[0];
}

bool is_device_node(co::NodeId node) {
  for (const co::NodeId n : rig::kDeviceNodes) {
    if (n == node) return true;
  }
  return false;
}

bool is_drive_node(co::NodeId node) { return node == rig::kDriveNodes[0] || node == rig::kDriveNodes[1]; }

// What is wrong with a fault (parsed or built by hand), or "".
std::string fault_error(const DeviceFault& fault) {
  if (!std::isfinite(fault.at_s) || fault.at_s < 0.0) return "the time must be finite and >= 0 s";
  const FaultName& name = fault_name(fault.kind);
  if (!name.has_node) return fault.node == 0 ? "" : std::string(name.name) + " takes no node";
  if (fault.kind == DeviceFaultKind::kDriveFault) {
    return is_drive_node(fault.node) ? "" : "drive-fault needs a drive node (1 or 2)";
  }
  return is_device_node(fault.node) ? "" : std::string(name.name) + " needs a device node (1 … 4)";
}


std::string count_text(std::uint64_t value) { return std::to_string(value); }

// The remote drive's index (0, 1), if any.
std::optional<std::size_t> remote_index(const CanDevicesOptions& options) {
  if (options.remote_drive == nullptr) return std::nullopt;
  return options.remote_drive->node() == rig::kDriveNodes[0] ? 0u : 1u;
}

}  // namespace

// The transport of a remote drive's placeholder: it sends nowhere and receives nothing.
class SimCanDevices::NullTransport final : public hal::CanTransport {
 public:
  [[nodiscard]] hal::CanStatus send(const hal::CanFrame&) override { return hal::CanStatus::kNotOpen; }
  [[nodiscard]] hal::CanStatus receive(hal::CanFrame&) override { return hal::CanStatus::kWouldBlock; }
  [[nodiscard]] hal::CanStatus set_filters(const hal::CanFilter*, std::size_t) override { return hal::CanStatus::kOk; }
  [[nodiscard]] hal::CanBusState bus_state() const override { return hal::CanBusState::kErrorActive; }
  [[nodiscard]] std::uint64_t error_frames() const override { return 0; }
};

DeviceFaultParse parse_device_fault(std::string_view spec) {
  DeviceFaultParse parse;
  const std::string quoted = "'" + std::string(spec) + "'";
  const std::size_t at = spec.find('@');
  if (at == std::string_view::npos) {
    parse.error = quoted + ": no time (expected KIND[:NODE]@SECONDS, e.g. hb-stop:1@2.0)";
    return parse;
  }
  const std::string_view head = spec.substr(0, at);
  const std::string_view time = spec.substr(at + 1);
  const std::size_t colon = head.find(':');
  const std::string_view kind_text = head.substr(0, colon);
  const FaultName* name = nullptr;
  for (const FaultName& f : kFaultNames) {
    if (kind_text == f.name) name = &f;
  }
  if (name == nullptr) {
    parse.error = quoted + ": unknown fault '" + std::string(kind_text) +
                  "' (hb-stop:N, silent:N, drive-fault:N, camera-stop, camera-hide, ft-saturate, ft-zero)";
    return parse;
  }
  DeviceFault fault;
  fault.kind = name->kind;
  if (name->has_node) {
    if (colon == std::string_view::npos) {
      parse.error = quoted + ": " + name->name + " needs a node, e.g. " + name->name + ":1@2.0";
      return parse;
    }
    const std::string_view node_text = head.substr(colon + 1);
    unsigned node = 0;
    const auto [end, ec] = std::from_chars(node_text.data(), node_text.data() + node_text.size(), node);
    if (ec != std::errc() || end != node_text.data() + node_text.size() || node == 0 || node > co::kMaxNodeId) {
      parse.error = quoted + ": the node must be a whole number 1 … 127";
      return parse;
    }
    fault.node = static_cast<co::NodeId>(node);
  } else if (colon != std::string_view::npos) {
    parse.error = quoted + ": " + name->name + " takes no node";
    return parse;
  }
  double at_s = 0.0;
  const auto [end, ec] = std::from_chars(time.data(), time.data() + time.size(), at_s);
  if (time.empty() || ec != std::errc() || end != time.data() + time.size()) {
    parse.error = quoted + ": the time after '@' must be a number of seconds";
    return parse;
  }
  fault.at_s = at_s;
  const std::string error = fault_error(fault);
  if (!error.empty()) {
    parse.error = quoted + ": " + error;
    return parse;
  }
  parse.fault = fault;
  return parse;
}

std::string to_string(const DeviceFault& fault) {
  const FaultName& name = fault_name(fault.kind);
  std::string text = name.name;
  if (name.has_node) text += ":" + std::to_string(fault.node);
  return text + "@" + json_number(fault.at_s);
}

// x_d(t) and λ_d(t) as the adaptive task forms them (closed_loop.hpp's AdaptiveSimTask and
// app::VisionForceTask): the image path in the controller's scalar, the speed profile from the
// start pixel at the task's rate, the force profile; t from the first tick (here: the first SYNC).
struct SimCanDevices::Desired {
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

  bool use_float = false;
  Signals<double> in_double;
  Signals<float> in_float;

  void init(const setup::Scenario& scenario, const std::vector<Eigen::Vector2d>& path_px) {
    use_float = scenario.controller.scalar == setup::ControllerScalar::kFloat;
    if (use_float) {
      in_float.init(scenario, path_px);
    } else {
      in_double.init(scenario, path_px);
    }
  }
  void sample(std::int64_t t_ns, Eigen::Vector2d& xd_px, double& lambda_d_n) const {
    if (use_float) {
      in_float.sample(t_ns, xd_px, lambda_d_n);
    } else {
      in_double.sample(t_ns, xd_px, lambda_d_n);
    }
  }
};

std::unique_ptr<SimCanDevices> SimCanDevices::create(const setup::Scenario& scenario, const CanDevicesTransports& transports,
                                                     const CanDevicesOptions& options, std::string& error) {
  if (options.remote_drive != nullptr && !is_drive_node(options.remote_drive->node())) {
    error = "the remote drive must be a drive node (1 or 2)";
    return nullptr;
  }
  const std::optional<std::size_t> remote = remote_index(options);
  for (std::size_t i = 0; i < transports.size(); ++i) {
    if (transports[i] == nullptr && remote != i) {
      error = "every device needs a transport";
      return nullptr;
    }
  }
  if (!std::isfinite(options.duration_s) || options.duration_s < 0.0) {
    error = "the duration must be finite and >= 0 s";
    return nullptr;
  }
  for (const DeviceFault& fault : options.faults) {
    const std::string fault_problem = fault_error(fault);
    if (!fault_problem.empty()) {
      error = "fault " + to_string(fault) + ": " + fault_problem;
      return nullptr;
    }
  }
  std::unique_ptr<SimRig> rig = SimRig::create(scenario, error);
  if (!rig) return nullptr;
  const std::vector<Eigen::Vector2d> path_px =
      model::image_path_px(rig->camera_model(), scenario.truth.surface, scenario.task.image_path_r1_range_m,
                    scenario.task.image_path_spacing_m);
  error = write_image_path(path_px, options.image_path_csv_path);
  if (!error.empty()) return nullptr;
  std::unique_ptr<SimCanDevices> devices(new SimCanDevices(scenario, std::move(rig), transports, options));
  devices->summary_.image_path_points = path_px.size();
  devices->desired_->init(scenario, path_px);
  if (!options.timeseries_csv_path.empty() && !devices->csv_.open(options.timeseries_csv_path, timeseries_header())) {
    error = "cannot write " + options.timeseries_csv_path;
    return nullptr;
  }
  return devices;
}

SimCanDevices::SimCanDevices(const setup::Scenario& scenario, std::unique_ptr<SimRig> rig,
                             const CanDevicesTransports& transports,
                             const CanDevicesOptions& options)
    : scenario_name_(scenario.name),
      task_(scenario.task),
      options_(options),
      rig_(std::move(rig)),
      remote_(options.remote_drive),
      remote_index_(remote_index(options).value_or(0)),
      null_transport_(std::make_unique<NullTransport>()),
      drive1_(remote_ != nullptr && remote_index_ == 0 ? *null_transport_ : *transports[0],
              rig::kDriveNodes[0],
              canopen::rig_drive_units(static_cast<std::int32_t>(scenario.encoder.counts_per_rev))),
      drive2_(remote_ != nullptr && remote_index_ == 1 ? *null_transport_ : *transports[1],
              rig::kDriveNodes[1],
              canopen::rig_drive_units(static_cast<std::int32_t>(scenario.encoder.counts_per_rev))),
      force_sensor_(*transports[2], rig::kForceSensorNode),
      camera_(*transports[3], rig::kCameraNode),
      desired_(std::make_unique<Desired>()),
      // The scenario loader guarantees the period is a whole number of nanoseconds (as SimRig).
      period_ns_(static_cast<std::int64_t>(std::llround(scenario.task.control_period_s * 1e9))),
      duration_periods_(static_cast<std::uint64_t>(
          std::llround((options.duration_s > 0.0 ? options.duration_s : scenario.task.duration_s) /
                       scenario.task.control_period_s))),
      score_until_ns_(
          static_cast<std::int64_t>(std::llround(score_duration_s(scenario, options) * 1e9))),
      summariser_(summary_, score_duration_s(scenario, options), lap_period_s(scenario.task)) {
  summary_.scenario = scenario.name;
  for (const DeviceFault& fault : options.faults) faults_.push_back({fault, std::nullopt});
  if (remote_ != nullptr) drive(remote_index_).set_silent(true);  // the placeholder never runs
}

SimCanDevices::~SimCanDevices() = default;

std::array<canopen::CanopenDevice*, rig::kDeviceCount> SimCanDevices::local_devices() {
  std::array<canopen::CanopenDevice*, rig::kDeviceCount> d{&drive1_, &drive2_, &force_sensor_, &camera_};
  if (remote_ != nullptr) d[remote_index_] = nullptr;
  return d;
}

bool SimCanDevices::remote_live() const { return remote_ != nullptr && remote_->alive() && !remote_->report().silent; }

void SimCanDevices::check_remote() {
  if (remote_ != nullptr && !remote_->alive() && !remote_lost_ns_) remote_lost_ns_ = run_time_ns();
}

bool SimCanDevices::node_live(std::size_t i) const {
  return drive_is_remote(i) ? remote_live() : !devices()[i]->silent();
}

bool SimCanDevices::node_pending(std::size_t i) const {
  return drive_is_remote(i) ? remote_live() && remote_->report().sync_pending : devices()[i]->sync_pending();
}

std::optional<std::uint8_t> SimCanDevices::node_counter(std::size_t i) const {
  if (!drive_is_remote(i)) return devices()[i]->pending_sync_counter();
  const RemoteDriveReport& r = remote_->report();
  if (!r.sync_pending || r.sync_counter < 0) return std::nullopt;
  return static_cast<std::uint8_t>(r.sync_counter);
}

std::uint32_t SimCanDevices::node_sync_overflow(std::size_t i) const {
  return drive_is_remote(i) ? remote_->report().sync_overflow : devices()[i]->dictionary().get(kSyncOverflowObject);
}

DriveView SimCanDevices::drive_view(std::size_t i) const {
  DriveView v;
  if (drive_is_remote(i)) {
    const RemoteDriveReport& r = remote_->report();
    v.state = r.state;
    v.applied_torque_nm = remote_live() ? r.applied_torque_nm : 0.0;  // a dead drive's power stage is off
    v.master_lost = r.master_lost;
    v.first_quick_stop_ns = r.first_quick_stop_ns;
    v.first_fault_ns = r.first_fault_ns;
    return v;
  }
  const canopen::VirtualDrive& d = drive(i);
  v.state = d.state();
  v.applied_torque_nm = d.applied_torque_nm();
  v.master_lost = d.master_lost();
  v.first_quick_stop_ns = d.first_quick_stop_ns();
  v.first_fault_ns = d.first_fault_ns();
  return v;
}

canopen::DeviceCounters SimCanDevices::device_counters(std::size_t i) const {
  return drive_is_remote(i) ? remote_->report().counters : devices()[i]->counters();
}

std::string SimCanDevices::add_fault(const DeviceFault& fault) {
  const std::string error = fault_error(fault);
  if (!error.empty()) return "fault " + to_string(fault) + ": " + error;
  faults_.push_back({fault, std::nullopt});
  return "";
}

std::int64_t SimCanDevices::device_now_ns() const {
  return options_.mode == CanDevicesMode::kLockstep ? rig_->now_ns() : realtime_now_ns_;
}

std::int64_t SimCanDevices::device_time_of(std::int64_t sim_ns) const {
  return options_.mode == CanDevicesMode::kLockstep ? sim_ns : realtime_start_ns_ + sim_ns;
}

std::uint64_t SimCanDevices::total_resets() const {
  std::uint64_t resets = 0;
  for (std::size_t i = 0; i < rig::kDeviceCount; ++i) resets += device_counters(i).resets;
  return resets;
}

std::uint64_t SimCanDevices::frames_addressed() const {
  std::uint64_t frames = 0;
  for (std::size_t i = 0; i < rig::kDeviceCount; ++i) frames += device_counters(i).frames_addressed;
  return frames;
}

Eigen::Vector2d SimCanDevices::applied_torque_nm() const {
  return {drive_view(0).applied_torque_nm, drive_view(1).applied_torque_nm};
}

bool SimCanDevices::finished() const {
  return summary_.diverged ||
         (enabled_at_ns_ && static_cast<std::uint64_t>(run_time_ns() / period_ns_) >= duration_periods_);
}

std::optional<std::int64_t> SimCanDevices::next_advance_ns() const {
  if (options_.mode != CanDevicesMode::kRealtime || !started_) return std::nullopt;
  return realtime_start_ns_ + (realtime_periods_ + 1) * period_ns_;
}

void SimCanDevices::power_on() {
  apply_due_faults();
  const std::int64_t now_ns = device_now_ns();
  for (canopen::CanopenDevice* d : local_devices()) {
    if (d != nullptr) {
      d->power_on(now_ns);
    } else if (remote_->alive()) {
      remote_->power_on(now_ns);  // in its turn: the boot-up messages keep the node order
    }
  }
  check_remote();
  resets_at_last_sync_ = total_resets();
}

bool SimCanDevices::service() {
  if (options_.mode != CanDevicesMode::kLockstep || finished_called_) return false;
  apply_due_faults();
  const bool handled = run_barrier();
  // (A remote drive runs its own heartbeats between SYNCs, at the same device time.)
  for (canopen::CanopenDevice* d : local_devices()) {
    if (d != nullptr) d->service_heartbeats(device_now_ns());
  }
  return handled;
}

bool SimCanDevices::service_realtime(std::int64_t now_ns) {
  if (options_.mode != CanDevicesMode::kRealtime || finished_called_) return false;
  if (now_ns > realtime_now_ns_) realtime_now_ns_ = now_ns;  // device time never runs backwards
  if (started_) {
    std::int64_t behind = (realtime_now_ns_ - realtime_start_ns_) / period_ns_ - realtime_periods_;
    if (behind > kMaxRealtimeCatchUp) {
      // Catching up would only make the next call later still: skip, and say so.
      counters_.realtime_overruns += static_cast<std::uint64_t>(behind - kMaxRealtimeCatchUp);
      realtime_periods_ += behind - kMaxRealtimeCatchUp;
      behind = kMaxRealtimeCatchUp;
    }
    for (; behind > 0; --behind) {
      ++realtime_periods_;
      ++periods_since_sync_;
      advance_plant(1);
      apply_due_faults();
      deliver_new_frame();  // a camera sends when its frame is ready, not on SYNC
    }
  } else {
    apply_due_faults();
  }
  const bool handled = run_barrier();
  for (canopen::CanopenDevice* d : local_devices()) {
    if (d != nullptr) d->service_heartbeats(realtime_now_ns_);
  }
  return handled;
}

bool SimCanDevices::run_barrier() {
  bool handled = false;
  for (;;) {
    bool locals_live = false;
    bool locals_pending = true;
    const std::int64_t now_ns = device_now_ns();
    for (canopen::CanopenDevice* d : local_devices()) {
      if (d == nullptr) {
        remote_->poll();  // in its turn: the remote drive's reports so far
        continue;
      }
      const bool pending = d->process_until_sync(now_ns);
      if (d->silent()) continue;  // a dead node is waited for by nobody
      locals_live = true;
      if (!pending) locals_pending = false;
    }
    bool any_live = locals_live;
    bool all_pending = locals_pending;
    if (remote_live()) {
      const bool remote_pending = remote_->report().sync_pending;
      remote_->note_waiting(locals_pending && !remote_pending);  // a wait too long loses the link
      check_remote();
      if (remote_live()) {
        any_live = true;
        all_pending = all_pending && remote_pending;
      }
    }
    check_remote();
    if (!any_live || !all_pending) return handled;
    handle_sync();
    handled = true;
  }
}

std::uint32_t SimCanDevices::periods_for(std::optional<std::uint8_t> counter) {
  const std::optional<std::uint8_t> previous = last_counter_;
  last_counter_.reset();
  if (!counter) return 1;
  std::uint32_t overflow = rig::kSyncCounterOverflow;
  for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
    if (!node_live(i)) continue;
    const std::uint32_t value = node_sync_overflow(i);
    if (value >= 2) overflow = value;  // 0: the devices were not told; the rig's value then
    break;
  }
  if (*counter < 1 || *counter > overflow) {
    ++counters_.counter_errors;
    return 1;
  }
  last_counter_ = counter;
  if (!previous) return 1;
  const std::uint32_t periods = (std::uint32_t{*counter} + overflow - std::uint32_t{*previous}) % overflow;
  if (periods == 0) ++counters_.repeated_syncs;
  return periods;
}

void SimCanDevices::advance_plant(std::uint32_t periods) {
  for (std::uint32_t i = 0; i < periods && !summary_.diverged; ++i) {
    if (brakes_released_) {
      rig_->set_held_torque(applied_torque_nm());
      rig_->advance();
    } else {
      rig_->hold();  // a drive not in Operation Enabled holds its joint with its brake
    }
    ++counters_.periods;
    const PlantState& s = rig_->plant().state();
    if (plant_diverged(s.q_rad, s.dq_rad_s)) summary_.diverged = true;  // the plant stands from now on
  }
}

void SimCanDevices::handle_sync() {
  std::optional<std::uint8_t> counter;
  bool first = true;
  for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
    if (!node_live(i) || !node_pending(i)) continue;
    if (first) {
      counter = node_counter(i);
      first = false;
    } else if (node_counter(i) != counter) {
      ++counters_.counter_errors;  // one device missed a SYNC the others got: the first one decides
      break;
    }
  }
  if (total_resets() != resets_at_last_sync_) {
    last_counter_.reset();  // a node was reset: the master may have restarted its counter
    resets_at_last_sync_ = total_resets();
  }
  const std::uint32_t counted = periods_for(counter);
  std::uint32_t periods = 0;
  if (options_.mode == CanDevicesMode::kLockstep) {
    // The torque applied now is what the master sent after the previous SYNC: it acts over
    // [t_{k−1}, t_k], which is also the previous row's torque.
    close_open_row();
    periods = started_ ? counted : 0;
    advance_plant(periods);
  } else {
    if (!started_) realtime_start_ns_ = realtime_now_ns_;  // the plant's clock starts now
    close_open_row();
    periods = periods_since_sync_;
    periods_since_sync_ = 0;
  }
  started_ = true;
  ++counters_.syncs;
  apply_due_faults();

  const EncoderReading& joints = rig_->last_joints();
  for (std::size_t i = 0; i < 2; ++i) {
    const auto j = static_cast<Eigen::Index>(i);
    if (!drive_is_remote(i)) drive(i).set_joint_state(joints.q_rad(j), joints.dq_rad_s(j));  // the remote: in step 4
  }
  ForceReading force = rig_->last_force();
  if (force_zero_) force.force_sensor_n.setZero();
  if (force_saturated_) force.saturated = true;
  force_sensor_.set_reading({force.force_sensor_n(0), force.force_sensor_n(1)}, force.saturated);
  deliver_new_frame();  // the camera's event TPDO goes out first

  const std::int64_t now_ns = device_now_ns();
  camera_.complete_sync(now_ns);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto j = static_cast<Eigen::Index>(i);
    if (!drive_is_remote(i)) {
      drive(i).complete_sync(now_ns);
    } else if (remote_live()) {
      remote_->complete_sync(joints.q_rad(j), joints.dq_rad_s(j), now_ns);  // answered once its TPDO is sent
    }
  }
  force_sensor_.complete_sync(now_ns);  // last: the cycle's data is complete when it is in
  // The brakes open for the next period once both drives are enabled; the run (its time axis,
  // x_d and λ_d, the duration, the faults) starts at the first SYNC that finds them so.
  brakes_released_ = drive_view(0).state == co::cia402::State::kOperationEnabled &&
                     drive_view(1).state == co::cia402::State::kOperationEnabled;
  if (!enabled_at_ns_ && brakes_released_) enabled_at_ns_ = rig_->now_ns();
  for (canopen::CanopenDevice* d : local_devices()) {
    if (d != nullptr) {
      d->service_heartbeats(now_ns);
    } else if (remote_live()) {
      remote_->service_heartbeats(now_ns);
    }
  }
  check_remote();

  record_tick(periods, counter, force);
}

void SimCanDevices::deliver_new_frame() {
  const CameraFrame& frame = rig_->last_feature();
  if (camera_stopped_ || frame.frame_counter == 0 || frame.frame_counter == last_frame_given_) return;
  last_frame_given_ = frame.frame_counter;
  feature_given_ = frame;
  if (hide_feature_) feature_given_.visible = false;
  camera_.frame_ready(frame.frame_counter, device_time_of(frame.exposure_ns), device_now_ns(), {frame.x_px(0), frame.x_px(1)},
                      feature_given_.visible);
  new_frame_ = true;
}

void SimCanDevices::apply_due_faults() {
  const std::int64_t t_ns = run_time_ns();
  for (AppliedFault& f : faults_) {
    if (f.applied_ns || std::llround(f.fault.at_s * 1e9) > t_ns) continue;
    f.applied_ns = t_ns;
    canopen::CanopenDevice* node = nullptr;
    for (canopen::CanopenDevice* d : local_devices()) {
      if (d != nullptr && d->node() == f.fault.node) node = d;
    }
    // A fault of the remote drive is a request over the link (nothing once it is lost).
    const bool remote = remote_ != nullptr && remote_->node() == f.fault.node && f.fault.node != 0;
    const auto remote_fault = [&](RemoteDriveFault kind) {
      if (remote && remote_->alive()) remote_->apply_fault(kind, device_now_ns());
      check_remote();
    };
    switch (f.fault.kind) {
      case DeviceFaultKind::kHeartbeatStop:
        if (node != nullptr) node->set_heartbeat_enabled(false);
        remote_fault(RemoteDriveFault::kHeartbeatStop);
        break;
      case DeviceFaultKind::kSilent:
        if (node != nullptr) node->set_silent(true);
        remote_fault(RemoteDriveFault::kSilent);
        break;
      case DeviceFaultKind::kDriveFault:
        if (remote) {
          remote_fault(RemoteDriveFault::kDriveFault);
        } else {
          drive(f.fault.node == rig::kDriveNodes[0] ? 0 : 1).raise_fault(0, device_now_ns());
        }
        break;
      case DeviceFaultKind::kCameraStop: camera_stopped_ = true; break;
      case DeviceFaultKind::kCameraHide: hide_feature_ = true; break;
      case DeviceFaultKind::kForceSaturate: force_saturated_ = true; break;
      case DeviceFaultKind::kForceZero: force_zero_ = true; break;
    }
  }
}

void SimCanDevices::record_tick(std::uint32_t periods, std::optional<std::uint8_t> counter, const ForceReading& force) {
  // A frame given at a SYNC that is not recorded (before the run) is not new at the next one.
  const bool new_frame = new_frame_;
  new_frame_ = false;
  if (summary_.diverged) return;  // as the in-process loop: a diverged state is not scored
  if (!enabled_at_ns_) return;     // braked, before the run: nothing to score
  const Plant& plant = rig_->plant();
  SyncRecord r;
  r.sync_index = counters_.syncs - 1;
  r.t_ns = run_time_ns();
  r.sync_counter = counter ? int{*counter} : -1;
  r.periods = periods;
  r.state = plant.state();
  r.tool_m = plant.tool_position_m();
  r.psi_m = plant.psi();
  r.in_contact = plant.in_contact();
  r.lambda_n = plant.lambda_n();
  r.joints = rig_->last_joints();
  r.force = force;
  r.feature = feature_given_;
  r.new_frame = new_frame;
  r.drive_states = {drive_view(0).state, drive_view(1).state};
  desired_->sample(r.t_ns, r.xd_px, r.lambda_d_n);

  const double t_s = static_cast<double>(r.t_ns) * 1e-9;
  TickTruth truth;
  truth.t_s = t_s;
  truth.tool_m = r.tool_m;
  truth.start_m = rig_->start_point_m();
  truth.x_true_px = rig_->camera_model().project(r.tool_m);
  truth.xd_px = r.xd_px;
  truth.lambda_n = r.lambda_n;
  truth.lambda_d_n = r.lambda_d_n;
  truth.in_contact = r.in_contact;
  truth.psi_m = r.psi_m;
  truth.force_saturated = force.saturated;
  truth.frames_delivered = feature_given_.frame_counter;
  if (r.t_ns <= score_until_ns_) {
    const TickErrors errors = summariser_.add(truth);
    r.dx_px = errors.dx_px;
    r.dlambda_n = errors.dlambda_n;
    summary_.steps = static_cast<std::uint64_t>(r.t_ns / period_ns_);
    summary_.sim_time_s = t_s;
  } else {  // served and recorded, not scored (e.g. the master's orderly stop after the run)
    r.dx_px = truth.x_true_px - truth.xd_px;
    r.dlambda_n = truth.lambda_n - truth.lambda_d_n;
  }

  if (!options_.keep_records) records_.clear();
  records_.push_back(r);
  open_row_ = r;
}

void SimCanDevices::close_open_row() {
  if (!open_row_) return;
  SyncRecord& r = *open_row_;
  r.tau_nm = applied_torque_nm();
  if (!records_.empty() && records_.back().sync_index == r.sync_index) records_.back().tau_nm = r.tau_nm;
  const auto statusword = [](co::cia402::State s) { return static_cast<double>(co::cia402::encode_statusword(s)); };
  // The exposure on the run's time axis, as t_s (a frame exposed before the run: negative).
  const double exposure_s =
      r.feature.frame_counter == 0 ? 0.0 : static_cast<double>(r.feature.exposure_ns - enabled_at_ns_.value_or(0)) * 1e-9;
  csv_.row({static_cast<double>(r.t_ns) * 1e-9, r.state.q_rad(0), r.state.q_rad(1), r.state.dq_rad_s(0),
            r.state.dq_rad_s(1), r.tau_nm(0), r.tau_nm(1), r.tool_m(0), r.tool_m(1), r.psi_m,
            r.in_contact ? 1.0 : 0.0, r.lambda_n, r.joints.q_rad(0), r.joints.q_rad(1), r.joints.dq_rad_s(0),
            r.joints.dq_rad_s(1), r.force.force_sensor_n(0), r.force.force_sensor_n(1),
            r.force.saturated ? 1.0 : 0.0, r.feature.x_px(0), r.feature.x_px(1),
            static_cast<double>(r.feature.frame_counter), exposure_s,
            r.feature.visible ? 1.0 : 0.0, r.new_frame ? 1.0 : 0.0, r.xd_px(0), r.xd_px(1), r.dx_px(0), r.dx_px(1),
            r.lambda_d_n, r.dlambda_n, static_cast<double>(r.sync_counter), static_cast<double>(r.periods),
            statusword(r.drive_states[0]), statusword(r.drive_states[1])});
  open_row_.reset();
}

std::string SimCanDevices::timeseries_header() {
  return "t_s,q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,tau1_nm,tau2_nm,r1_m,r2_m,psi_m,in_contact,lambda_n,"
         "q1_meas_rad,q2_meas_rad,dq1_meas_rad_s,dq2_meas_rad_s,fs_x_n,fs_y_n,ft_saturated,"
         "u_px,v_px,frame_counter,exposure_s,visible,new_frame,xd_u_px,xd_v_px,dx_u_px,dx_v_px,lambda_d_n,"
         "dlambda_n,sync_counter,sync_periods,drive1_statusword,drive2_statusword";
}

std::string SimCanDevices::finish() {
  if (finished_called_) return write_error_;
  finished_called_ = true;
  close_open_row();
  summariser_.finish(rig_->plant().impacts(), rig_->plant().separations());
  if (!csv_.close()) write_error_ = "write failed: " + options_.timeseries_csv_path;
  return write_error_;
}

namespace {

struct SummaryField {
  std::string key;
  std::string value;  // JSON text
};

constexpr std::array<const char*, rig::kDeviceCount> kDeviceNames{"drive1", "drive2", "force_sensor", "camera"};

}  // namespace

// The fields of both summary forms, in order. sim_origin_ns: the device time of the run's t = 0
// (the first SYNC with both drives enabled), so that the drives' times are on the run's axis.
static std::vector<SummaryField> summary_fields(const SimCanDevices& d, const std::string& mode, double wall_s,
                                                std::int64_t sim_origin_ns) {
  const RunSummary& s = d.summary();
  const auto bool_text = [](bool b) { return std::string(b ? "true" : "false"); };
  std::vector<SummaryField> f = {
      {"mode", json_string(mode)},
      {"steps", count_text(s.steps)},
      {"sim_time_s", json_number(s.sim_time_s)},
      {"wall_s", json_number(wall_s)},
      {"sim_speed_x", json_number(wall_s > 0.0 ? s.sim_time_s / wall_s : 0.0)},
      {"diverged", bool_text(s.diverged)},
      {"dx_max_last5_px", json_number(s.dx_max_last5_px)},
      {"dx_rms_px", json_number(s.dx_rms_px)},
      {"dx_lead_mean_last5_px", json_number(s.dx_lead_mean_last5_px)},
      {"dlambda_max_last5_n", json_number(s.dlambda_max_last5_n)},
      {"dlambda_rms_last5_n", json_number(s.dlambda_rms_last5_n)},
      {"lambda_min_after_0_5s_n", json_number(s.lambda_min_after_0_5s_n)},
      {"contact_fraction", json_number(s.contact_fraction)},
      {"max_abs_psi_in_contact_m", json_number(s.max_abs_psi_in_contact_m)},
      {"lambda_min_n", json_number(s.lambda_min_n)},
      {"lambda_max_n", json_number(s.lambda_max_n)},
      {"impacts", count_text(s.impacts)},
      {"separations", count_text(s.separations)},
      {"tool_drift_max_m", json_number(s.tool_drift_max_m)},
      {"frames_delivered", count_text(s.frames_delivered)},
      {"force_saturated_ticks", count_text(s.force_saturated_ticks)},
      {"image_path_points", count_text(s.image_path_points)},
      {"lap_dx_max_px", json_number_list(s.lap_dx_max_px)},
      {"lap_dx_rms_px", json_number_list(s.lap_dx_rms_px)},
      {"lap_dlambda_max_n", json_number_list(s.lap_dlambda_max_n)},
      {"lap_dlambda_rms_n", json_number_list(s.lap_dlambda_rms_n)},
      {"syncs_handled", count_text(d.counters().syncs)},
      {"plant_periods", count_text(d.counters().periods)},
      {"repeated_syncs", count_text(d.counters().repeated_syncs)},
      {"sync_counter_errors", count_text(d.counters().counter_errors)},
      {"realtime_overruns", count_text(d.counters().realtime_overruns)},
  };
  for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
    f.push_back({std::string("malformed_frames_") + kDeviceNames[i], count_text(d.device_counters(i).malformed_frames)});
  }
  for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
    f.push_back({std::string("send_failures_") + kDeviceNames[i], count_text(d.device_counters(i).send_failures)});
  }
  const auto time_text = [&](const std::optional<std::int64_t>& t_ns) {
    // ns / 1e9, not · 1e-9: 30 ms reads 0.03, not 0.030000000000000002.
    return t_ns ? json_number(static_cast<double>(*t_ns - sim_origin_ns) / 1e9) : std::string("null");
  };
  for (std::size_t i = 0; i < 2; ++i) {
    const DriveView drive = d.drive_view(i);
    const std::string name = kDeviceNames[i];
    f.push_back({"quick_stop_t_s_" + name, time_text(drive.first_quick_stop_ns)});
    f.push_back({"fault_t_s_" + name, time_text(drive.first_fault_ns)});
    f.push_back({"master_lost_" + name, bool_text(drive.master_lost)});
  }
  if (const RemoteDriveLink* remote = d.remote_drive()) {
    // Only with a drive in its own process (the keys above are those of every run).
    f.push_back({"drive_process_node", count_text(remote->node())});
    const auto lost = d.remote_drive_lost_ns();
    f.push_back({"drive_process_lost_t_s", lost ? json_number(static_cast<double>(*lost) / 1e9) : std::string("null")});
    f.push_back({"drive_process_lost_reason", remote->alive() ? std::string("null") : json_string(remote->lost_reason())});
  }
  return f;
}

std::string SimCanDevices::summary_json(double wall_s) const {
  const std::string mode = options_.mode == CanDevicesMode::kLockstep ? "lockstep" : "realtime";
  const std::int64_t origin_ns = device_time_of(enabled_at_ns_.value_or(0));  // the run's t = 0
  std::string json = "{\n  \"scenario\": " + json_string(scenario_name_);
  for (const SummaryField& field : summary_fields(*this, mode, wall_s, origin_ns)) {
    json += ",\n  \"" + field.key + "\": " + field.value;
  }
  json += ",\n  \"faults\": [";
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const AppliedFault& f = faults_[i];
    json += std::string(i == 0 ? "" : ",") + "\n    {\"spec\": " + json_string(to_string(f.fault)) +
            ", \"applied_t_s\": " +
            (f.applied_ns ? json_number(static_cast<double>(*f.applied_ns) / 1e9) : std::string("null")) + "}";
  }
  json += faults_.empty() ? "]" : "\n  ]";
  return json + "\n}\n";
}

std::string SimCanDevices::summary_text(double wall_s) const {
  const std::string mode = options_.mode == CanDevicesMode::kLockstep ? "lockstep" : "realtime";
  const std::int64_t origin_ns = device_time_of(enabled_at_ns_.value_or(0));  // the run's t = 0
  std::string text = "scenario                  " + scenario_name_ + "\n";
  for (const SummaryField& field : summary_fields(*this, mode, wall_s, origin_ns)) {
    const std::string value =
        field.value.size() >= 2 && field.value.front() == '"' ? field.value.substr(1, field.value.size() - 2) : field.value;
    char line[128];
    std::snprintf(line, sizeof line, "%-26s%s\n", field.key.c_str(), value.c_str());
    text += line;
  }
  for (const AppliedFault& f : faults_) {
    text += "fault                     " + to_string(f.fault) + ": " +
            (f.applied_ns ? "from t = " + json_number(static_cast<double>(*f.applied_ns) / 1e9) + " s"
                          : std::string("not reached")) +
            "\n";
  }
  return text;
}

}  // namespace vforce::sim
