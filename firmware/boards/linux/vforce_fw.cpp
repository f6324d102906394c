// vforce-fw: the controller as a Linux application on a SocketCAN bus: the CANopen master of the
// rig (two CiA 402 drives, the F/T sensor, the camera), the paper's task and the supervisor, one
// cycle per SYNC. Configured by two files the host tools write (vforce-config): the task file and
// the weight blob, decoded and checked by the core's allocation-free readers. The start-up
// (arguments, reading the files) may allocate; the cycle loop does not.
#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vforce/app/configured_task.hpp"
#include "vforce/app/rig_cycle.hpp"
#include "vforce/app/task_config_file.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/hal/can/socketcan_transport.hpp"

namespace {

namespace app = vforce::app;
namespace co = vforce::hal::canopen;

constexpr const char* kUsage = R"(usage: vforce-fw --can IF --task FILE --weights FILE [options]

Runs the controller over CANopen on the SocketCAN interface IF (CAN FD: the interface needs MTU
72): NMT reset and boot-up wait, configuration of every node by SDO (PDO mappings, heartbeats,
cyclic synchronous torque mode 0x6060 = 10), NMT start, the CiA 402 enable sequence, then one
control cycle per SYNC: the drives' and the F/T sensor's TPDOs and the camera's newest frame in,
the paper's adaptive law, the torque out in the drives' RPDOs. Any fault (a heartbeat lost, an
EMCY, a PDO missing 3 cycles, a drive leaving Operation Enabled, bus-off, a device stale or
saturated, the feature out of view, a non-finite value, the contact lost) stops every drive at once
(zero torque and quick stop) and is reported.

options:
  --can IF             SocketCAN interface (e.g. vcan0, can0)
  --can-socket N       instead of --can: the inherited descriptor N, a CAN FD raw socket already
                       bound and configured as vforce-fw would (frames, error frames, timestamps;
                       e.g. by vforce-can-socket, for an emulator that cannot set CAN socket options)
  --task FILE          the task file (format VFTC 1, CRC-32): the controller's gains and limits,
                       its scalar type, the desired image path, the speed and force profiles, the
                       nominal surface normal, the control period and the run's duration; written
                       on the host by vforce-config from a scenario
  --weights FILE       the initial network weights (format VFWT 1, CRC-32), written by
                       vforce-config (or vforce-fit)
  --mode M             lockstep (default): a cycle ends when every synchronous PDO is in (the
                       simulated devices advance the plant on SYNC; runs are deterministic), time
                       is k·T; realtime: SYNC every T on CLOCK_MONOTONIC (absolute
                       clock_nanosleep), the inputs are taken at T/2
  --duration-s X       control time to run once the drives are enabled (default: the task file's)
  --log CSV            write one row per control tick (t, status, τ, λ, x_d, …) at the end; kept in
                       memory meanwhile, for runs of at most 1,000,000 ticks
  --lockstep-timeout-s X   lockstep: wall time to wait for a cycle's PDOs before it counts as
                       missed (default 0.5)
  --boot-timeout-s X   start-up: every node must report boot-up within X s (default 2)
  --sdo-timeout-s X    start-up: each SDO transfer must be answered within X s (default 0.1)
  --stay-after-stop    after a fault stop, keep the bus alive (SYNC, heartbeat, the quick stop
                       every cycle) for the rest of the duration or until a signal, as the firmware
                       on a board does, instead of exiting
  --bitrate BPS         the bus's nominal bit rate, for the budget check (default 1000000)
  --data-bitrate BPS    its CAN FD data bit rate (default 5000000); a configuration whose
                       worst-case bus load is above 80 % is refused (exit 2)
  --stale-cycles N      cycles a synchronous PDO may be missing in a row (default 3)
  --heartbeat-ms P     every node's heartbeat period, the master's too (default 10)
  --heartbeat-timeout-ms C   a node, or for the devices the master, is lost after C ms without a
                       heartbeat (default 30; at least 2·P)
  --quiet              print nothing but errors and the stop reason
  --help               this text

SCHED_FIFO (priority 80) and mlockall are requested; without the privilege a warning is printed
and the loop runs anyway.

exit status: 0 the run ended normally (the drives are quick-stopped at the end); 2 a bad
argument, task file or weight file; 3 the interface could not be opened; 4 start-up failed (boot-up,
SDO, enable); 5 a fault stopped the run (its reason is printed); 6 terminated by a signal.
)";

// The per-tick log is kept in memory during the run (the loop does not write files): at most this
// many ticks (about 56 MB; 16.7 minutes at 1 kHz). A longer run with --log is refused at start.
constexpr std::uint64_t kMaxLogTicks = 1'000'000;

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int signal) { g_signal = signal; }

