// One of the rig's drives in another process (`vforce-sim devices --drive-process N`), coupled to
// the plant as a drive's encoder and motor are coupled to its joint: SimCanDevices (the parent:
// the plant and the other nodes) sees the drive through a RemoteDriveLink; the drive itself runs
// in a DriveProcessNode (the child) on its own CAN transport. The two ends speak fixed-size
// messages over a stream socket (a socketpair made before fork()).
//
// The exchange, per SYNC k (lockstep; the same in real time, see below). It keeps the unsplit
// run's order of everything the devices do, so a split lockstep run is the unsplit one, bit for
// bit (the same plant inputs, the same frames in the same order on the bus):
//   1. child: handles its frames (process_until_sync) at device time t_{k−1}; when SYNC k is
//      pending it sends its report: the SYNC's counter, the torque it applies now, its CiA 402
//      state (and its counters). It then reads no frame until step 3 is done.
//   2. parent: its barrier (run_barrier) waits for that report as for its own nodes' pending
//      SYNC; handle_sync advances the plant with the two drives' torques (the remote one from the
//      report), applies the faults due (a fault of the remote drive is a request, answered when
//      done), gives the local nodes their samples, completes the SYNC of the nodes before it.
//   3. parent → child: "complete SYNC" with q, dq of its joint at t_k (the rig's encoder sample)
//      and the device time t_k; the child sets its joint state, completes the SYNC (its TPDO) and
//      answers; the parent then completes the nodes after it (the F/T sensor last: the master
//      knows a cycle's data is complete when the F/T TPDO is in, and by then the remote drive's
//      TPDO is on the bus).
//   4. the heartbeats of t_k, in node order: at the remote drive's turn the parent sends
//      "heartbeats" and the child runs its heartbeat producer and consumer, answers with its
//      state (which the tick records), and goes back to its frames.
// Between SYNCs the child sends its report whenever its torque or state changes (so that the
// parent knows the torque applied now: the time series' last row, and the real-time plant), and
// runs its heartbeats at device time (a no-op in lockstep, as SimCanDevices::service()'s).
// Power-on is a request too (the boot-up messages keep the node order). A request's answer is
// the drive at that point of the order: reports the child sent after it (its next frames, which
// it may already have read) are taken by the parent's next poll(), in the barrier, where a local
// node would read those frames.
//
// Real time: the same exchange at each SYNC; between SYNCs the child runs on the caller's clock
// (its own CLOCK_MONOTONIC, the same origin as the parent's), heartbeats included, and reports its
// torque when it changes; the parent's plant advances each period with the torque last reported.
//
// The link is lost — and the drive silent to the parent from then on: no torque, not waited for,
// its last state kept, as a dead node (DeviceFaultKind::kSilent) — on end of file or an error on
// the socket (the child died), or when an answer or the report of a SYNC that every other live
// node has pending does not come within timeout_ns (2 s: the child hangs). The parent's caller
// sees alive() go false, with lost_reason().
//
// Host-side code: it allocates; no exceptions. The parent's requests block until answered (at
// most timeout_ns); nothing else blocks. Not thread-safe: one thread calls each end.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "vforce/hal/can/can_transport.hpp"
#include "vforce/hal/canopen/cia402.hpp"
#include "vforce/hal/canopen/drive_units.hpp"
#include "vforce/hal/canopen/nmt.hpp"
#include "vforce/sim/canopen/canopen_device.hpp"
#include "vforce/sim/canopen/virtual_drive.hpp"

namespace vforce::sim {

// What the parent asks the remote drive to suffer (the device faults that act on one drive).
enum class RemoteDriveFault : std::uint8_t {
  kHeartbeatStop = 1,  // no more heartbeats
  kSilent = 2,         // sends and reads nothing
  kDriveFault = 3,     // raises a drive fault (EMCY 0x1000)
};

// The remote drive as it last reported.
struct RemoteDriveReport {
  bool received = false;  // a report has come (the process is up)
  double applied_torque_nm = 0.0;
  hal::canopen::cia402::State state = hal::canopen::cia402::State::kSwitchOnDisabled;
  hal::canopen::NmtState nmt_state = hal::canopen::NmtState::kBootUp;
  bool sync_pending = false;
  int sync_counter = -1;            // the pending SYNC's counter byte; −1: none, or a SYNC without one
  std::uint32_t sync_overflow = 0;  // its 0x1019
  bool silent = false;
  bool heartbeat_enabled = true;
  bool master_lost = false;
  std::optional<std::int64_t> first_quick_stop_ns;  // device time
  std::optional<std::int64_t> first_fault_ns;
  canopen::DeviceCounters counters;
};

// The parent's end: the drive as SimCanDevices sees it.
class RemoteDriveLink {
 public:
  virtual ~RemoteDriveLink() = default;

  [[nodiscard]] virtual hal::canopen::NodeId node() const = 0;
  // False once lost (see above); then nothing is sent or read any more.
  [[nodiscard]] virtual bool alive() const = 0;
  [[nodiscard]] virtual const std::string& lost_reason() const = 0;
  [[nodiscard]] virtual const RemoteDriveReport& report() const = 0;

