// vforce-busload: the worst-case bus load of the reference rig's periodic CANopen traffic
// (hal/include/vforce/hal/can/bus_budget.hpp), frame by frame, on classic CAN and on CAN FD, and
// whether it is inside the 80 % budget the master enforces.
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "vforce/hal/can/bus_budget.hpp"

namespace {

namespace hal = vforce::hal;

constexpr const char* kUsage =
    R"(usage: vforce-busload [--rate HZ] [--bitrate BPS] [--classic | --fd] [--data-bitrate BPS]
                      [--reserve PERCENT]

Prints the worst-case bus load of the reference rig's periodic CANopen traffic (SYNC, the PDOs of
the two drives, the F/T sensor and the camera, and five heartbeats every 10 ms) frame by frame:
name, identifier, data bytes, worst-case bits (bit stuffing and the 3-bit intermission included;
for CAN FD nominal+data phase), time on the bus, rate and load, then the total, and checks it
against the 80 % budget. EMCY, SDO and NMT traffic is not periodic and not counted: --reserve sets
bus time aside for it. Both variants are printed unless --classic or --fd is given.

options:
  --rate HZ           control rate: one SYNC and one set of PDOs per cycle (default 1000)
  --bitrate BPS       classic CAN bit rate, and the CAN FD nominal bit rate (default 1000000)
  --classic           print the classic CAN variant only
  --fd                print the CAN FD variant only (packed PDOs, bit rate switch)
  --data-bitrate BPS  CAN FD data-phase bit rate, at least the nominal one (default 5000000)
  --reserve PERCENT   bus time reserved for aperiodic traffic, added to the load (default 0)
  --help              this text

exit status: 0 when every printed variant is inside the budget; 2 on a bad argument, an invalid
configuration, or a variant over the budget.
)";

int usage_error(const char* message, const char* value = nullptr) {
  if (value != nullptr) {
    std::fprintf(stderr, "vforce-busload: %s '%s'\n(see vforce-busload --help)\n", message, value);
  } else {
    std::fprintf(stderr, "vforce-busload: %s\n(see vforce-busload --help)\n", message);
  }
  return 2;
}

// A whole argument as a finite number.
bool parse_number(const char* text, double& out) {
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(value == value) || value > 1e300 || value < -1e300)
    return false;
  out = value;
  return true;
}

struct Arguments {
  double rate_hz = hal::kReferenceControlRateHz;
  double bitrate_bps = hal::kReferenceNominalBitrateBps;
  double data_bitrate_bps = hal::kReferenceDataBitrateBps;
  double reserve_percent = 0.0;
  bool classic = true;
  bool fd = true;
};

// The highest control rate whose load stays inside the budget: the load is linear in the rate
// (the per-cycle frames) plus a constant (the heartbeats). 0 when none is.
double max_control_rate_hz(bool fd, const hal::BusConfig& bus, double reserve) {
  hal::BudgetReport at1;
  hal::BudgetReport at2;
  if (hal::worst_case_load(hal::reference_rig_frames(fd, 1.0), bus, at1) !=
          hal::BudgetStatus::kOk ||
      hal::worst_case_load(hal::reference_rig_frames(fd, 2.0), bus, at2) !=
          hal::BudgetStatus::kOk) {
    return 0.0;
  }
  const double per_hz = at2.periodic_load - at1.periodic_load;
  const double constant = at1.periodic_load - per_hz;
  const double rate = (hal::kBusLoadLimit - reserve - constant) / per_hz;
  return per_hz > 0.0 && rate > 0.0 ? rate : 0.0;
}

