// vforce-sim: runs a scenario in the host simulator, writes its time series and prints a summary;
// or (devices) runs the simulator as the rig's CANopen devices on a SocketCAN interface; or
// (compare) runs scenarios under the printed, the improved and no adaptive law, side by side.
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vforce/sim/can_devices.hpp"
#include "vforce/sim/can_run.hpp"
#include "vforce/sim/figures.hpp"
#include "vforce/sim/lap_figures.hpp"
#include "vforce/sim/law_comparison.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/sweep.hpp"

#if VFORCE_HAVE_SOCKETCAN
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>

#include "vforce/sim/remote_drive_link.hpp"

#include "vforce/hal/can/socketcan_transport.hpp"
#endif

namespace {

constexpr const char* kUsage = R"(usage: vforce-sim [run] [options]
       vforce-sim sweep [options] --draws N --seed K
       vforce-sim devices --can IF [--scenario S] [--out DIR] [--mode lockstep|realtime]
                          [--duration-s X] [--idle-timeout-s X] [--fault SPEC]...
                          [--drive-process N] [--quiet]
       vforce-sim canrun [--scenario S] [--out DIR] [--fault SPEC]... [--frame-loss P]
                         [--loss-seed K] [--garbage-every N] [--realtime [--master-dies-at T]
                         [--master-bus-off-at T]] [--quiet]
       vforce-sim compare [--scenario S]... [--out DIR] [--no-figures] [--quiet]

run (the default): runs one scenario in the host simulator (the true plant, virtual camera and
sensors, the controller in lockstep) and writes into DIR:
  timeseries.csv       one row per control tick (columns: see README.md)
  image_path.csv       the desired image path as the camera sees the true surface [px]
  summary.json         the summary printed at the end
  fig2_image_path.png, fig3_image_error.png, fig4_force.png   (with gnuplot; figures.gp makes them)

sweep: runs the scenario on N true plants drawn uniformly within ±20 % of the nominal one
(l1, l2, m1, m2, a, b, f, θc), writes DIR/sweep.csv (one row per draw) and prints the success
rate (success: within 2 px and 0.5 N over the last 5 s, λ > 0 after 0.5 s, no fault).

devices: runs the scenario's rig as its CANopen devices on the SocketCAN interface IF (CAN FD:
for vcan, `ip link set IF mtu 72`), one socket per node: drives 1 and 2 (CiA 402), the F/T sensor
3, the camera 4, configured by the master as hal/canopen/rig_layout.hpp says. The nodes power on
(boot-up messages) and run until the duration is simulated, SIGTERM/SIGINT, or (lockstep) no
frame for --idle-timeout-s after the master was seen (give the devices a longer --duration-s
than the master, or let the idle timeout end them). Writes into DIR timeseries.csv (one row per
SYNC), image_path.csv (the controller's path: the firmware reads it with --path) and summary.json.
  lockstep (default): the plant stands at t_k when SYNC k arrives and advances by one period per
      SYNC (n when the SYNC counter jumps by n), with the torque the drives apply; device time is
      simulated time, so a run is deterministic. See host_sim/include/vforce/sim/can_devices.hpp.
  realtime: the plant advances one period per period of CLOCK_MONOTONIC after the first SYNC;
      a SYNC latches the current samples.
  With --drive-process N, drive N runs in a child process of its own (its own CAN socket on IF),
  coupled to the plant over a socketpair as a drive's encoder and motor are to its joint; the
  rest runs in the first process. It prints "drive N process: pid P" (also with --quiet), so that
  the drive alone can be killed. See host_sim/include/vforce/sim/remote_drive_link.hpp.

canrun: runs the scenario over CANopen in one process: the firmware's cycle (the CANopen master,
the controller, the supervisor) and the devices above on an in-process virtual CAN bus, in
lockstep: the same frames, in the same order, as vforce-fw with `vforce-sim devices` on vcan.
Writes into DIR timeseries.csv and summary.json (the devices'), image_path.csv and bus.log (the
traffic, candump -L format), and prints the master's and the supervisor's stop reason, if any.

