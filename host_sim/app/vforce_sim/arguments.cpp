#include "arguments.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string_view>

#include "vforce/hal/seconds_ns.hpp"

namespace vforce::sim::cli {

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
       vforce-sim faults [--scenario S]
       vforce-sim ranges [--scenario S]... [--draws N] [--seed K] [--out FILE] [--quiet]

faults: the reliability table: one canrun per fault of the table (each from run time 2 s), with
the reaction, the control periods until both drives are in quick stop and the stop's reason, as
Markdown (the README's table). Exit status 1 when a case did not stop as the table expects.

run (the default): runs one scenario in the host simulator (the true plant, virtual camera and
sensors, the controller in lockstep) and writes into DIR:
  timeseries.csv       one row per control tick (columns: host_sim/README.md)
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
      simulated time, so a run is deterministic. See host_sim/README.md, "Timing model".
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

ranges: the range analysis behind the fixed-point controller (controller.scalar fixed): runs the
double controller on each scenario (--scenario repeated; default every shipped one) and on N random
plants of the paper-robust sweep (default 20 draws, seed 3) and prints, per named value of the step,
its observed range against the fixed-point format (Markdown; --out FILE writes it too, e.g.
docs/fixed-point-ranges.md). Exit status 1 when a value leaves the format's headroom.

options:
  --scenario S         a bundled scenario name (paper, paper-robust, exact, laps, laps-long,
                       hil-realtime) or a .yaml path (default: paper); compare: repeatable
  --out DIR            output folder (default: results/<scenario name>, results/<name>-sweep,
                       results/<name>-devices, results/compare)
  --summary-json PATH  run, devices: also write the summary as JSON to PATH
  --no-figures         run, compare: skip the PNG figures
  --freeze-weights     run, sweep, canrun: hold every weight at its initial value (every
                       adaptation rate and leakage gain 0); the name gets "-frozen"
  --scalar S           run, sweep, canrun, faults: the controller in double, float or fixed
                       (fixed point, Q23.40) instead of the scenario's controller.scalar; the
                       name gets "-S"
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
                         ft-spike:F@T     one F/T sample reads F newtons (flag clear)
                         feature-spike:PX@T  one camera frame's feature moves PX along u
                         encoder-jump:N:C@T  drive N's position jumps by C counts (and stays)
                       canrun only (the bus's):
                         foreign-sync@T   another node sends a SYNC without counter every cycle
                         bus-corrupt:P@T, bus-duplicate:P@T, bus-reorder:P@T, bus-delay:P:MS@T
                                          each frame corrupted (a bit or its length), delivered
                                          twice, swapped with the next, or held MS ms, with
                                          probability P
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
could not start), 3 when the figures could not be made (the data files are written), 5 when a
fault stopped a canrun (its reason is printed and is summary.json's stop_reason; as vforce-fw).
)";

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
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !(value > 0.0) ||
      !vforce::hal::seconds_to_ns(value)) {
    return false;
  }
  out = value;
  return true;
}

// A probability: a whole number or decimal in [0, 1].
bool parse_probability(const std::string& text, double& out) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(value >= 0.0 && value <= 1.0)) return false;
  out = value;
  return true;
}

bool is_compare_option(std::string_view arg) {
  return arg == "--scenario" || arg == "--out" || arg == "--no-figures" || arg == "--quiet" ||
         arg == "--help" || arg == "-h";
}

}  // namespace

int usage_error(const std::string& message) {
  std::fprintf(stderr, "vforce-sim: %s\n(see vforce-sim --help)\n", message.c_str());
  return 2;
}

int parse_arguments(int argc, char** argv, Arguments& args) {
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
  } else if (argc > 1 && std::string_view(argv[1]) == "ranges") {
    args.ranges = true;
    first = 2;
  } else if (argc > 1 && std::string_view(argv[1]) == "faults") {
    args.fault_table = true;
    first = 2;
  } else if (argc > 1 && std::string_view(argv[1]) == "run") {
    first = 2;
  }
  for (int i = first; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (args.ranges && !is_compare_option(arg) && arg != "--draws" && arg != "--seed") {
      return usage_error("ranges takes --scenario, --out, --draws, --seed and --quiet only, not '" +
                         std::string(arg) + "'");
    }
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
      return -1;
    } else if (arg == "--scenario") {
      if (!value(args.scenario)) return usage_error("--scenario needs a name or a path");
      args.scenarios.push_back(args.scenario);
    } else if (arg == "--out") {
      if (!value(args.out_dir)) return usage_error("--out needs a folder");
    } else if (arg == "--summary-json") {
      if (!value(args.summary_json_path)) return usage_error("--summary-json needs a path");
    } else if (arg == "--no-figures") {
      args.figures = false;
    } else if (arg == "--scalar") {
      if (!value(text)) return usage_error("--scalar needs double, float or fixed");
      if (text == "double") {
        args.scalar = app::ControllerScalar::kDouble;
      } else if (text == "float") {
        args.scalar = app::ControllerScalar::kFloat;
      } else if (text == "fixed") {
        args.scalar = app::ControllerScalar::kFixed;
      } else {
        return usage_error("--scalar needs double, float or fixed, not '" + text + "'");
      }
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
      if (!value(text) || !parse_seconds(text, args.master_dies_at_s)) return usage_error("--master-dies-at needs a time in (0, 9.2e9] s");
    } else if (arg == "--master-bus-off-at") {
      if (!value(text) || !parse_seconds(text, args.master_bus_off_at_s)) return usage_error("--master-bus-off-at needs a time in (0, 9.2e9] s");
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
  for (const vforce::sim::DeviceFault& fault : args.faults) {
    if (args.devices && vforce::sim::acts_on_bus(fault)) {
      return usage_error("--fault " + vforce::sim::to_string(fault) + " acts on the bus: canrun only (it owns the bus)");
    }
  }
  if (args.devices && args.can_interface.empty()) return usage_error("devices needs --can IF (e.g. --can vcan0)");
  if (args.devices && args.freeze_weights)
    return usage_error("--freeze-weights is for run, sweep and canrun");
  if (args.devices && args.scalar)
    return usage_error("--scalar is for run, sweep, canrun and faults (the devices run no controller)");
  return 0;
}

}  // namespace vforce::sim::cli