  // Takes every report waiting, without blocking.
  virtual void poll() = 0;
  // The barrier's word after poll(): waiting = every other live node has its SYNC pending and
  // this drive has not reported its own. A wait longer than the timeout loses the link.
  virtual void note_waiting(bool waiting) = 0;
  // Requests, each answered (report() updated) before it returns, or the link is lost.
  virtual void power_on(std::int64_t now_ns) = 0;
  virtual void apply_fault(RemoteDriveFault fault, std::int64_t now_ns) = 0;
  virtual void complete_sync(double q_rad, double dq_rad_s, std::int64_t now_ns) = 0;
  virtual void service_heartbeats(std::int64_t now_ns) = 0;
};

struct SocketDriveLinkOptions {
  std::int64_t timeout_ns = 2'000'000'000;  // for an answer, or a SYNC the barrier waits for
  // Tests: called wherever the link would wait for the other end (and at each poll()), instead of
  // blocking: it runs the other end (a DriveProcessNode) in this thread. Empty: poll(2) the socket.
  std::function<void()> idle;
};

// The parent's end on a stream socket. It owns fd (closed when lost, or on destruction).
class SocketDriveLink final : public RemoteDriveLink {
 public:
  SocketDriveLink(int fd, hal::canopen::NodeId node, SocketDriveLinkOptions options = {});
  ~SocketDriveLink() override;
  SocketDriveLink(const SocketDriveLink&) = delete;
  SocketDriveLink& operator=(const SocketDriveLink&) = delete;

  // Waits (at most the timeout) for the child's first report, sent once it has its CAN transport:
  // false (and lost) when it does not come.
  [[nodiscard]] bool await_ready();
  // The socket, for the caller's poll(2); −1 once lost.
  [[nodiscard]] int fd() const { return fd_; }
  // Ends the link (as a loss, with this reason), e.g. when the child is known dead.
  void lose(const std::string& reason);

  [[nodiscard]] hal::canopen::NodeId node() const override { return node_; }
  [[nodiscard]] bool alive() const override { return fd_ >= 0; }
  [[nodiscard]] const std::string& lost_reason() const override { return lost_reason_; }
  [[nodiscard]] const RemoteDriveReport& report() const override { return report_; }
  void poll() override;
  void note_waiting(bool waiting) override;
  void power_on(std::int64_t now_ns) override;
  void apply_fault(RemoteDriveFault fault, std::int64_t now_ns) override;
  void complete_sync(double q_rad, double dq_rad_s, std::int64_t now_ns) override;
  void service_heartbeats(std::int64_t now_ns) override;

 private:
  void request(std::uint8_t type, RemoteDriveFault fault, double q_rad, double dq_rad_s, std::int64_t now_ns);
  // Takes the reports waiting, up to the one that answers request until_seq (0: all).
  void receive_waiting(std::uint32_t until_seq = 0);
  // seq 0: any report.
  void await_answer(std::uint32_t seq);

  int fd_;
  hal::canopen::NodeId node_;
  SocketDriveLinkOptions options_;
  RemoteDriveReport report_;
  std::string lost_reason_;
  std::string buffer_;            // bytes received, not yet taken
  int read_result_ = 0;           // end of file (−1) or the errno once the socket failed
  std::uint32_t next_seq_ = 1;
  std::uint32_t answered_seq_ = 0;
  std::int64_t waiting_since_ns_ = -1;  // the barrier's wait for this drive, on the wall clock
};

// The child's end: the drive on its CAN transport, and the socket to the parent.
class DriveProcessNode {
 public:
  // follow_clock: real time (device time is the caller's clock between the parent's requests);
  // else lockstep (device time is the parent's). Sends the first report ("ready") at once. It
  // owns fd.
  DriveProcessNode(hal::CanTransport& bus, hal::canopen::NodeId node, const hal::canopen::DriveUnits& units, int fd,
                   bool follow_clock);
  ~DriveProcessNode();
  DriveProcessNode(const DriveProcessNode&) = delete;
  DriveProcessNode& operator=(const DriveProcessNode&) = delete;

  // Handles the parent's requests, then (powered on, and no SYNC completed and waiting for the
  // heartbeats) the frames on the bus and the heartbeats at device time; sends its report when a
  // SYNC is pending, or its torque or state changed. clock_ns: the caller's clock (real time).
  void step(std::int64_t clock_ns = 0);
  // The parent is gone (end of file, or an error on the socket): the process should end.
  [[nodiscard]] bool closed() const { return fd_ < 0; }
  [[nodiscard]] int fd() const { return fd_; }
  // The drive reads its frames now (powered on, no SYNC waiting for the parent): a caller's
  // poll(2) waits on the bus only then, else on the socket alone.
  [[nodiscard]] bool reading_frames() const { return fd_ >= 0 && phase_ == Phase::kIdle; }
  // Closes the socket (tests: the process dies).
  void close();
  [[nodiscard]] const canopen::VirtualDrive& drive() const { return drive_; }
  [[nodiscard]] std::int64_t device_now_ns() const { return now_ns_; }

 private:
  enum class Phase : std::uint8_t { kOff, kIdle, kPendingReported, kSynced };
  void send_report(std::uint32_t answers);
  void handle_requests();

  canopen::VirtualDrive drive_;
  int fd_;
  bool follow_clock_;
  Phase phase_ = Phase::kOff;
  std::int64_t now_ns_ = 0;
  std::string buffer_;
  // What the last report said (a change sends a new one).
  double reported_torque_nm_ = 0.0;
  hal::canopen::cia402::State reported_state_ = hal::canopen::cia402::State::kSwitchOnDisabled;
  hal::canopen::NmtState reported_nmt_ = hal::canopen::NmtState::kBootUp;
  bool reported_master_lost_ = false;
};

// A connected pair of stream sockets for a link (close-on-exec): fds[0] the parent's, fds[1] the
// child's. Returns an error, or "".
[[nodiscard]] std::string make_drive_link_sockets(std::array<int, 2>& fds);

}  // namespace vforce::sim
