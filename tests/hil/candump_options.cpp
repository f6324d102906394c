// vforce-candump-check's command line.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "candump_check.hpp"

namespace vforce::candump_check {

namespace {

constexpr const char* kUsage = R"(usage: vforce-candump-check LOG [options]
Decodes a `candump -L` log with tshark's CANopen dissector and checks the rig's session.
  --cycles N                 expected number of SYNCs (control cycles); without it, not asserted
  --cycles-slack K           allowed |SYNCs - N| (default 0)
  --camera-every N           the camera's TPDO1 at least once in every N consecutive cycles (default 1)
  --drives LIST              drive node ids, comma-separated (default 1,2)
  --sensor ID                F/T sensor node id (default 3)
  --camera ID                camera node id (default 4)
  --master ID                master node id, for its heartbeat (default 0x7F)
  --sync-overflow N          SYNC counter overflow value (default 240)
  --heartbeat-ms MS          heartbeat producer period (default 10)
  --heartbeat-tolerance F    mean heartbeat interval within (1 +- F) * period (default 0.5)
  --heartbeat-max-gap-ms MS  longest gap between heartbeats over the operational span
                             (default: 3 periods, the rig's consumer time: 30)
  --no-heartbeat-timing      count heartbeats, do not check their timing
  --tshark PATH              the tshark to run (default: tshark from PATH)
Exit status: 0 all checks pass, 1 a check failed, 2 could not run.
)";

std::optional<double> parse_double(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || errno != 0 || end != text.c_str() + text.size()) return std::nullopt;
  return value;
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "vforce-candump-check: %s\n%s", message.c_str(), kUsage);
  std::exit(kExitCannotRun);
}

std::uint32_t parse_node(const std::string& option, const std::string& text) {
  const auto node = parse_number<std::uint32_t>(text);
  if (!node || *node < 1 || *node > 127)
    usage_error(option + " needs a node id 1…127, got '" + text + "'");
  return *node;
}

}  // namespace

Options parse_options(int argc, char** argv) {
  Options options;
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    const auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) usage_error(arg + " needs a value");
      return args[++i];
    };
    const auto positive = [&](const std::string& text) {
      const auto number = parse_number<long>(text);
      if (!number || *number < 1)
        usage_error(arg + " needs a whole number > 0, got '" + text + "'");
      return *number;
    };
    const auto positive_real = [&](const std::string& text) {
      const auto number = parse_double(text);
      if (!number || !(*number > 0.0)) usage_error(arg + " needs a number > 0, got '" + text + "'");
      return *number;
    };
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(kExitPass);
    } else if (arg == "--cycles") {
      options.cycles = positive(value());
    } else if (arg == "--cycles-slack") {
      const std::string& text = value();
      const auto number = parse_number<long>(text);
      if (!number || *number < 0)
        usage_error("--cycles-slack needs a whole number >= 0, got '" + text + "'");
      options.cycles_slack = *number;
    } else if (arg == "--camera-every") {
      options.camera_every = positive(value());
    } else if (arg == "--drives") {
      options.drives.clear();
      std::stringstream list(value());
      std::string item;
      while (std::getline(list, item, ',')) options.drives.push_back(parse_node(arg, item));
      if (options.drives.empty()) usage_error("--drives needs at least one node id");
    } else if (arg == "--sensor") {
      options.sensor = parse_node(arg, value());
    } else if (arg == "--camera") {
      options.camera = parse_node(arg, value());
    } else if (arg == "--master") {
      options.master = parse_node(arg, value());
    } else if (arg == "--sync-overflow") {
      const std::string& text = value();
      const auto number = parse_number<std::uint32_t>(text);
      if (!number || *number < 2 || *number > 240)
        usage_error("--sync-overflow needs 2…240, got '" + text + "'");
      options.sync_overflow = *number;
    } else if (arg == "--heartbeat-ms") {
      options.heartbeat_ms = positive_real(value());
    } else if (arg == "--heartbeat-tolerance") {
      options.heartbeat_tolerance = positive_real(value());
    } else if (arg == "--heartbeat-max-gap-ms") {
      options.heartbeat_max_gap_ms = positive_real(value());
    } else if (arg == "--no-heartbeat-timing") {
      options.heartbeat_timing = false;
    } else if (arg == "--tshark") {
      options.tshark = value();
    } else if (!arg.empty() && arg[0] == '-') {
      usage_error("unknown option '" + arg + "'");
    } else if (options.log.empty()) {
      options.log = arg;
    } else {
      usage_error("more than one LOG given ('" + options.log + "', '" + arg + "')");
    }
  }
  if (options.log.empty()) usage_error("no LOG given");
  static_assert(rig::kHeartbeatConsumerMs == 3 * rig::kHeartbeatProducerMs);
  if (!options.heartbeat_max_gap_ms) options.heartbeat_max_gap_ms = 3.0 * options.heartbeat_ms;
  return options;
}

}  // namespace vforce::candump_check
