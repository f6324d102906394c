// The host simulator as the rig's CANopen devices on a CAN bus: the scenario's SimRig coupled to
// two CiA 402 drives (rig::kDriveNodes), the F/T sensor (rig::kForceSensorNode) and the camera
// (rig::kCameraNode), each on its own CanTransport (one endpoint or socket per node, as separate
// devices are), so that a CANopen master — the firmware's, or a test's — runs the rig over the bus.
// The master configures the devices as hal/canopen/rig_layout.hpp says; nothing here is
// preconfigured.
//
// Timing model, lockstep (the project's; README "Timing model"):
//   - The plant stands at t_k when SYNC k is handled. Device time (the now_ns every device is
//     given, heartbeats and their timeouts included) is the simulated time t_k, so a run is
//     deterministic: the same frames in the same order give the same output, bit for bit.
//   - The first SYNC is t_0 = 0. Until then the plant stands still at its start pose (boot-up,
//     configuration and NMT start take no simulated time), and frames are handled at time 0.
//   - Holding brakes: over a period that starts with either drive not in Operation Enabled (as
//     latched at that SYNC) the joints are held: the plant does not move, time goes on. The run —
//     its time axis (SyncRecord::t_ns, the time series' t_s), x_d(t), λ_d(t), the duration and the
//     faults' times — starts at the first SYNC that finds both drives enabled: the controller's
//     first tick. So tick j of the run sees the plant after j periods of the controller's torque,
//     as tick j of the in-process loop does.
//   - Each later SYNC is handled once every device (but a silent one) has it pending
//     (CanopenDevice::process_until_sync). Then, in this order:
//       1. the plant advances by n periods, holding the torque the drives apply at that moment:
//          n is the difference of this SYNC's counter and the previous one's, modulo the overflow
//          value (0x1019), when both carry one, else 1. So the torque the master sent after SYNC
//          k−1 acts over [t_{k−1}, t_k]: the in-process loop's τ_k acting from t_k;
//       2. the faults due by t_k take effect;
//       3. every device gets its sample of t_k: the drives their joint states from the rig's
//          encoder samples, the F/T sensor its reading from the rig's force sample, and — if the
//          rig's camera has delivered a new frame by t_k — the camera frame_ready(), so that its
//          event-driven TPDO is sent FIRST;
//       4. the SYNC completes (latch, synchronous TPDOs) on the camera, the drives 1 and 2, then
//          the F/T sensor LAST: a master knows a cycle's data is complete when the F/T TPDO is in;
//       5. every device's heartbeats run at t_k, and the tick is recorded.
//   - Frames that arrive before SYNC k are handled at device time t_{k−1}: an RPDO after SYNC
//     k−1 sets the torque that acts from t_{k−1}.
//   - A SYNC with the previous SYNC's counter (a duplicate frame) advances nothing (n = 0): the
//     devices send t_k's samples again. A counter outside 1 … overflow counts as an error, n = 1.
//     After an NMT reset of any node the counter starts afresh (the next SYNC is n = 1).
//
// Real time (the app on SocketCAN, for a master that runs on the wall clock): the plant stands
// still until the first SYNC (t_0 = 0, as a drive with its brake on), then advances one period
// per period of the caller's clock (CLOCK_MONOTONIC) with the torque the drives apply at that
// moment; the camera sends each frame as soon as the rig delivers it; a SYNC latches the current
// samples; device time, heartbeats included, is the caller's clock. If the host falls more than
// kMaxRealtimeCatchUp periods behind, the plant skips the rest (counted in realtime_overruns).
//
// Faults (DeviceFault) act from their simulated time on: a node's heartbeats stop; a node goes
// silent (sends and reads nothing: a dead process; a silent drive applies no torque); a drive
// raises a fault (EMCY 0x1000, Fault, zero torque); the camera stops sending frames; the feature
// goes out of view (u = v = INT32_MIN); the F/T reading is flagged saturated; the F/T reads zero
// force (what a lost contact looks like to the sensor).
//
// Each handled SYNC is recorded (the truth, the samples, x_d and λ_d) and scored by the same
// TickSummariser as the in-process run (tick_summary.hpp), with x_d(t) and λ_d(t) formed from the
// scenario exactly as the adaptive task does, at t = t_k. The time series row of t_k has the
// torque the drives applied from t_k on, so it is written when the next SYNC comes (or at finish()).
// The samples in a record keep the rig's time stamps (since power-on, braked periods included);
// the time series' exposure_s and the summary's drive times (quick_stop_t_s_*, fault_t_s_*) are,
// as t_s, on the run's time axis.
//
// A drive in another process (CanDevicesOptions::remote_drive; `vforce-sim devices --drive-process
// N`): the devices hold the plant and the other three nodes, and see that drive through a
// RemoteDriveLink (sim/remote_drive_link.hpp) at the points of the order above where they would
// call it: its SYNC report counts in the barrier (and its counter, its resets and its 0x1019 as a
// local node's), its torque drives the plant, its state the brakes and the records; in step 4 it
// completes its SYNC in its turn (the joint's sample of t_k goes with the request), in step 5 its
// heartbeats. So a split lockstep run is the unsplit one, bit for bit. A lost link (the process
// died or hangs) makes the drive silent (as DeviceFaultKind::kSilent): no torque, not waited for.
// Its faults are requests over the link, at the same points.
//
// Host-side code: it allocates; no exceptions; nothing blocks (but a remote drive's requests, for
// at most the link's timeout). Not thread-safe: one thread calls everything, as in the
// CanTransports' own rules.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vforce/hal/can/can_transport.hpp"
#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/sim/canopen/virtual_drive.hpp"
#include "vforce/sim/canopen/virtual_sensors.hpp"
#include "vforce/setup/csv_writer.hpp"
#include "vforce/sim/remote_drive_link.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_rig.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/tick_summary.hpp"