struct Arguments {
  std::string can;
  int can_socket = -1;  // --can-socket
  std::string task_path;
  std::string weights_path;
  bool lockstep = true;
  double duration_s = -1.0;
  std::string log_path;
  double lockstep_timeout_s = 0.5;
  co::MasterConfig master;  // the bus options; the period comes from the task file
  bool stay_after_stop = false;
  bool quiet = false;
};

bool parse_count(std::string_view text, std::uint32_t lo, std::uint32_t hi, std::uint32_t& out) {
  const char* end = text.data() + text.size();
  std::uint32_t value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || value < lo || value > hi) return false;
  out = value;
  return true;
}

int usage_error(const std::string& message) {
  std::fprintf(stderr, "vforce-fw: %s\n(see vforce-fw --help)\n", message.c_str());
  return 2;
}

bool parse_double(std::string_view text, double& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end && out == out;
}

// Returns 0 when parsed, -1 for --help, else an exit status.
int parse(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    std::string v;
    if (arg == "--help" || arg == "-h") return -1;
    if (arg == "--quiet") {
      a.quiet = true;
    } else if (arg == "--stay-after-stop") {
      a.stay_after_stop = true;
    } else if (arg == "--can") {
      if (!value(a.can) || a.can.empty()) return usage_error("--can needs an interface name");
    } else if (arg == "--can-socket") {
      std::uint32_t n = 0;
      if (!value(v) || !parse_count(v, 0, 1000, n)) return usage_error("--can-socket must be a descriptor number in [0, 1000]");
      a.can_socket = static_cast<int>(n);
    } else if (arg == "--task") {
      if (!value(a.task_path) || a.task_path.empty()) return usage_error("--task needs a file");
    } else if (arg == "--weights") {
      if (!value(a.weights_path) || a.weights_path.empty()) return usage_error("--weights needs a file");
    } else if (arg == "--log") {
      if (!value(a.log_path) || a.log_path.empty()) return usage_error("--log needs a file");
    } else if (arg == "--mode") {
      if (!value(v) || (v != "lockstep" && v != "realtime")) return usage_error("--mode must be lockstep or realtime");
      a.lockstep = v == "lockstep";
    } else if (arg == "--duration-s") {
      if (!value(v) || !parse_double(v, a.duration_s) || a.duration_s <= 0.0 || a.duration_s > 1e6) {
        return usage_error("--duration-s must be a number of seconds > 0");
      }
    } else if (arg == "--bitrate" || arg == "--data-bitrate") {
      double bps = 0.0;
      if (!value(v) || !parse_double(v, bps) || !(bps > 0.0) || bps > 1e8) {
        return usage_error(std::string(arg) + " must be a bit rate in bit/s");
      }
      (arg == "--bitrate" ? a.master.nominal_bitrate_bps : a.master.data_bitrate_bps) = bps;
    } else if (arg == "--stale-cycles") {
      std::uint32_t n = 0;
      if (!value(v) || !parse_count(v, 1, 100, n)) return usage_error("--stale-cycles must be a whole number in [1, 100]");
      a.master.stale_cycles = n;
    } else if (arg == "--heartbeat-ms") {
      std::uint32_t n = 0;
      if (!value(v) || !parse_count(v, 1, 30000, n)) return usage_error("--heartbeat-ms must be a whole number in [1, 30000]");
      a.master.heartbeat_producer_ms = static_cast<std::uint16_t>(n);
    } else if (arg == "--heartbeat-timeout-ms") {
      std::uint32_t n = 0;
      if (!value(v) || !parse_count(v, 2, 65535, n)) return usage_error("--heartbeat-timeout-ms must be a whole number in [2, 65535]");
      a.master.heartbeat_consumer_ms = static_cast<std::uint16_t>(n);
    } else if (arg == "--sdo-timeout-s") {
      double seconds = 0.0;
      if (!value(v) || !parse_double(v, seconds) || !(seconds > 0.0) || seconds > 60.0) {
        return usage_error("--sdo-timeout-s must be in (0, 60]");
      }
      a.master.sdo_timeout_ns = static_cast<std::int64_t>(seconds * 1e9);
    } else if (arg == "--boot-timeout-s") {
      double seconds = 0.0;
      if (!value(v) || !parse_double(v, seconds) || !(seconds > 0.0) || seconds > 3600.0) {
        return usage_error("--boot-timeout-s must be in (0, 3600]");
      }
      a.master.boot_timeout_ns = static_cast<std::int64_t>(seconds * 1e9);
    } else if (arg == "--lockstep-timeout-s") {
      if (!value(v) || !parse_double(v, a.lockstep_timeout_s) || a.lockstep_timeout_s <= 0.0 ||
          a.lockstep_timeout_s > 60.0) {
        return usage_error("--lockstep-timeout-s must be in (0, 60]");
      }
    } else {
      return usage_error("unknown argument '" + std::string(arg) + "'");
    }
  }
  if (a.can.empty() == (a.can_socket < 0)) return usage_error("--can is required (or --can-socket, not both)");
  if (a.task_path.empty()) return usage_error("--task is required");
  if (a.weights_path.empty()) return usage_error("--weights is required");
  return 0;
}