compare: runs each scenario (--scenario repeated; default paper-robust, laps, laps-long, exact)
three ways, everything else as the scenario says: printed (the paper's law: leakage -k W, updates
on s), improved (leakage -k (W - W(0)), updates on s without its normal part) and frozen (the
improved scenario with every weight held at its initial value), on all cores. Prints a Markdown
table of the errors over the last 5 s and in the first and last lap, and writes into DIR (default
results/compare):
  compare.md           the table
  compare.json         {"<scenario>": {"printed": summary, "improved": ..., "frozen": ...}}
  <scenario>_laps.png  per scenario with laps: each lap's max image and force error, per law
                       (with gnuplot; <scenario>_laps.gp makes it from <scenario>_laps.csv)

options:
  --scenario S         a bundled scenario name (paper, paper-robust, exact, laps, laps-long,
                       hil-realtime) or a .yaml path (default: paper); compare: repeatable
  --out DIR            output folder (default: results/<scenario name>, results/<name>-sweep,
                       results/<name>-devices, results/compare)
  --summary-json PATH  run, devices: also write the summary as JSON to PATH
  --no-figures         run, compare: skip the PNG figures
  --freeze-weights     run, sweep, canrun: hold every weight at its initial value (every
                       adaptation rate and leakage gain 0); the name gets "-frozen"
  --draws N            sweep: number of draws (1 … 100000)
  --seed K             sweep: seed of the draws (a 64-bit unsigned integer)
  --can IF             devices: the SocketCAN interface (e.g. vcan0, can0)
  --mode M             devices: lockstep (default) or realtime
  --duration-s X       devices: run seconds to serve (default: the scenario's task.duration_s); the
                       summary scores at most the scenario's duration
  --idle-timeout-s X   devices, lockstep: stop after X wall seconds without a frame from the
                       master, once it was seen (default 5)
  --fault SPEC         devices, canrun: inject a fault from simulated time T s (repeatable):
                         hb-stop:N@T      node N stops its heartbeats
                         silent:N@T       node N sends and reads nothing (a dead process)
                         drive-fault:N@T  drive N (1, 2) raises a fault: EMCY, zero torque
                         camera-stop@T    the camera sends no more frames
                         camera-hide@T    the feature is out of view (u = v = INT32_MIN)
                         ft-saturate@T    the F/T reading is flagged saturated
                         ft-zero@T        the F/T sensor reads zero force
  --drive-process N    devices: drive N (1 or 2) runs in its own process (see above). The exchange
                       keeps the order of everything: a lockstep run is the one without the option,
                       bit for bit. When the process dies (end of file on the socketpair) or does
                       not answer for 2 s, the drive goes silent (no torque, not waited for: the
                       master sees its PDOs and heartbeats stop), the rest runs on, and the summary
                       says when (drive_process_lost_t_s). The child is ended (SIGTERM, then
                       SIGKILL) and reaped when the devices end; it ends itself if they die.
  --frame-loss P       canrun: each frame is lost with probability P from the first cycle on
  --loss-seed K        canrun: seed of the frame loss (default 1)
  --garbage-every N    canrun: a stranger sends a malformed frame every N cycles
  --realtime           canrun: one clock for master and devices instead of lockstep (SYNC every
                       period, inputs closed half a period later), for the faults that stop SYNC:
  --master-dies-at T   canrun --realtime: the master does nothing from run time T s (killed)
  --master-bus-off-at T  canrun --realtime: the master's controller goes bus-off at T s
  --quiet              print nothing but errors
  --help               this text

exit status: 0 on success (devices: a normal end, including SIGTERM/SIGINT and the idle timeout),
1 when the run diverged (compare: a diverged run is a result, marked in the table), 2 on a bad
argument or scenario file (devices: or an interface that cannot be opened; compare: or a run that
could not start), 3 when the figures could not be made (the data files are written).
)";

struct Arguments {
  bool sweep = false;
  bool compare = false;
  std::vector<std::string> scenarios;  // every --scenario, in order (compare runs them all)
  bool devices = false;
  bool canrun = false;
  double frame_loss = 0.0;
  std::uint64_t loss_seed = 1;
  std::uint32_t garbage_every = 0;
  bool realtime = false;
  double master_dies_at_s = -1.0;
  double master_bus_off_at_s = -1.0;
  std::string can_interface;
  vforce::sim::CanDevicesMode mode = vforce::sim::CanDevicesMode::kLockstep;
  double duration_s = 0.0;  // 0: the scenario's
  double idle_timeout_s = 5.0;
  std::vector<vforce::sim::DeviceFault> faults;
  unsigned drive_process = 0;  // devices: 1 or 2, the drive that runs in a child process; 0 none
  bool has_devices_option = false;
  std::string scenario = "paper";
  std::string out_dir;
  std::string summary_json_path;
  bool figures = true;
  bool freeze_weights = false;
  std::uint32_t draws = 0;
  std::uint64_t seed = 0;
  bool has_seed = false;
  bool quiet = false;
};