namespace vforce::sim {

enum class CanDevicesMode : std::uint8_t { kLockstep, kRealtime };

enum class DeviceFaultKind : std::uint8_t {
  kHeartbeatStop,  // hb-stop:N@T       node N produces no more heartbeats (it works otherwise)
  kSilent,         // silent:N@T        node N sends and reads nothing
  kDriveFault,     // drive-fault:N@T   drive N raises a fault (EMCY 0x1000)
  kCameraStop,     // camera-stop@T     the camera sends no more frames
  kCameraHide,     // camera-hide@T     the feature is out of view in every frame
  kForceSaturate,  // ft-saturate@T     the F/T reading is flagged saturated
  kForceZero,      // ft-zero@T         the F/T sensor reads zero force
};

struct DeviceFault {
  DeviceFaultKind kind = DeviceFaultKind::kHeartbeatStop;
  hal::canopen::NodeId node = 0;  // hb-stop, silent: a device node; drive-fault: a drive node; else 0
  double at_s = 0.0;              // simulated time from which it acts (>= 0)
};

struct DeviceFaultParse {
  std::optional<DeviceFault> fault;  // set on success
  std::string error;                 // otherwise: what is wrong with the spec
};

// Parses a --fault spec: "hb-stop:1@2.0", "silent:2@2.0", "drive-fault:1@2.0", "camera-stop@2.0",
// "camera-hide@2.0", "ft-saturate@2.0", "ft-zero@2.0" (kind, the node for the first three, and
// the time in s: finite, >= 0).
[[nodiscard]] DeviceFaultParse parse_device_fault(std::string_view spec);
// The spec of a fault, as parse_device_fault reads it.
[[nodiscard]] std::string to_string(const DeviceFault& fault);

struct CanDevicesOptions {
  CanDevicesMode mode = CanDevicesMode::kLockstep;
  double duration_s = 0.0;          // finished() once this is simulated; 0: the scenario's duration
  // The span of the run the summary scores, [0, score_duration_s]; 0: duration_s (or the
  // scenario's duration).
  // Ticks after it (a longer duration_s) are served and recorded, not scored.
  double score_duration_s = 0.0;
  std::string timeseries_csv_path;  // empty: no time series
  std::string image_path_csv_path;  // empty: no image path file (the firmware reads it: --path)
  bool keep_records = true;         // records() keeps every SYNC (tests); false: only the latest
  std::vector<DeviceFault> faults;
  // A drive that runs elsewhere (its node: remote_drive->node(), 1 or 2), or null. Its transport
  // in CanDevicesTransports is not used (it may be null). The link must outlive the devices.
  RemoteDriveLink* remote_drive = nullptr;
};

// One transport per node, in the order of rig::kDeviceNodes (drive 1, drive 2, F/T, camera). Each
// must outlive the devices; it may be a VirtualCanBus endpoint or a SocketCanTransport (a remote
// drive's: null).
using CanDevicesTransports = std::array<hal::CanTransport*, hal::canopen::rig::kDeviceCount>;

// One handled SYNC.
struct SyncRecord {
  std::uint64_t sync_index = 0;  // 0: the first SYNC handled
  std::int64_t t_ns = 0;         // the run's time of t_k: since the first SYNC with both drives enabled
  int sync_counter = -1;         // the SYNC's counter byte, −1 for a SYNC without one
  std::uint32_t periods = 0;     // plant periods advanced since the previous SYNC (0 for the first)
  PlantState state;              // the true plant at t_k
  Eigen::Vector2d tool_m = Eigen::Vector2d::Zero();
  double psi_m = 0.0;
  bool in_contact = false;
  double lambda_n = 0.0;
  // The torque the drives applied from t_k until the next SYNC; NaN until that is known (the
  // next SYNC, or finish()).
  Eigen::Vector2d tau_nm = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  EncoderReading joints;  // the drives' sample of t_k (the rig's encoders)
  ForceReading force;      // the F/T sensor's sample of t_k, faults applied
  CameraFrame feature;     // the newest frame given to the camera (faults applied; none: counter 0)
  bool new_frame = false; // the camera was given it at this SYNC
  std::array<hal::canopen::cia402::State, 2> drive_states{};  // as latched at t_k
  Eigen::Vector2d xd_px = Eigen::Vector2d::Zero();
  double lambda_d_n = 0.0;
  Eigen::Vector2d dx_px = Eigen::Vector2d::Zero();  // true image position − x_d
  double dlambda_n = 0.0;                           // true λ − λ_d
};

struct CanDevicesCounters {
  std::uint64_t syncs = 0;              // SYNCs handled (seen by every live device)
  std::uint64_t periods = 0;            // plant periods simulated
  std::uint64_t repeated_syncs = 0;     // SYNCs with the previous one's counter (nothing advanced)
  std::uint64_t counter_errors = 0;     // a counter outside 1 … overflow, or differing between devices
  std::uint64_t realtime_overruns = 0;  // real time: periods the plant skipped (the host fell behind)
};

// A drive as the devices know it: the local VirtualDrive, or what the remote one last reported.
struct DriveView {
  hal::canopen::cia402::State state = hal::canopen::cia402::State::kSwitchOnDisabled;
  double applied_torque_nm = 0.0;  // what the plant gets from it now
  bool master_lost = false;
  std::optional<std::int64_t> first_quick_stop_ns;  // device time
  std::optional<std::int64_t> first_fault_ns;
};

// What a fault did: when it took effect (empty: not yet).
struct AppliedFault {
  DeviceFault fault;
  std::optional<std::int64_t> applied_ns;
};

class SimCanDevices {
 public:
  static constexpr std::int64_t kMaxRealtimeCatchUp = 100;  // periods per service_realtime() call