// Reads a regular file of at most `capacity` bytes into buffer (a device, a pipe or a larger file
// is refused, so reading ends and memory stays bounded). "" on success, else the reason.
std::string read_small_file(const std::string& file, std::uint8_t* buffer, std::size_t capacity, std::size_t& size) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "cannot open " + file + ": " + std::strerror(errno);
  struct stat st {};
  std::string error;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    error = file + ": not a regular file";
  } else if (static_cast<std::uintmax_t>(st.st_size) > capacity) {
    error = file + ": " + std::to_string(st.st_size) + " bytes; at most " + std::to_string(capacity) + " expected";
  } else {
    size = 0;
    while (size <= capacity) {
      const ssize_t n = ::read(fd, buffer + size, capacity - size);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        error = "cannot read " + file + ": " + std::strerror(errno);
        break;
      }
      if (n == 0) break;
      size += static_cast<std::size_t>(n);
      if (size == capacity) {
        std::uint8_t extra = 0;  // grew while being read: still refused
        if (::read(fd, &extra, 1) > 0) error = file + ": more than " + std::to_string(capacity) + " bytes";
        break;
      }
    }
  }
  ::close(fd);
  return error;
}

// What a refused set-up means, in the task file's keys.
std::string setup_error(const app::ConfiguredTaskStatus& status, const vforce::control::ConfigCheck& check,
                        const app::TaskConfig& config, const char* outside_fixed_point) {
  if (status.weights != vforce::control::WeightBlobStatus::kOk) {
    return std::string("--weights: ") + vforce::control::weight_blob_status_name(status.weights);
  }
  switch (status.setup) {
    case app::SetupStatus::kOk: return "";
    case app::SetupStatus::kInvalidConfig: return std::string("--task: controller.") + check.key + ": " + check.reason;
    case app::SetupStatus::kBadWeights:
      return "--weights: the initial weights lie outside the task file's projection bounds (controller.bounds_*)";
    case app::SetupStatus::kBadPath: return "--task: path: the image path is too long or not monotonic in u";
    case app::SetupStatus::kBadForceProfile:
      return "--task: task.lambda_d_*: the force profile must not ask the tool to pull (offset >= amplitude)";
    case app::SetupStatus::kBadPeriod: return "--task: task.control_period_s: must be > 0";
    case app::SetupStatus::kBadSampleLimits:
      return std::string("--task: task.") + app::check(config.task.limits) + ": must be finite and > 0";
    case app::SetupStatus::kBadSupervision:
      return std::string("--task: supervision.") + app::check(config.supervision) + ": out of range";
    case app::SetupStatus::kOutsideFixedPoint:
      return outside_fixed_point != nullptr
                 ? std::string("--task: ") + outside_fixed_point + ": beyond the fixed-point controller's range (|x| < 8.4e6)"
                 : std::string("--weights: an initial weight beyond the fixed-point controller's range (|x| < 8.4e6)");
  }
  return "unknown set-up error";
}