// A whole decimal number in [lo, hi]; false for anything else ("12x", "-1", "").
template <typename Unsigned>
bool parse_unsigned(const std::string& text, Unsigned lo, Unsigned hi, Unsigned& out) {
  Unsigned value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < lo || value > hi) return false;
  out = value;
  return true;
}

// A finite number > 0; false for anything else.
bool parse_seconds(const std::string& text, double& out) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value) || value <= 0.0) {
    return false;
  }
  out = value;
  return true;
}

int usage_error(const std::string& message) {
  std::fprintf(stderr, "vforce-sim: %s\n(see vforce-sim --help)\n", message.c_str());
  return 2;
}

bool write_text(const std::string& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
  return static_cast<bool>(file);
}

int run_one(const Arguments& args, const vforce::setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  vforce::sim::RunOptions options;
  options.timeseries_csv_path = (out_dir / "timeseries.csv").string();
  options.image_path_csv_path = (out_dir / "image_path.csv").string();

  // The only clock in the simulator: wall time of the whole run, for the speed figure.
  const auto wall_start = std::chrono::steady_clock::now();
  const vforce::sim::RunResult result = vforce::sim::run_scenario(scenario, options);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (!result.error.empty()) {
    std::fprintf(stderr, "vforce-sim: %s\n", result.error.c_str());
    return 2;
  }

  const std::string json = vforce::sim::summary_json(result.summary, wall_s);
  if (!write_text((out_dir / "summary.json").string(), json) ||
      (!args.summary_json_path.empty() && !write_text(args.summary_json_path, json))) {
    std::fprintf(stderr, "vforce-sim: cannot write the summary\n");
    return 2;
  }
  if (!args.quiet) {
    std::fputs(vforce::sim::summary_text(result.summary, wall_s).c_str(), stdout);
    std::printf("results in %s/\n", out_dir.string().c_str());
  }
  if (result.summary.diverged) {
    std::fprintf(stderr, "vforce-sim: the run diverged at t = %g s\n", result.summary.sim_time_s);
    return 1;
  }
  if (args.figures) {
    const vforce::sim::FigureResult figures = vforce::sim::write_figures(out_dir.string(), scenario.name);
    if (!figures.error.empty()) {
      std::fprintf(stderr, "vforce-sim: figures: %s\n", figures.error.c_str());
      return 3;
    }
    if (!args.quiet) {
      for (const std::string& png : figures.written) std::printf("figure %s\n", png.c_str());
    }
  }
  return 0;
}

int run_sweep(const Arguments& args, const vforce::setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  vforce::sim::SweepOptions options;
  options.draws = args.draws;
  options.seed = args.seed;
  options.csv_path = (out_dir / "sweep.csv").string();
  const vforce::sim::SweepResult result = vforce::sim::run_sweep(scenario, options);
  if (!result.error.empty()) {
    std::fprintf(stderr, "vforce-sim: sweep: %s\n", result.error.c_str());
    return 2;
  }
  if (!args.quiet) {
    std::fputs(vforce::sim::sweep_summary_text(result, options).c_str(), stdout);
    std::printf("results in %s\n", options.csv_path.c_str());
  }
  return 0;
}

// A probability: a whole number or decimal in [0, 1].
bool parse_probability(const std::string& text, double& out) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(value >= 0.0 && value <= 1.0)) return false;
  out = value;
  return true;
}

