#include <csignal>
#include <cstdio>
#include <memory>

#include "commands.hpp"

#if VFORCE_HAVE_SOCKETCAN
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>

#include "drive_child.hpp"
#include "vforce/hal/can/socketcan_transport.hpp"
#include "vforce/sim/remote_drive_link.hpp"
#endif

namespace vforce::sim::cli {

#if VFORCE_HAVE_SOCKETCAN

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal_number) { g_stop_signal = signal_number; }

// SIGTERM and SIGINT end the run normally (the files are written). No SA_RESTART: poll() returns.
void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// The child of --drive-process: drive N alone on its own socket, coupled to the devices' plant
// over link_fd (remote_drive_link.hpp). Ends when the devices do (end of file on the link), on
// SIGTERM, or when they die (PR_SET_PDEATHSIG).
int run_drive_process(const Arguments& args, const setup::Scenario& scenario, int link_fd,
                      std::int64_t clock_start_ns) {
  namespace rig = vforce::hal::canopen::rig;
  (void)prctl(PR_SET_PDEATHSIG, SIGTERM);
  std::signal(SIGINT, SIG_IGN);  // Ctrl-C: the devices end the run, then this process
  install_stop_handlers();
  const vforce::hal::canopen::NodeId node = rig::kDriveNodes[args.drive_process - 1];
  vforce::hal::SocketCanTransport socket;
  const vforce::hal::CanStatus status = socket.open(args.can_interface.c_str(), true);
  if (status != vforce::hal::CanStatus::kOk) {
    const int e = socket.last_errno();
    std::fprintf(stderr, "vforce-sim: drive %u process: cannot open %s with CAN FD: %s (errno %d: %s)\n",
                 static_cast<unsigned>(node), args.can_interface.c_str(), vforce::hal::to_string(status), e,
                 std::strerror(e));
    ::close(link_fd);
    return 2;
  }
  const bool lockstep = args.mode == CanDevicesMode::kLockstep;
  DriveProcessNode drive(
      socket, node, canopen::rig_drive_units(static_cast<std::int32_t>(scenario.encoder.counts_per_rev)),
      link_fd, !lockstep);
  while (!drive.closed() && g_stop_signal == 0) {
    drive.step(monotonic_ns() - clock_start_ns);
    if (drive.closed()) break;
    // The bus only while the drive reads it: a SYNC that waits for the devices holds its frames.
    std::array<pollfd, 2> fds{{{drive.reading_frames() ? socket.native_handle() : -1, POLLIN, 0}, {drive.fd(), POLLIN, 0}}};
    const std::int64_t timeout_ns = lockstep ? 100'000'000 : 1'000'000;
    const timespec timeout{0, static_cast<long>(timeout_ns)};
    if (ppoll(fds.data(), fds.size(), &timeout, nullptr) < 0 && errno != EINTR) break;
    if ((fds[0].revents & (POLLERR | POLLHUP)) != 0) {
      const timespec pause{0, 10'000'000};  // the interface went down: do not spin
      nanosleep(&pause, nullptr);
    }
  }
  return 0;
}

}  // namespace