// VmHWM of /proc/self/status: the peak resident set, in kB (-1 when unknown).
long peak_resident_kb() {
  std::FILE* status = std::fopen("/proc/self/status", "r");
  if (status == nullptr) return -1;
  char line[256];
  long kb = -1;
  while (std::fgets(line, sizeof line, status) != nullptr) {
    if (std::strncmp(line, "VmHWM:", 6) == 0) kb = std::strtol(line + 6, nullptr, 10);
  }
  std::fclose(status);
  return kb;
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<decltype(ts.tv_sec)>(t_ns / 1'000'000'000);  // 32 bits on armhf: 68 years
  ts.tv_nsec = static_cast<decltype(ts.tv_nsec)>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && g_signal == 0) {
  }
}

// Waits until the socket has a frame or wall time reaches deadline_ns.
void wait_readable(int fd, std::int64_t deadline_ns) {
  const std::int64_t left_ns = deadline_ns - monotonic_ns();
  if (left_ns <= 0) return;
  pollfd p{fd, POLLIN, 0};
  (void)::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left_ns / 1'000'000 + 1, 100)));
}

void request_realtime(bool quiet) {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::fprintf(stderr, "vforce-fw: warning: mlockall failed (%s): page faults may delay cycles\n", std::strerror(errno));
  }
  sched_param param{};
  param.sched_priority = 80;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    std::fprintf(stderr, "vforce-fw: warning: SCHED_FIFO refused (%s): running at normal priority\n",
                 std::strerror(errno));
  } else if (!quiet) {
    std::printf("vforce-fw: SCHED_FIFO priority 80\n");
  }
}

// Per-stage timing of the cycle, with maxima [ns of CLOCK_MONOTONIC].
struct StageTiming {
  std::int64_t input_wait_max_ns = 0;  // SYNC sent → inputs complete (or deadline)
  std::int64_t compute_max_ns = 0;     // close inputs, task, supervisor, RPDOs
  std::int64_t compute_sum_ns = 0;
  std::int64_t late_max_ns = 0;  // real time: how late the cycle started
  std::uint64_t cycles = 0;
  std::uint64_t incomplete = 0;  // cycles that ended without every PDO
};

struct LogRow {
  double t_s, tau1_nm, tau2_nm, lambda_n, lambda_d_n, xd_u_px, xd_v_px;
  app::TickStatus status;
};

// The log: one row per control tick, each number in the shortest text that reads back to the
// same double (equal runs give byte-equal logs, on every target).
bool write_log(const std::string& file, const std::vector<LogRow>& log) {
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (out == nullptr) return false;
  std::fputs("t_s,tau1_nm,tau2_nm,lambda_meas_n,lambda_d_n,xd_u_px,xd_v_px,status\n", out);
  char text[40];
  for (const LogRow& r : log) {
    const double values[] = {r.t_s, r.tau1_nm, r.tau2_nm, r.lambda_n, r.lambda_d_n, r.xd_u_px, r.xd_v_px,
                             static_cast<double>(static_cast<int>(r.status))};
    for (std::size_t i = 0; i < std::size(values); ++i) {
      if (i > 0) std::fputc(',', out);
      const auto end = std::to_chars(text, text + sizeof text, values[i]).ptr;
      std::fwrite(text, 1, static_cast<std::size_t>(end - text), out);
    }
    std::fputc('\n', out);
  }
  const bool ok = std::ferror(out) == 0;
  return std::fclose(out) == 0 && ok;
}