  // The scenario's rig and the four devices on their transports (not yet powered on). Writes the
  // image path file and opens the time series. Fails (null, error set) when the rig cannot be
  // built, a transport is null, a fault is invalid (a node that is not a device, a drive fault
  // on a sensor), or a file cannot be written.
  [[nodiscard]] static std::unique_ptr<SimCanDevices> create(const setup::Scenario& scenario,
                                                             const CanDevicesTransports& transports,
                                                             const CanDevicesOptions& options,
                                                             std::string& error);
  ~SimCanDevices();
  SimCanDevices(const SimCanDevices&) = delete;
  SimCanDevices& operator=(const SimCanDevices&) = delete;

  // Powers every node on (its boot-up message), at the current device time; the faults due at
  // time 0 take effect first.
  void power_on();

  // Lockstep: handles what is waiting on the endpoints, every SYNC that every live device has
  // (see the timing model), then the heartbeats. Returns whether at least one SYNC was handled.
  // In-process, without threads: master sends SYNC → service() → master reads the TPDOs → master
  // sends RPDOs → master sends SYNC → service() … is deterministic on a VirtualCanBus.
  // False, doing nothing, in real-time mode or after finish().
  [[nodiscard]] bool service();
  // Real time: advances the plant to now_ns (the caller's monotonic clock, ns; never decreasing),
  // then as service(). False, doing nothing, in lockstep mode or after finish().
  [[nodiscard]] bool service_realtime(std::int64_t now_ns);
  // Real time: when the plant next advances (for a poll timeout); empty before the first SYNC
  // and in lockstep.
  [[nodiscard]] std::optional<std::int64_t> next_advance_ns() const;