int run_canrun(const Arguments& args, const vforce::setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  namespace co = vforce::hal::canopen;
  vforce::sim::CanRunOptions options;
  options.timeseries_csv_path = (out_dir / "timeseries.csv").string();
  options.image_path_csv_path = (out_dir / "image_path.csv").string();
  options.candump_path = (out_dir / "bus.log").string();
  options.faults = args.faults;
  options.frame_loss = args.frame_loss;
  options.seed = args.loss_seed;
  options.garbage_every_cycles = args.garbage_every;
  options.realtime = args.realtime;
  options.master_dies_at_s = args.master_dies_at_s;
  options.master_bus_off_at_s = args.master_bus_off_at_s;
  const auto wall_start = std::chrono::steady_clock::now();
  const vforce::sim::CanRunResult r = vforce::sim::run_can_lockstep(scenario, options);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (!r.error.empty()) {
    std::fprintf(stderr, "vforce-sim: canrun: %s\n", r.error.c_str());
    return 2;
  }
  const std::string json = vforce::sim::summary_json(r.summary, wall_s);
  if (!write_text((out_dir / "summary.json").string(), json) ||
      (!args.summary_json_path.empty() && !write_text(args.summary_json_path, json))) {
    std::fprintf(stderr, "vforce-sim: cannot write the summary\n");
    return 2;
  }
  if (!args.quiet) {
    std::fputs(vforce::sim::summary_text(r.summary, wall_s).c_str(), stdout);
    const co::MasterCounters& c = r.counters;
    std::printf("control ticks %llu, master cycles %llu, frames received %llu, unknown %llu, malformed %llu, "
                "stray SDO %llu, missed PDOs %llu, EMCY %llu\n",
                static_cast<unsigned long long>(r.control_ticks), static_cast<unsigned long long>(c.cycles),
                static_cast<unsigned long long>(c.frames_received), static_cast<unsigned long long>(c.unknown_frames),
                static_cast<unsigned long long>(c.malformed_frames), static_cast<unsigned long long>(c.stray_sdo),
                static_cast<unsigned long long>(c.missed_pdos), static_cast<unsigned long long>(c.emcy_received));
  }
  if (r.master_fault.fault != co::MasterFault::kNone) {
    std::printf("master stopped: %s (node %u, code 0x%08X) at t = %.6f s\n", co::to_string(r.master_fault.fault),
                unsigned{r.master_fault.node}, r.master_fault.code, static_cast<double>(r.master_fault.t_ns) * 1e-9);
  }
  if (r.supervisor.reason != vforce::app::StopReason::kNone) {
    std::printf("supervisor stopped: %s (%s, step %s) at t = %.6f s\n", vforce::app::to_string(r.supervisor.reason),
                vforce::app::to_string(r.supervisor.tick_status), vforce::control::to_string(r.supervisor.step),
                static_cast<double>(r.supervisor.t_ns) * 1e-9);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    if (r.drive_quick_stop_ns[i]) {
      std::printf("drive %zu in quick stop from t = %.6f s\n", i + 1, static_cast<double>(*r.drive_quick_stop_ns[i]) * 1e-9);
    }
  }
  if (!args.quiet) std::printf("results in %s/\n", out_dir.string().c_str());
  return r.summary.diverged ? 1 : 0;
}

bool is_compare_option(std::string_view arg) {
  return arg == "--scenario" || arg == "--out" || arg == "--no-figures" || arg == "--quiet" ||
         arg == "--help" || arg == "-h";
}