template <typename Scalar>
int run(const Arguments& args, const app::TaskConfig& task_config, const std::vector<std::uint8_t>& weight_blob) {
  const auto task = std::make_unique<app::ConfiguredTask<Scalar>>();
  const app::ConfiguredTaskStatus set_up = task->init(task_config, weight_blob.data(), weight_blob.size());
  if (!set_up.ok()) {
    std::fprintf(stderr, "vforce-fw: %s\n", setup_error(set_up, task->task().controller().config_check(), task_config, task->outside_fixed_point()).c_str());
    return 2;
  }
  co::MasterConfig config = args.master;
  config.period_ns = static_cast<std::int64_t>(std::llround(task_config.task.control_period_s * 1e9));
  const co::MasterConfigCheck check = co::check(config);
  if (!check.ok()) {
    std::fprintf(stderr, "vforce-fw: %s: %s", std::string_view(check.key) == "period_ns" ? "task.control_period_s" : check.key,
                 check.reason);
    if (check.bus_load > 0.0) std::fprintf(stderr, " (%.2f %%)", check.bus_load * 100.0);
    std::fputc('\n', stderr);
    return 2;
  }
  if (!args.quiet) {
    std::printf("vforce-fw: worst-case bus load %.2f %% at %.0f Hz on CAN FD %.0f/%.0f kbit/s (budget 80 %%)\n",
                check.bus_load * 100.0, 1e9 / static_cast<double>(config.period_ns), config.nominal_bitrate_bps * 1e-3,
                config.data_bitrate_bps * 1e-3);
  }
  const double duration_s = args.duration_s > 0.0 ? args.duration_s : task_config.duration_s;
  const auto control_ticks = static_cast<std::uint64_t>(std::llround(duration_s / task_config.task.control_period_s)) + 1;
  // Reserved before the bus is opened and the loop runs (which never reallocates); only for --log,
  // whose length main() has bounded.
  const bool logging = !args.log_path.empty();
  std::vector<LogRow> log;
  if (logging) log.reserve(static_cast<std::size_t>(control_ticks));
  vforce::hal::SocketCanTransport bus;
  const auto opened = args.can_socket >= 0 ? bus.adopt(args.can_socket, true) : bus.open(args.can.c_str(), true);
  if (opened != vforce::hal::CanStatus::kOk) {
    const std::string what = args.can_socket >= 0 ? "descriptor " + std::to_string(args.can_socket) : args.can;
    std::fprintf(stderr, "vforce-fw: cannot open %s with CAN FD: %s (errno %d: %s)\n", what.c_str(),
                 vforce::hal::to_string(opened), bus.last_errno(), std::strerror(bus.last_errno()));
    return 3;
  }
  using Task = typename app::ConfiguredTask<Scalar>::Task;
  app::RigCycle<Task> rig(bus, task->task(), task->supervision());


  request_realtime(args.quiet);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  // Start-up on the wall clock (SDO and boot-up timeouts are real).
  const std::int64_t origin_ns = monotonic_ns();
  const auto now = [origin_ns] { return monotonic_ns() - origin_ns; };
  if (!rig.start(config, now())) {
    std::fprintf(stderr, "vforce-fw: start-up refused: %s\n", co::to_string(rig.master().fault().fault));
    return 4;
  }
  while (!rig.running() && !rig.stopped() && g_signal == 0) {
    wait_readable(bus.native_handle(), monotonic_ns() + 1'000'000);
    rig.poll(now());
  }
  const auto print_fault = [&rig](const char* when) {
    const co::MasterFaultInfo& f = rig.master().fault();
    std::fprintf(stderr, "vforce-fw: %s: %s (node %u, object 0x%04X:%u, code 0x%08X) at t = %.6f s\n", when,
                 co::to_string(f.fault), unsigned{f.node}, unsigned{f.object.index}, unsigned{f.object.sub}, f.code,
                 static_cast<double>(f.t_ns) * 1e-9);
  };
  if (!rig.running()) {
    if (g_signal != 0) return 6;
    print_fault("start-up failed");
    return 4;
  }
  const double startup_ms = static_cast<double>(now()) * 1e-6;
  if (!args.quiet) {
    std::printf("vforce-fw: every node configured and started in %.1f ms; enabling the drives\n", startup_ms);
  }

  StageTiming timing;
  const std::int64_t period_ns = config.period_ns;
  const std::int64_t first_ns = now();
  const auto lockstep_timeout_ns = static_cast<std::int64_t>(args.lockstep_timeout_s * 1e9);
  std::uint64_t ticks = 0;
  const std::int64_t wall_start_ns = monotonic_ns();
  // Cycles in all: enabling takes a few; a stopped rig staying alive runs the rest of them.
  const std::uint64_t max_cycles = control_ticks + 1000;
  for (std::uint64_t k = 0; ticks < control_ticks && k < max_cycles && g_signal == 0; ++k) {
    const std::int64_t t_k = first_ns + static_cast<std::int64_t>(k) * period_ns;
    if (!args.lockstep) {
      sleep_until(origin_ns + t_k);
      timing.late_max_ns = std::max(timing.late_max_ns, now() - t_k);
    }
    const std::int64_t sync_wall_ns = monotonic_ns();
    rig.begin(t_k);
    const std::int64_t deadline_ns = args.lockstep ? sync_wall_ns + lockstep_timeout_ns : origin_ns + t_k + period_ns / 2;
    rig.poll(args.lockstep ? t_k : now());
    while (!rig.inputs_complete() && monotonic_ns() < deadline_ns && g_signal == 0) {
      wait_readable(bus.native_handle(), deadline_ns);
      rig.poll(args.lockstep ? t_k : now());
    }
    if (!rig.inputs_complete()) ++timing.incomplete;
    const std::int64_t compute_start_ns = monotonic_ns();
    timing.input_wait_max_ns = std::max(timing.input_wait_max_ns, compute_start_ns - sync_wall_ns);
    const auto outcome = rig.complete(t_k);
    const std::int64_t compute_ns = monotonic_ns() - compute_start_ns;
    timing.compute_max_ns = std::max(timing.compute_max_ns, compute_ns);
    timing.compute_sum_ns += compute_ns;
    ++timing.cycles;
    if (outcome.ran_task) {
      ++ticks;
    }
    if (outcome.ran_task && logging) {
      const auto& r = outcome.report;
      log.push_back({static_cast<double>(t_k) * 1e-9, static_cast<double>(r.output.tau_nm(0)),
                     static_cast<double>(r.output.tau_nm(1)), static_cast<double>(r.lambda_n),
                     static_cast<double>(r.lambda_d_n), static_cast<double>(r.xd_px(0)),
                     static_cast<double>(r.xd_px(1)), r.status});
    }
    if (rig.stopped() && !args.stay_after_stop) break;
    if (logging && log.size() == log.capacity()) break;  // never reallocate inside the loop
  }
  const double wall_s = static_cast<double>(monotonic_ns() - wall_start_ns) * 1e-9;

  // The end: every drive to quick stop in the next cycle (its RPDOs are the quick stop), confirmed
  // over two more.
  const bool faulted = rig.stopped();
  for (int extra = 0; extra < 3; ++extra) {
    const std::int64_t t_k = first_ns + static_cast<std::int64_t>(timing.cycles + static_cast<std::uint64_t>(extra)) * period_ns;
    if (!args.lockstep) sleep_until(origin_ns + t_k);
    rig.begin(t_k);
    const std::int64_t deadline_ns = monotonic_ns() + (args.lockstep ? lockstep_timeout_ns : period_ns / 2);
    while (!rig.inputs_complete() && monotonic_ns() < deadline_ns) {
      wait_readable(bus.native_handle(), deadline_ns);
      rig.poll(args.lockstep ? t_k : now());
    }
    if (extra == 0 && !rig.stopped()) rig.drives().quick_stop();
    (void)rig.complete(t_k);
  }

  if (logging && !write_log(args.log_path, log)) std::fprintf(stderr, "vforce-fw: cannot write %s\n", args.log_path.c_str());

  const co::MasterCounters& c = rig.master().counters();
  if (!args.quiet) {
    std::printf("vforce-fw: %llu cycles, %llu control ticks, %.3f s wall (%s)\n",
                static_cast<unsigned long long>(timing.cycles), static_cast<unsigned long long>(ticks), wall_s,
                args.lockstep ? "lockstep" : "real time");
    std::printf("  frames received %llu, unknown %llu, malformed %llu, stray SDO %llu, missed PDOs %llu, "
                "send failures %llu, EMCY %llu\n",
                static_cast<unsigned long long>(c.frames_received), static_cast<unsigned long long>(c.unknown_frames),
                static_cast<unsigned long long>(c.malformed_frames), static_cast<unsigned long long>(c.stray_sdo),
                static_cast<unsigned long long>(c.missed_pdos), static_cast<unsigned long long>(c.send_failures),
                static_cast<unsigned long long>(c.emcy_received));
    std::printf("  timing [us]: input wait max %.1f, compute max %.1f mean %.2f, late start max %.1f, "
                "cycles without every PDO %llu\n",
                static_cast<double>(timing.input_wait_max_ns) * 1e-3, static_cast<double>(timing.compute_max_ns) * 1e-3,
                timing.cycles > 0 ? static_cast<double>(timing.compute_sum_ns) * 1e-3 / static_cast<double>(timing.cycles) : 0.0,
                static_cast<double>(timing.late_max_ns) * 1e-3, static_cast<unsigned long long>(timing.incomplete));
    std::printf("  memory: peak resident %ld kB\n", peak_resident_kb());
  }
  if (g_signal != 0) {
    std::fprintf(stderr, "vforce-fw: signal %d: drives quick-stopped\n", static_cast<int>(g_signal));
    return 6;
  }
  if (faulted) {
    const app::StopRecord& s = rig.supervisor().record();
    if (s.reason != app::StopReason::kNone) {
      std::fprintf(stderr, "vforce-fw: stopped by the supervisor: %s (%s, step %s) at t = %.6f s\n",
                   app::to_string(s.reason), app::to_string(s.tick_status), vforce::control::to_string(s.step),
                   static_cast<double>(s.t_ns) * 1e-9);
    } else {
      print_fault("stopped");
    }
    return 5;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line as it happens, also into a file or pipe
  Arguments args;
  if (const int parsed = parse(argc, argv, args); parsed != 0) {
    if (parsed == -1) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    return parsed;
  }
  // The two files, each bounded by the largest this firmware reads.
  const auto task_config = std::make_unique<app::TaskConfig>();
  std::vector<std::uint8_t> task_file(app::task_file_max_size(*task_config));
  std::size_t task_size = 0;
  if (const std::string error = read_small_file(args.task_path, task_file.data(), task_file.size(), task_size);
      !error.empty()) {
    std::fprintf(stderr, "vforce-fw: --task: %s\n", error.c_str());
    return 2;
  }
  if (const app::TaskFileCheck check = app::decode_task_file(task_file.data(), task_size, *task_config); !check.ok()) {
    std::fprintf(stderr, "vforce-fw: --task: %s: %s%s%s%s\n", args.task_path.c_str(), app::to_string(check.status),
                 check.key != nullptr ? " (" : "", check.key != nullptr ? check.group : "",
                 check.key != nullptr ? (std::string(".") + check.key + ")").c_str() : "");
    return 2;
  }
  if (!(task_config->duration_s > 0.0) || task_config->duration_s > 1e6) {
    std::fprintf(stderr, "vforce-fw: --task: task.duration_s: must be in (0, 1e6] s\n");
    return 2;
  }
  const double duration_s = args.duration_s > 0.0 ? args.duration_s : task_config->duration_s;
  if (!args.log_path.empty() && task_config->task.control_period_s > 0.0 &&
      duration_s / task_config->task.control_period_s > static_cast<double>(kMaxLogTicks)) {
    std::fprintf(stderr, "vforce-fw: --log: the run has %.0f control ticks; the log holds at most %llu (a shorter "
                 "--duration-s, or no --log)\n", duration_s / task_config->task.control_period_s,
                 static_cast<unsigned long long>(kMaxLogTicks));
    return 2;
  }
  constexpr std::size_t kWeightBlobSize =
      vforce::control::weight_blob_size<app::kPaperJoints, app::kPaperFeatures, app::kPaperNeurons>();
  std::vector<std::uint8_t> weight_blob(kWeightBlobSize);
  std::size_t weights_size = 0;
  if (const std::string error = read_small_file(args.weights_path, weight_blob.data(), weight_blob.size(), weights_size);
      !error.empty()) {
    std::fprintf(stderr, "vforce-fw: --weights: %s\n", error.c_str());
    return 2;
  }
  weight_blob.resize(weights_size);
  if (!args.quiet) {
    std::printf("vforce-fw: task %s: %u path points, %s controller, period %.6g s, duration %.6g s\n",
                args.task_path.c_str(), task_config->path_points,
                app::controller_scalar_name(task_config->scalar), task_config->task.control_period_s,
                task_config->duration_s);
  }
  return app::with_controller_scalar(task_config->scalar, [&](auto scalar) {
    return run<typename decltype(scalar)::type>(args, *task_config, weight_blob);
  });
}