  // Adds a fault (as in the options). Returns an error, or "".
  [[nodiscard]] std::string add_fault(const DeviceFault& fault);

  // The duration is simulated, or the plant diverged.
  [[nodiscard]] bool finished() const;
  [[nodiscard]] bool diverged() const { return summary_.diverged; }

  // Ends the run: the last row gets the torque applied now, the summary its ratios, the time
  // series is closed. Returns an error (a write failed), or "". Later calls do nothing.
  [[nodiscard]] std::string finish();

  [[nodiscard]] const SimRig& rig() const { return *rig_; }
  // The local drives (a remote drive's is a silent placeholder that never runs: see drive_view()).
  [[nodiscard]] const canopen::VirtualDrive& drive(std::size_t i) const { return i == 0 ? drive1_ : drive2_; }
  [[nodiscard]] canopen::VirtualDrive& drive(std::size_t i) { return i == 0 ? drive1_ : drive2_; }
  [[nodiscard]] const canopen::VirtualForceSensor& force_sensor() const { return force_sensor_; }
  [[nodiscard]] const canopen::VirtualCamera& camera() const { return camera_; }
  // The devices in the order of rig::kDeviceNodes (a remote drive's: the placeholder).
  [[nodiscard]] std::array<const canopen::CanopenDevice*, hal::canopen::rig::kDeviceCount> devices() const {
    return {&drive1_, &drive2_, &force_sensor_, &camera_};
  }
  // Drive i (0, 1) as the devices know it, local or remote.
  [[nodiscard]] DriveView drive_view(std::size_t i) const;
  // Device i's counters (rig::kDeviceNodes order), a remote drive's as last reported.
  [[nodiscard]] canopen::DeviceCounters device_counters(std::size_t i) const;
  // Drive i runs elsewhere (options.remote_drive).
  [[nodiscard]] bool drive_is_remote(std::size_t i) const { return remote_ != nullptr && i == remote_index_; }
  [[nodiscard]] const RemoteDriveLink* remote_drive() const { return remote_; }
  // The run's time at which the remote drive's link was found lost (empty: never, or no remote).
  [[nodiscard]] std::optional<std::int64_t> remote_drive_lost_ns() const { return remote_lost_ns_; }
  [[nodiscard]] const std::vector<SyncRecord>& records() const { return records_; }
  [[nodiscard]] const CanDevicesCounters& counters() const { return counters_; }
  [[nodiscard]] const std::vector<AppliedFault>& faults() const { return faults_; }
  // The summary so far (its ratios only after finish()).
  [[nodiscard]] const RunSummary& summary() const { return summary_; }
  // Frames addressed to the devices so far (the master's traffic), for an idle timeout.
  [[nodiscard]] std::uint64_t frames_addressed() const;
  // Device time now (lockstep: the simulated time; real time: the last service_realtime()).
  [[nodiscard]] std::int64_t device_now_ns() const;

  // The summary as JSON: sim_run's keys where they apply (not the controller's: it runs in the
  // master), plus the bus counters. wall_s is the caller's measurement.
  [[nodiscard]] std::string summary_json(double wall_s) const;
  // The same as aligned "key value" lines.
  [[nodiscard]] std::string summary_text(double wall_s) const;

  // The time series' header line.
  [[nodiscard]] static std::string timeseries_header();