int devices_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  namespace rig = vforce::hal::canopen::rig;
  // The devices' clock (real time), shared with a drive process.
  const std::int64_t clock_start_ns = monotonic_ns();

  // --drive-process: the child first, before any socket is open here (it opens its own).
  std::unique_ptr<DriveChild> child;
  std::unique_ptr<SocketDriveLink> link;
  std::size_t remote_index = rig::kDeviceCount;  // none
  if (args.drive_process != 0) {
    remote_index = args.drive_process - 1;
    std::array<int, 2> pair{};
    const std::string link_error = make_drive_link_sockets(pair);
    if (!link_error.empty()) {
      std::fprintf(stderr, "vforce-sim: devices: %s\n", link_error.c_str());
      return 2;
    }
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = fork();
    if (pid < 0) {
      std::fprintf(stderr, "vforce-sim: devices: fork: %s\n", std::strerror(errno));
      return 2;
    }
    if (pid == 0) {
      ::close(pair[0]);
      std::exit(run_drive_process(args, scenario, pair[1], clock_start_ns));
    }
    ::close(pair[1]);
    child = std::make_unique<DriveChild>(pid);
    link = std::make_unique<SocketDriveLink>(pair[0], rig::kDriveNodes[remote_index]);
    // Printed with --quiet too: a test kills the drive by this pid.
    std::printf("drive %u process: pid %ld\n", args.drive_process, static_cast<long>(pid));
    std::fflush(stdout);
    if (!link->await_ready()) {
      const std::string how = child->reap(1000);
      std::fprintf(stderr, "vforce-sim: devices: the drive %u process did not start (%s; it %s)\n", args.drive_process,
                   link->lost_reason().c_str(), how.empty() ? "is still running: ended" : how.c_str());
      return 2;
    }
  }

  // One socket per node, as separate devices have: each sees the others' frames, never its own.
  std::array<vforce::hal::SocketCanTransport, rig::kDeviceCount> sockets;
  CanDevicesTransports transports{};
  for (std::size_t i = 0; i < sockets.size(); ++i) {
    if (i == remote_index) continue;  // the child's
    const vforce::hal::CanStatus status = sockets[i].open(args.can_interface.c_str(), true);
    if (status != vforce::hal::CanStatus::kOk) {
      const int e = sockets[i].last_errno();
      std::fprintf(stderr, "vforce-sim: devices: cannot open %s with CAN FD for node %u: %s (errno %d: %s)\n",
                   args.can_interface.c_str(), static_cast<unsigned>(rig::kDeviceNodes[i]),
                   vforce::hal::to_string(status), e, std::strerror(e));
      return 2;
    }
    transports[i] = &sockets[i];
  }

  CanDevicesOptions options;
  options.mode = args.mode;
  options.duration_s = args.duration_s;
  // The summary judges the scenario's run; a longer --duration-s serves the master's orderly stop.
  options.score_duration_s = args.duration_s > 0.0 ? std::min(args.duration_s, scenario.task.duration_s) : 0.0;
  options.timeseries_csv_path = (out_dir / "timeseries.csv").string();
  options.image_path_csv_path = (out_dir / "image_path.csv").string();
  options.keep_records = false;  // the time series is streamed to the file
  options.faults = args.faults;
  options.remote_drive = link.get();
  std::string error;
  const std::unique_ptr<SimCanDevices> devices =
      SimCanDevices::create(scenario, transports, options, error);
  if (!devices) {
    std::fprintf(stderr, "vforce-sim: devices: %s\n", error.c_str());
    return 2;
  }
  const bool lockstep = args.mode == CanDevicesMode::kLockstep;
  if (!args.quiet) {
    std::printf("vforce-sim devices: nodes 1, 2 (drives), 3 (F/T), 4 (camera) on %s, %s; waiting for the master\n",
                args.can_interface.c_str(), lockstep ? "lockstep" : "real time");
    if (child) std::printf("  drive %u runs in process %ld\n", args.drive_process, static_cast<long>(child->pid()));
    std::fflush(stdout);
  }

  install_stop_handlers();
  // The drive process's death, once: said, reaped, and (hung) killed.
  bool child_lost_reported = false;
  const auto check_child = [&] {
    if (!link || link->alive() || child_lost_reported) return;
    child_lost_reported = true;
    std::string how = child->reap(100);
    if (how.empty()) {  // it hangs (no answer in time): make it what it is taken for, dead
      (void)kill(child->pid(), SIGKILL);
      how = "hung, and was killed (SIGKILL)";
      (void)child->reap(1000);
    }
    const auto lost = devices->remote_drive_lost_ns();
    std::fprintf(stderr,
                 "vforce-sim: devices: the drive %u process (pid %ld) is lost at run time %.6f s: %s; the process %s. "
                 "Drive %u is silent from now on\n",
                 args.drive_process, static_cast<long>(child->pid()), lost ? static_cast<double>(*lost) * 1e-9 : 0.0,
                 link->lost_reason().c_str(), how.c_str(), args.drive_process);
  };

  const auto wall_start = std::chrono::steady_clock::now();
  const auto idle_limit = std::chrono::duration<double>(args.idle_timeout_s);
  auto last_master_frame = wall_start;
  std::uint64_t addressed = devices->frames_addressed();
  bool master_seen = false;
  const char* reason = "the duration was simulated";
  if (!lockstep) (void)devices->service_realtime(monotonic_ns() - clock_start_ns);
  devices->power_on();
  check_child();
  const auto local = devices->devices();
  for (;;) {
    if (g_stop_signal != 0) {
      reason = g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM";
      break;
    }
    const std::int64_t now_ns = monotonic_ns() - clock_start_ns;
    if (lockstep) {
      (void)devices->service();
    } else {
      (void)devices->service_realtime(now_ns);
    }
    check_child();
    if (devices->frames_addressed() != addressed) {
      addressed = devices->frames_addressed();
      master_seen = true;
      last_master_frame = std::chrono::steady_clock::now();
    }
    if (devices->finished()) {
      if (devices->diverged()) reason = "the plant diverged";
      break;
    }
    if (lockstep && master_seen && std::chrono::steady_clock::now() - last_master_frame > idle_limit) {
      reason = "the master went quiet (idle timeout)";
      break;
    }
    // Lockstep: wake for frames only (nothing happens between them). Real time: also for the next
    // plant period, and at least every millisecond for the heartbeats.
    std::int64_t timeout_ns = 100'000'000;
    if (!lockstep) {
      timeout_ns = 1'000'000;
      const std::optional<std::int64_t> next = devices->next_advance_ns();
      if (next) timeout_ns = std::min(timeout_ns, std::max<std::int64_t>(0, *next - now_ns));
    }
    // A node's socket only while it reads: one with its SYNC pending holds its frames until the
    // others have theirs (else the poll would return at once, and spin). The drive process's link
    // too, while it is up.
    std::array<pollfd, rig::kDeviceCount + 1> fds{};
    for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
      const bool reading = i != remote_index && !local[i]->sync_pending();
      fds[i] = {reading ? sockets[i].native_handle() : -1, POLLIN, 0};
    }
    fds[rig::kDeviceCount] = {link && link->alive() ? link->fd() : -1, POLLIN, 0};
    const timespec timeout{static_cast<time_t>(timeout_ns / 1'000'000'000), static_cast<long>(timeout_ns % 1'000'000'000)};
    const int ready = ppoll(fds.data(), fds.size(), &timeout, nullptr);
    if (ready < 0 && errno != EINTR) {
      std::fprintf(stderr, "vforce-sim: devices: poll: %s\n", std::strerror(errno));
      reason = "poll failed";
      break;
    }
    bool socket_error = false;
    for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
      if ((fds[i].revents & POLLNVAL) != 0) {
        reason = "a socket was closed";
        socket_error = true;
      }
    }
    if (socket_error) break;
    for (std::size_t i = 0; i < rig::kDeviceCount; ++i) {
      if ((fds[i].revents & (POLLERR | POLLHUP)) != 0) {
        // The interface went down or vanished: receive() reports it; do not spin meanwhile.
        const timespec pause{0, 10'000'000};
        nanosleep(&pause, nullptr);
        break;
      }
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  error = devices->finish();
  if (child) child->stop();  // before the files: nothing of it runs on
  if (!error.empty()) {
    std::fprintf(stderr, "vforce-sim: devices: %s\n", error.c_str());
    return 2;
  }
  if (!write_summary(args, out_dir, devices->summary_json(wall_s))) return 2;
  if (!args.quiet) {
    std::fputs(devices->summary_text(wall_s).c_str(), stdout);
    std::printf("stopped: %s\nresults in %s/\n", reason, out_dir.string().c_str());
  }
  if (devices->diverged()) {
    std::fprintf(stderr, "vforce-sim: the plant diverged at t = %g s\n", devices->summary().sim_time_s);
    return 1;
  }
  return 0;
}

#else

int devices_command(const Arguments&, const setup::Scenario&, const std::filesystem::path&) {
  std::fprintf(stderr, "vforce-sim: devices needs SocketCAN (Linux); this build has none\n");
  return 2;
}

#endif

}  // namespace vforce::sim::cli