// Prints one variant's table and verdict. Returns true when it is inside the budget.
bool report(bool fd, const Arguments& args) {
  const hal::BusConfig bus{args.bitrate_bps, fd ? args.data_bitrate_bps : 0.0};
  const double reserve = args.reserve_percent / 100.0;
  const hal::FrameTable table = hal::reference_rig_frames(fd, args.rate_hz);

  if (fd) {
    std::printf("CAN FD, nominal %.0f bit/s, data %.0f bit/s (BRS), control rate %g Hz\n",
                bus.nominal_bitrate_bps, bus.data_bitrate_bps, args.rate_hz);
  } else {
    std::printf("classic CAN, %.0f bit/s, control rate %g Hz\n", bus.nominal_bitrate_bps,
                args.rate_hz);
  }

  hal::BudgetReport result;
  const hal::BudgetStatus status = hal::check_budget(table, bus, reserve, result);
  if (status != hal::BudgetStatus::kOk && status != hal::BudgetStatus::kOverBudget) {
    if (result.bad_frame != hal::kNoFrame) {
      const hal::PeriodicFrame& bad = table.frames[result.bad_frame];
      std::fprintf(stderr, "vforce-busload: invalid configuration: %s (frame %s, id 0x%03X)\n",
                   hal::to_string(status), bad.name != nullptr ? bad.name : "?",
                   static_cast<unsigned>(bad.id));
    } else {
      std::fprintf(stderr, "vforce-busload: invalid configuration: %s\n", hal::to_string(status));
    }
    return false;
  }

  std::printf("  %-32s %-6s %5s %9s %9s %9s %8s\n", "frame", "id", "bytes",
              fd ? "bits n+d" : "bits", "time_us", "rate_Hz", "load_%");
  for (std::size_t i = 0; i < table.count; ++i) {
    const hal::PeriodicFrame& frame = table.frames[i];
    double seconds = 0.0;
    if (hal::frame_time_s(frame, bus, seconds) != hal::BudgetStatus::kOk)
      return false;  // checked above
    char bits[24];
    if (frame.fd) {
      const hal::FdFrameBits split = hal::fd_frame_bits(frame.data_bytes, frame.extended);
      std::snprintf(bits, sizeof bits, "%u+%u", static_cast<unsigned>(split.nominal_bits),
                    static_cast<unsigned>(split.data_bits));
    } else {
      std::snprintf(bits, sizeof bits, "%u", static_cast<unsigned>(hal::frame_bits(frame)));
    }
    std::printf("  %-32s 0x%03X  %5u %9s %9.3f %9.1f %8.3f\n", frame.name,
                static_cast<unsigned>(frame.id), static_cast<unsigned>(frame.data_bytes), bits,
                seconds * 1e6, 1.0 / frame.period_s, 100.0 * seconds / frame.period_s);
  }
  const bool ok = status == hal::BudgetStatus::kOk;
  std::printf(
      "  total worst-case load %.3f %% (periodic %.3f %% + reserve %.3f %%), budget %.0f %%: %s\n",
      100.0 * result.total_load, 100.0 * result.periodic_load, 100.0 * result.reserve,
      100.0 * result.limit, ok ? "ok" : "OVER BUDGET");
  std::printf("  highest control rate inside the budget: %.1f Hz\n\n",
              max_control_rate_hz(fd, bus, reserve));
  if (!ok) {
    std::fprintf(
        stderr,
        "vforce-busload: %s at %g Hz is over budget: worst-case load %.2f %% is above %.0f %%\n",
        fd ? "CAN FD" : "classic CAN", args.rate_hz, 100.0 * result.total_load,
        100.0 * result.limit);
  }
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  bool only_classic = false;
  bool only_fd = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto number = [&](double& out) {
      if (i + 1 >= argc) return false;
      return parse_number(argv[++i], out);
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--rate") {
      if (!number(args.rate_hz) || !(args.rate_hz > 0.0))
        return usage_error("--rate needs a rate in Hz > 0");
    } else if (arg == "--bitrate") {
      if (!number(args.bitrate_bps) || !(args.bitrate_bps > 0.0)) {
        return usage_error("--bitrate needs a bit rate in bit/s > 0");
      }
    } else if (arg == "--data-bitrate") {
      if (!number(args.data_bitrate_bps) || !(args.data_bitrate_bps > 0.0)) {
        return usage_error("--data-bitrate needs a bit rate in bit/s > 0");
      }
    } else if (arg == "--reserve") {
      if (!number(args.reserve_percent) || args.reserve_percent < 0.0 ||
          args.reserve_percent >= 100.0) {
        return usage_error("--reserve needs a percentage in [0, 100)");
      }
    } else if (arg == "--classic") {
      only_classic = true;
    } else if (arg == "--fd") {
      only_fd = true;
    } else {
      return usage_error("unknown argument", argv[i]);
    }
  }
  if (only_classic && only_fd) return usage_error("--classic and --fd exclude each other");
  if (only_classic) args.fd = false;
  if (only_fd) args.classic = false;
  if (args.fd && args.data_bitrate_bps < args.bitrate_bps) {
    return usage_error("--data-bitrate must be at least the nominal bit rate (--bitrate)");
  }

  std::printf(
      "vforce-busload: reference rig, heartbeats every %g ms; EMCY, SDO, NMT not counted\n\n",
      1e3 * hal::kReferenceHeartbeatPeriodS);
  bool ok = true;
  if (args.classic) ok = report(false, args) && ok;
  if (args.fd) ok = report(true, args) && ok;
  return ok ? 0 : 2;
}