int run_compare(const Arguments& args) {
  const std::vector<std::string> names =
      args.scenarios.empty()
          ? std::vector<std::string>{"paper-robust", "laps", "laps-long", "exact"}
          : args.scenarios;
  std::vector<vforce::setup::Scenario> scenarios;
  for (const std::string& name : names) {
    const std::string path = vforce::setup::scenario_file_path(name, VFORCE_SCENARIO_DIR);
    const vforce::setup::ScenarioLoad load = vforce::setup::load_scenario_file(path);
    if (!load.scenario) {
      std::fprintf(stderr, "vforce-sim: %s: %s\n", path.c_str(), load.error.c_str());
      return 2;
    }
    // The name keys compare.json and names the figure's files: two of one name would overwrite.
    for (const vforce::setup::Scenario& earlier : scenarios) {
      if (earlier.name == load.scenario->name)
        return usage_error("compare: two scenarios named '" + earlier.name + "'");
    }
    scenarios.push_back(*load.scenario);
  }
  const std::filesystem::path out_dir = args.out_dir.empty()
                                            ? std::filesystem::path("results") / "compare"
                                            : std::filesystem::path(args.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return usage_error("cannot create " + out_dir.string() + ": " + ec.message());

  const std::vector<vforce::sim::LawRun> runs = vforce::sim::compare_laws(scenarios);
  const std::string table = vforce::sim::comparison_markdown(runs);
  if (!write_text((out_dir / "compare.md").string(), table) ||
      !write_text((out_dir / "compare.json").string(), vforce::sim::comparison_json(runs))) {
    std::fprintf(stderr, "vforce-sim: compare: cannot write into %s\n", out_dir.string().c_str());
    return 2;
  }
  if (!args.quiet) std::fputs(table.c_str(), stdout);
  bool failed = false;
  for (const vforce::sim::LawRun& run : runs) {
    if (run.error.empty()) continue;
    std::fprintf(stderr, "vforce-sim: compare: %s, %s: %s\n", run.scenario.c_str(),
                 vforce::sim::law_name(run.law), run.error.c_str());
    failed = true;
  }
  if (failed) return 2;
  if (args.figures) {
    const vforce::sim::FigureResult figures =
        vforce::sim::write_lap_figures(out_dir.string(), runs);
    if (!figures.error.empty()) {
      std::fprintf(stderr, "vforce-sim: figures: %s\n", figures.error.c_str());
      return 3;
    }
    if (!args.quiet) {
      for (const std::string& png : figures.written) std::printf("figure %s\n", png.c_str());
    }
  }
  if (!args.quiet) std::printf("results in %s/\n", out_dir.string().c_str());
  return 0;
}

#if VFORCE_HAVE_SOCKETCAN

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

// The drive's child process as the devices hold it: reaped when it dies, ended when they end.
class DriveChild {
 public:
  explicit DriveChild(pid_t pid) : pid_(pid) {}
  ~DriveChild() { stop(); }
  DriveChild(const DriveChild&) = delete;
  DriveChild& operator=(const DriveChild&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  // Reaps it if it has ended, waiting at most wait_ms for that: how it ended ("was killed by
  // signal 9 (SIGKILL)", "ended with exit status 0"), or "" (still running).
  std::string reap(int wait_ms) {
    for (int waited = 0; !reaped_; ++waited) {
      const pid_t r = waitpid(pid_, &status_, WNOHANG);
      if (r == pid_ || (r < 0 && errno != EINTR)) {
        reaped_ = true;
        if (r < 0) status_ = -1;
        break;
      }
      if (waited >= wait_ms) return "";
      const timespec pause{0, 1'000'000};
      nanosleep(&pause, nullptr);
    }
    if (status_ < 0) return "is gone";
    if (WIFSIGNALED(status_)) {
      const int sig = WTERMSIG(status_);
      return "was killed by signal " + std::to_string(sig) +
             (sig == SIGKILL ? " (SIGKILL)" : (sig == SIGTERM ? " (SIGTERM)" : ""));
    }
    return "ended with exit status " + std::to_string(WEXITSTATUS(status_));
  }
  // SIGTERM, up to 1 s for it to end, then SIGKILL; reaped either way.
  void stop() {
    if (reaped_) return;
    (void)kill(pid_, SIGTERM);
    if (!reap(1000).empty()) return;
    (void)kill(pid_, SIGKILL);
    while (reap(1000).empty()) {
    }
  }

 private:
  pid_t pid_;
  bool reaped_ = false;
  int status_ = 0;
};

// The child of --drive-process: drive N alone on its own socket, coupled to the devices' plant
// over link_fd (remote_drive_link.hpp). Ends when the devices do (end of file on the link), on
// SIGTERM, or when they die (PR_SET_PDEATHSIG).
int run_drive_process(const Arguments& args, const vforce::setup::Scenario& scenario, int link_fd,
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
  const bool lockstep = args.mode == vforce::sim::CanDevicesMode::kLockstep;
  vforce::sim::DriveProcessNode drive(
      socket, node, vforce::sim::canopen::rig_drive_units(static_cast<std::int32_t>(scenario.encoder.counts_per_rev)),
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

int run_devices(const Arguments& args, const vforce::setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  namespace rig = vforce::hal::canopen::rig;
  // The devices' clock (real time), shared with a drive process.
  const std::int64_t clock_start_ns = monotonic_ns();

  // --drive-process: the child first, before any socket is open here (it opens its own).
  std::unique_ptr<DriveChild> child;
  std::unique_ptr<vforce::sim::SocketDriveLink> link;
  std::size_t remote_index = rig::kDeviceCount;  // none
  if (args.drive_process != 0) {
    remote_index = args.drive_process - 1;
    std::array<int, 2> pair{};
    const std::string link_error = vforce::sim::make_drive_link_sockets(pair);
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
    link = std::make_unique<vforce::sim::SocketDriveLink>(pair[0], rig::kDriveNodes[remote_index]);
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
  vforce::sim::CanDevicesTransports transports{};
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

  vforce::sim::CanDevicesOptions options;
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
  const std::unique_ptr<vforce::sim::SimCanDevices> devices =
      vforce::sim::SimCanDevices::create(scenario, transports, options, error);
  if (!devices) {
    std::fprintf(stderr, "vforce-sim: devices: %s\n", error.c_str());
    return 2;
  }
  const bool lockstep = args.mode == vforce::sim::CanDevicesMode::kLockstep;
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
  const std::string json = devices->summary_json(wall_s);
  if (!write_text((out_dir / "summary.json").string(), json) ||
      (!args.summary_json_path.empty() && !write_text(args.summary_json_path, json))) {
    std::fprintf(stderr, "vforce-sim: cannot write the summary\n");
    return 2;
  }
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

int run_devices(const Arguments&, const vforce::setup::Scenario&, const std::filesystem::path&) {
  std::fprintf(stderr, "vforce-sim: devices needs SocketCAN (Linux); this build has none\n");
  return 2;
}

#endif

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  int first = 1;
  if (argc > 1 && std::string_view(argv[1]) == "sweep") {
    args.sweep = true;
    first = 2;
  } else if (argc > 1 && std::string_view(argv[1]) == "devices") {
    args.devices = true;
    first = 2;
  } else if (argc > 1 && std::string_view(argv[1]) == "canrun") {
    args.canrun = true;
    first = 2;
  } else if (argc > 1 && std::string_view(argv[1]) == "compare") {
    args.compare = true;
    first = 2;
  } else if (argc > 1 && std::string_view(argv[1]) == "run") {
    first = 2;
  }
  for (int i = first; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (args.compare && !is_compare_option(arg)) {
      return usage_error("compare takes --scenario, --out, --no-figures and --quiet only, not '" +
                         std::string(arg) + "'");
    }
    std::string text;
    const auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--scenario") {
      if (!value(args.scenario)) return usage_error("--scenario needs a name or a path");
      args.scenarios.push_back(args.scenario);
    } else if (arg == "--out") {
      if (!value(args.out_dir)) return usage_error("--out needs a folder");
    } else if (arg == "--summary-json") {
      if (!value(args.summary_json_path)) return usage_error("--summary-json needs a path");
    } else if (arg == "--no-figures") {
      args.figures = false;
    } else if (arg == "--freeze-weights") {
      args.freeze_weights = true;
    } else if (arg == "--draws") {
      if (!value(text) || !parse_unsigned<std::uint32_t>(text, 1, 100000, args.draws)) {
        return usage_error("--draws needs a whole number in [1, 100000]");
      }
    } else if (arg == "--seed") {
      if (!value(text) || !parse_unsigned<std::uint64_t>(text, 0, std::numeric_limits<std::uint64_t>::max(), args.seed)) {
        return usage_error("--seed needs an unsigned 64-bit integer");
      }
      args.has_seed = true;
    } else if (arg == "--can") {
      if (!value(args.can_interface) || args.can_interface.empty()) return usage_error("--can needs an interface name");
      args.has_devices_option = true;
    } else if (arg == "--mode") {
      if (!value(text)) return usage_error("--mode needs lockstep or realtime");
      if (text == "lockstep") {
        args.mode = vforce::sim::CanDevicesMode::kLockstep;
      } else if (text == "realtime") {
        args.mode = vforce::sim::CanDevicesMode::kRealtime;
      } else {
        return usage_error("--mode needs lockstep or realtime, not '" + text + "'");
      }
      args.has_devices_option = true;
    } else if (arg == "--duration-s") {
      if (!value(text) || !parse_seconds(text, args.duration_s)) return usage_error("--duration-s needs a number of seconds > 0");
      args.has_devices_option = true;
    } else if (arg == "--idle-timeout-s") {
      if (!value(text) || !parse_seconds(text, args.idle_timeout_s)) {
        return usage_error("--idle-timeout-s needs a number of seconds > 0");
      }
      args.has_devices_option = true;
    } else if (arg == "--drive-process") {
      if (!value(text) || !parse_unsigned<unsigned>(text, 1, 2, args.drive_process)) {
        return usage_error("--drive-process needs a drive node: 1 or 2");
      }
      args.has_devices_option = true;
    } else if (arg == "--fault") {
      if (!value(text)) return usage_error("--fault needs a spec, e.g. hb-stop:1@2.0");
      const vforce::sim::DeviceFaultParse fault = vforce::sim::parse_device_fault(text);
      if (!fault.fault) return usage_error("--fault " + fault.error);
      args.faults.push_back(*fault.fault);
    } else if (arg == "--frame-loss") {
      if (!value(text) || !parse_probability(text, args.frame_loss)) return usage_error("--frame-loss needs a probability in [0, 1]");
    } else if (arg == "--loss-seed") {
      if (!value(text) || !parse_unsigned<std::uint64_t>(text, 0, std::numeric_limits<std::uint64_t>::max(), args.loss_seed)) {
        return usage_error("--loss-seed needs an unsigned 64-bit integer");
      }
    } else if (arg == "--realtime") {
      args.realtime = true;
    } else if (arg == "--master-dies-at") {
      if (!value(text) || !parse_seconds(text, args.master_dies_at_s)) return usage_error("--master-dies-at needs a time in s > 0");
    } else if (arg == "--master-bus-off-at") {
      if (!value(text) || !parse_seconds(text, args.master_bus_off_at_s)) return usage_error("--master-bus-off-at needs a time in s > 0");
    } else if (arg == "--garbage-every") {
      if (!value(text) || !parse_unsigned<std::uint32_t>(text, 1, 1000000, args.garbage_every)) {
        return usage_error("--garbage-every needs a whole number in [1, 1000000]");
      }
    } else if (arg == "--quiet") {
      args.quiet = true;
    } else {
      return usage_error("unknown argument '" + std::string(arg) + "'");
    }
  }
  if (args.sweep && (args.draws == 0 || !args.has_seed)) return usage_error("sweep needs --draws N and --seed K");
  if (!args.sweep && (args.draws != 0 || args.has_seed)) return usage_error("--draws and --seed are for sweep");
  if (!args.canrun && (args.frame_loss > 0.0 || args.garbage_every > 0 || args.realtime)) {
    return usage_error("--frame-loss, --garbage-every and --realtime are for canrun");
  }
  if (!args.realtime && (args.master_dies_at_s >= 0.0 || args.master_bus_off_at_s >= 0.0)) {
    return usage_error("--master-dies-at and --master-bus-off-at need --realtime");
  }
  if (!args.devices && args.has_devices_option) {
    return usage_error("--can, --mode, --duration-s, --idle-timeout-s and --drive-process are for devices");
  }
  if (!args.devices && !args.canrun && !args.faults.empty()) return usage_error("--fault is for devices and canrun");
  if (args.devices && args.can_interface.empty()) return usage_error("devices needs --can IF (e.g. --can vcan0)");
  if (args.devices && args.freeze_weights)
    return usage_error("--freeze-weights is for run, sweep and canrun");
  if (args.compare) return run_compare(args);

  const std::string path = vforce::setup::scenario_file_path(args.scenario, VFORCE_SCENARIO_DIR);
  const vforce::setup::ScenarioLoad load = vforce::setup::load_scenario_file(path);
  if (!load.scenario) {
    std::fprintf(stderr, "vforce-sim: %s: %s\n", path.c_str(), load.error.c_str());
    return 2;
  }
  const vforce::setup::Scenario scenario =
      args.freeze_weights ? vforce::setup::with_frozen_weights(*load.scenario) : *load.scenario;

  const char* suffix = args.sweep ? "-sweep" : (args.devices ? "-devices" : (args.canrun ? "-can" : ""));
  const std::filesystem::path out_dir = args.out_dir.empty() ? std::filesystem::path("results") / (scenario.name + suffix)
                                                             : std::filesystem::path(args.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return usage_error("cannot create " + out_dir.string() + ": " + ec.message());
  if (args.devices) return run_devices(args, scenario, out_dir);
  if (args.canrun) return run_canrun(args, scenario, out_dir);
  return args.sweep ? run_sweep(args, scenario, out_dir) : run_one(args, scenario, out_dir);
}