 private:
  struct Desired;  // x_d(t) and λ_d(t) in the controller's scalar

  SimCanDevices(const setup::Scenario& scenario, std::unique_ptr<SimRig> rig, const CanDevicesTransports& transports,
                const CanDevicesOptions& options);

  // The nodes served here (a remote drive's: null).
  [[nodiscard]] std::array<canopen::CanopenDevice*, hal::canopen::rig::kDeviceCount> local_devices();
  // The remote drive is there and neither lost nor silent.
  [[nodiscard]] bool remote_live() const;
  // Notes the time when the remote drive's link is first found lost.
  void check_remote();
  // Node i (rig::kDeviceNodes order), local or remote: live (not silent, not lost), its SYNC
  // pending, its counter, its 0x1019.
  [[nodiscard]] bool node_live(std::size_t i) const;
  [[nodiscard]] bool node_pending(std::size_t i) const;
  [[nodiscard]] std::optional<std::uint8_t> node_counter(std::size_t i) const;
  [[nodiscard]] std::uint32_t node_sync_overflow(std::size_t i) const;
  [[nodiscard]] bool run_barrier();
  void handle_sync();
  [[nodiscard]] std::uint32_t periods_for(std::optional<std::uint8_t> counter);
  void advance_plant(std::uint32_t periods);
  void apply_due_faults();
  void deliver_new_frame();
  void record_tick(std::uint32_t periods, std::optional<std::uint8_t> counter, const ForceReading& force);
  void close_open_row();
  [[nodiscard]] Eigen::Vector2d applied_torque_nm() const;
  [[nodiscard]] std::int64_t device_time_of(std::int64_t sim_ns) const;
  // Time since the first SYNC with both drives enabled (0 before): the run's time axis.
  [[nodiscard]] std::int64_t run_time_ns() const { return enabled_at_ns_ ? rig_->now_ns() - *enabled_at_ns_ : 0; }
  [[nodiscard]] std::uint64_t total_resets() const;

  std::string scenario_name_;
  setup::TaskParams task_;
  CanDevicesOptions options_;
  std::unique_ptr<SimRig> rig_;
  RemoteDriveLink* remote_ = nullptr;
  std::size_t remote_index_ = 0;                    // the remote drive's (0, 1)
  class NullTransport;
  std::unique_ptr<NullTransport> null_transport_;  // the remote drive's placeholder's
  std::optional<std::int64_t> remote_lost_ns_;
  canopen::VirtualDrive drive1_;
  canopen::VirtualDrive drive2_;
  canopen::VirtualForceSensor force_sensor_;
  canopen::VirtualCamera camera_;
  std::unique_ptr<Desired> desired_;
  std::int64_t period_ns_;
  std::uint64_t duration_periods_;
  std::int64_t score_until_ns_;
  std::vector<AppliedFault> faults_;
  bool hide_feature_ = false;
  bool camera_stopped_ = false;
  bool force_saturated_ = false;
  bool force_zero_ = false;

  bool started_ = false;  // the first SYNC has been handled
  bool brakes_released_ = false;  // both drives were in Operation Enabled at the last SYNC
  std::optional<std::int64_t> enabled_at_ns_;  // rig time of the first SYNC that found them so
  bool finished_called_ = false;
  std::optional<std::uint8_t> last_counter_;
  std::uint64_t resets_at_last_sync_ = 0;
  std::uint32_t last_frame_given_ = 0;
  CameraFrame feature_given_;
  bool new_frame_ = false;
  std::int64_t realtime_now_ns_ = 0;
  std::int64_t realtime_start_ns_ = 0;   // device time of the first SYNC (real time)
  std::int64_t realtime_periods_ = 0;    // periods accounted for since the first SYNC
  std::uint32_t periods_since_sync_ = 0; // real time: advanced since the last SYNC

  CanDevicesCounters counters_;
  RunSummary summary_;
  TickSummariser summariser_;
  std::vector<SyncRecord> records_;
  std::optional<SyncRecord> open_row_;  // the latest tick, its torque not yet known
  setup::CsvWriter csv_;
  std::string write_error_;
};

}  // namespace vforce::sim
