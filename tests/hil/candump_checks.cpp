// The checks of the session against the rig (rig_layout.hpp), each with its report lines, and the
// counts printed after them.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "candump_check.hpp"

namespace vforce::candump_check {

namespace {

constexpr std::uint32_t kModeOfOperationIndex = 0x6060;
constexpr std::uint32_t kCyclicSynchronousTorque = 10;

constexpr std::uint32_t kNmtStart = 0x01;
constexpr std::uint32_t kStateBootUp = 0x00;
constexpr std::uint32_t kStateOperational = 0x05;
constexpr std::uint32_t kSdoInitiateDownload = 1;  // ccs of the request, scs 3 in the response
constexpr std::uint32_t kSdoInitiateDownloadResponse = 3;
constexpr std::uint32_t kSdoAbort = 4;

std::string hex(std::uint32_t value, int digits = 3) {
  std::array<char, 16> text{};
  std::snprintf(text.data(), text.size(), "0x%0*X", digits, value);
  return text.data();
}

std::string ms(double value) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.3f ms", value);
  return text.data();
}

std::string frame_ref(const Frame& frame) {
  return "frame " + std::to_string(frame.number);
}

double to_ms(std::int64_t ns) {
  return static_cast<double>(ns) / 1e6;
}

std::string join_nodes(const std::vector<std::uint32_t>& nodes) {
  std::string text;
  for (const auto node : nodes) text += (text.empty() ? "" : ",") + std::to_string(node);
  return text;
}

// The value of an expedited download: the first 4 - n bytes of the data, little-endian.
std::optional<std::uint32_t> expedited_value(const Frame& frame, std::size_t* size) {
  std::size_t bytes = frame.sdo_data.size() / 2;
  if (frame.has(&Frame::sdo_size_indicated, 1) && frame.sdo_unused)
    bytes = std::min<std::size_t>(bytes, 4 - std::min<std::uint32_t>(*frame.sdo_unused, 4));
  if (bytes == 0 || bytes > 4) return std::nullopt;
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < bytes; ++i) {
    const auto byte = parse_number<std::uint32_t>("0x" + frame.sdo_data.substr(2 * i, 2));
    if (!byte) return std::nullopt;
    value |= *byte << (8 * i);
  }
  *size = bytes;
  return value;
}

}  // namespace

Check check_decode(const Decoded& decoded, const std::string& log_path) {
  Check check{"decode", true, {}};
  if (decoded.exit_status != 0) {
    check.fail("tshark exited with " + std::to_string(decoded.exit_status) + " after " +
               std::to_string(decoded.frames.size()) +
               " frames (it stops at the first line it cannot read):");
    for (const auto& message : decoded.messages)
      check.note(std::string("  ") + (message.starts_with("tshark:") ? "" : "tshark: ") + message);
    // Where it stopped: the candump reader takes one frame per non-blank line.
    std::ifstream log(log_path);
    std::string line;
    std::size_t number = 0;
    std::size_t frames = 0;
    while (std::getline(log, line)) {
      ++number;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      if (frames++ == decoded.frames.size()) {
        check.note("  the first line it could not read is probably line " + std::to_string(number) +
                   ": " + line);
        break;
      }
    }
  }
  if (decoded.frames.empty()) check.fail("no frames in the log");
  std::size_t other = 0;
  const Frame* first_other = nullptr;
  for (const auto& frame : decoded.frames) {
    if (frame.canopen && frame.function_code) continue;
    if (other++ == 0) first_other = &frame;
  }
  if (other != 0) {
    check.fail(std::to_string(other) +
               " frames not decoded as CANopen, the first: " + frame_ref(*first_other) +
               (first_other->can_id ? " (CAN id " + hex(*first_other->can_id) + ")" : ""));
  } else if (!decoded.frames.empty()) {
    check.note(std::to_string(decoded.frames.size()) + " frames" +
               (decoded.exit_status != 0 ? " read" : "") + ", all decoded as CANopen");
  }
  return check;
}

Check check_mode_of_operation(const Session& session) {
  Check check{"sdo-6060", true, {}};
  const auto& frames = session.frames;
  for (const auto node : session.options.drives) {
    std::string last_problem = "no SDO download of " + hex(kModeOfOperationIndex, 4) +
                               ":00 to node " + std::to_string(node);
    bool confirmed = false;
    for (std::size_t i = 0; i < frames.size() && !confirmed; ++i) {
      const Frame& request = frames[i];
      if (!(request.has(&Frame::function_code, kFcSdoRequest) &&
            request.has(&Frame::node_id, node) &&
            request.has(&Frame::sdo_ccs, kSdoInitiateDownload) &&
            request.has(&Frame::sdo_index, kModeOfOperationIndex) &&
            request.has(&Frame::sdo_sub, 0))) {
        continue;
      }
      const std::string where = "node " + std::to_string(node) + ", " + frame_ref(request);
      std::size_t size = 0;
      const auto value = expedited_value(request, &size);
      if (!request.has(&Frame::sdo_expedited, 1)) {
        last_problem = where + ": download of 0x6060:00 not expedited";
        continue;
      }
      if (!value || size != 1 || *value != kCyclicSynchronousTorque) {
        last_problem = where + ": 0x6060:00 written with " +
                       (value ? std::to_string(*value) : "no value") + " (" + std::to_string(size) +
                       " bytes), expected " + std::to_string(kCyclicSynchronousTorque) +
                       " (1 byte)";
        continue;
      }
      // The drive's answer: the next SDO frame from it.
      const Frame* response = nullptr;
      for (std::size_t j = i + 1; j < frames.size() && response == nullptr; ++j) {
        if (frames[j].has(&Frame::function_code, kFcSdoResponse) &&
            frames[j].has(&Frame::node_id, node))
          response = &frames[j];
      }
      if (response == nullptr) {
        last_problem = where + ": 0x6060:00 = 10 written, but the drive never answered";
      } else if (response->has(&Frame::sdo_scs, kSdoAbort) || response->sdo_abort) {
        last_problem = where + ": 0x6060:00 = 10 aborted by the drive (" + frame_ref(*response) +
                       ", abort code " +
                       (response->sdo_abort ? hex(*response->sdo_abort, 8) : std::string("?")) +
                       ")";
      } else if (!response->has(&Frame::sdo_scs, kSdoInitiateDownloadResponse) ||
                 !response->has(&Frame::sdo_index, kModeOfOperationIndex) ||
                 !response->has(&Frame::sdo_sub, 0)) {
        last_problem = where + ": the drive's next SDO answer (" + frame_ref(*response) +
                       ") is not the initiate-download response for 0x6060:00";
      } else {
        confirmed = true;
        check.note("node " + std::to_string(node) + ": 0x6060:00 = 10, expedited (" +
                   frame_ref(request) + "), confirmed (" + frame_ref(*response) + ")");
      }
    }
    if (!confirmed) check.fail(last_problem);
  }
  return check;
}

Check check_nmt_start(Session& session) {
  Check check{"nmt-start", true, {}};
  std::set<std::uint32_t> started;
  std::string how;
  for (std::size_t i = 0; i < session.frames.size() && !session.operational_at; ++i) {
    const Frame& frame = session.frames[i];
    if (!frame.is_nmt() || !frame.has(&Frame::nmt_command, kNmtStart) || !frame.nmt_node) continue;
    if (*frame.nmt_node == 0) {
      started.insert(session.devices.begin(), session.devices.end());
      how = "start of all nodes (command 0x01, node 0), " + frame_ref(frame);
    } else {
      started.insert(*frame.nmt_node);
      how += (how.empty() ? "" : ", ") +
             ("start of node " + std::to_string(*frame.nmt_node) + " (" + frame_ref(frame) + ")");
    }
    if (std::all_of(session.devices.begin(), session.devices.end(),
                    [&](auto node) { return started.count(node) != 0; })) {
      session.operational_at = i;
    }
  }
  if (session.operational_at) {
    check.note(how);
  } else {
    std::vector<std::uint32_t> missing;
    for (const auto node : session.devices) {
      if (started.count(node) == 0) missing.push_back(node);
    }
    check.fail("no NMT start (command 0x01) reached node(s) " + join_nodes(missing) +
               (how.empty() ? std::string(" (no NMT start at all)") : " (seen: " + how + ")"));
  }
  return check;
}

Check check_sync(Session& session) {
  Check check{"sync", true, {}};
  const auto& frames = session.frames;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].is_sync()) continue;
    session.syncs.push_back(i);
    if (session.operational_at && i > *session.operational_at) session.cycles.push_back(i);
  }
  const auto count = static_cast<long>(session.syncs.size());
  if (count == 0) {
    check.fail("no SYNC in the log");
    return check;
  }
  if (session.options.cycles) {
    const long expected = *session.options.cycles;
    const std::string range =
        std::to_string(expected) + (session.options.cycles_slack != 0
                                        ? " +- " + std::to_string(session.options.cycles_slack)
                                        : "");
    if (std::labs(count - expected) > session.options.cycles_slack) {
      check.fail(std::to_string(count) + " SYNCs, expected " + range + " (the control cycles)");
    } else {
      check.note(std::to_string(count) + " SYNCs, expected " + range);
    }
  } else {
    check.note(std::to_string(count) + " SYNCs (count not asserted: no --cycles)");
  }
  // The counter: 1, 2, …, overflow, 1, … from the first SYNC on.
  const std::uint32_t overflow = session.options.sync_overflow;
  std::optional<std::uint32_t> previous;
  std::size_t bad = 0;
  std::string first_bad;
  for (const auto index : session.syncs) {
    const Frame& frame = frames[index];
    const std::uint32_t expected = previous ? *previous % overflow + 1 : 1;
    if (!frame.sync_counter || *frame.sync_counter != expected) {
      if (bad++ == 0) {
        first_bad =
            frame_ref(frame) + ": SYNC counter " +
            (frame.sync_counter ? std::to_string(*frame.sync_counter) : std::string("absent")) +
            ", expected " + std::to_string(expected);
      }
    }
    previous = frame.sync_counter ? *frame.sync_counter : expected;
  }
  if (bad != 0) {
    check.fail(std::to_string(bad) + " SYNCs out of the counter sequence 1…" +
               std::to_string(overflow) + ", the first: " + first_bad);
  } else {
    check.note("counter in sequence 1…" + std::to_string(overflow) +
               " (wraps: " + std::to_string((count - 1) / overflow) + ")");
  }
  if (count >= 2) {
    std::int64_t shortest = std::numeric_limits<std::int64_t>::max();
    std::int64_t longest = 0;
    for (std::size_t k = 1; k < session.syncs.size(); ++k) {
      const std::int64_t interval =
          frames[session.syncs[k]].time_ns - frames[session.syncs[k - 1]].time_ns;
      shortest = std::min(shortest, interval);
      longest = std::max(longest, interval);
    }
    const double mean =
        to_ms(frames[session.syncs.back()].time_ns - frames[session.syncs.front()].time_ns) /
        static_cast<double>(count - 1);
    check.note("interval (not asserted) min " + ms(to_ms(shortest)) + ", mean " + ms(mean) +
               ", max " + ms(to_ms(longest)));
  }
  return check;
}

Check check_pdos(const Session& session) {
  Check check{"pdo", true, {}};
  const auto& options = session.options;
  const auto& frames = session.frames;
  if (session.cycles.empty()) {
    check.fail("no operational cycle (no SYNC after the NMT start)");
    return check;
  }
  std::vector<std::uint32_t> exactly_once;  // COB-IDs
  for (const auto node : options.drives)
    exactly_once.push_back(
        rig::kDriveTpdo1.cob_id(static_cast<vforce::hal::canopen::NodeId>(node)));
  exactly_once.push_back(
      rig::kForceTpdo1.cob_id(static_cast<vforce::hal::canopen::NodeId>(options.sensor)));
  for (const auto node : options.drives)
    exactly_once.push_back(
        rig::kDriveRpdo1.cob_id(static_cast<vforce::hal::canopen::NodeId>(node)));
  const std::uint32_t camera =
      rig::kCameraTpdo1.cob_id(static_cast<vforce::hal::canopen::NodeId>(options.camera));

  std::size_t bad_cycles = 0;
  std::string first_bad;
  long camera_cycles = 0;
  long camera_run = 0;  // cycles since the camera's last TPDO1
  long longest_camera_run = 0;
  std::string first_camera_gap;
  for (std::size_t k = 0; k < session.cycles.size(); ++k) {
    // A cycle: from its SYNC to the next SYNC, or to the next NMT command, or the end of the log.
    const std::size_t begin = session.cycles[k];
    std::size_t end = k + 1 < session.cycles.size() ? session.cycles[k + 1] : frames.size();
    for (std::size_t i = begin + 1; i < end; ++i) {
      if (frames[i].is_nmt()) {
        end = i;
        break;
      }
    }
    std::map<std::uint32_t, int> seen;
    for (std::size_t i = begin + 1; i < end; ++i) {
      if (frames[i].is_pdo() && frames[i].cob_id) ++seen[*frames[i].cob_id];
    }
    std::string problems;
    for (const auto cob_id : exactly_once) {
      const int n = seen.count(cob_id) != 0 ? seen[cob_id] : 0;
      if (n != 1)
        problems +=
            (problems.empty() ? "" : ", ") + hex(cob_id) + " seen " + std::to_string(n) + " times";
    }
    const std::string where =
        "cycle " + std::to_string(k + 1) + " (SYNC " + frame_ref(frames[begin]) + ", counter " +
        (frames[begin].sync_counter ? std::to_string(*frames[begin].sync_counter)
                                    : std::string("?")) +
        ")";
    if (!problems.empty() && bad_cycles++ == 0) first_bad = where + ": " + problems;
    if (seen.count(camera) != 0) {
      ++camera_cycles;
      camera_run = 0;
    } else {
      ++camera_run;
      longest_camera_run = std::max(longest_camera_run, camera_run);
      if (camera_run == options.camera_every && first_camera_gap.empty()) {
        first_camera_gap = where + ": no " + hex(camera) + " in it nor in the " +
                           std::to_string(options.camera_every - 1) + " cycles before";
      }
    }
  }
  std::string names;
  for (const auto cob_id : exactly_once) names += " " + hex(cob_id);
  const std::string total = std::to_string(session.cycles.size());
  if (bad_cycles != 0) {
    check.fail(std::to_string(bad_cycles) + " of " + total +
               " operational cycles without exactly one each of" + names +
               "; the first: " + first_bad);
  } else {
    check.note(total + " operational cycles, exactly one each of" + names + " in every one");
  }
  const std::string camera_line =
      hex(camera) + " in " + std::to_string(camera_cycles) + " of " + total +
      " cycles, longest run without: " + std::to_string(longest_camera_run) +
      " (at least one every " + std::to_string(options.camera_every) + " required)";
  if (!first_camera_gap.empty()) {
    check.fail(camera_line + "; the first gap: " + first_camera_gap);
  } else {
    check.note(camera_line);
  }
  return check;
}

Check check_heartbeats(const Session& session, std::map<std::uint32_t, HeartbeatStats>* stats) {
  Check check{"heartbeat", true, {}};
  const auto& options = session.options;
  const auto& frames = session.frames;
  std::vector<std::uint32_t> nodes = session.devices;
  nodes.push_back(options.master);
  // The operational span: from the first operational SYNC to the last SYNC.
  std::optional<std::int64_t> span_begin, span_end;
  if (!session.cycles.empty()) {
    span_begin = frames[session.cycles.front()].time_ns;
    span_end = frames[session.cycles.back()].time_ns;
  }
  for (const auto node : nodes) {
    const bool device = node != options.master;
    const std::string who =
        (device ? "node " : "master ") + std::to_string(node) + " (" + hex(0x700 + node) + ")";
    HeartbeatStats& stat = (*stats)[node];
    std::vector<std::int64_t> times;
    const Frame* first_operational = nullptr;
    const Frame* left_operational = nullptr;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const Frame& frame = frames[i];
      if (!frame.is_error_control() || !frame.has(&Frame::node_id, node) || !frame.heartbeat_state)
        continue;
      if (*frame.heartbeat_state == kStateBootUp) {
        ++stat.boot_ups;
        continue;
      }
      ++stat.heartbeats;
      times.push_back(frame.time_ns);
      if (!device || !session.operational_at || i <= *session.operational_at) continue;
      if (first_operational == nullptr) {
        if (*frame.heartbeat_state == kStateOperational) first_operational = &frame;
      } else if (*frame.heartbeat_state != kStateOperational && left_operational == nullptr &&
                 span_end && frame.time_ns <= *span_end) {
        left_operational = &frame;
      }
    }
    if (times.empty()) {
      check.fail(who + ": no heartbeat");
      continue;
    }
    std::string line = who + ": " + std::to_string(stat.heartbeats) + " heartbeats";
    bool ok = true;
    if (times.size() >= 2) {
      stat.mean_ms = to_ms(times.back() - times.front()) / static_cast<double>(times.size() - 1);
      line += ", mean interval " + ms(*stat.mean_ms);
    }
    if (span_begin && span_end) {
      std::vector<std::int64_t> points{*span_begin};
      for (const auto t : times) {
        if (t > *span_begin && t < *span_end) points.push_back(t);
      }
      points.push_back(*span_end);
      std::int64_t gap = 0;
      for (std::size_t k = 1; k < points.size(); ++k)
        gap = std::max(gap, points[k] - points[k - 1]);
      stat.max_gap_ms = to_ms(gap);
      line += ", longest gap over the operational span " + ms(*stat.max_gap_ms);
    }
    if (options.heartbeat_timing) {
      const double low = options.heartbeat_ms * (1.0 - options.heartbeat_tolerance);
      const double high = options.heartbeat_ms * (1.0 + options.heartbeat_tolerance);
      if (!stat.mean_ms) {
        ok = false;
        line += " (too few for a period: one heartbeat)";
      } else if (*stat.mean_ms < low || *stat.mean_ms > high) {
        ok = false;
        line += " (the producer period is " + ms(options.heartbeat_ms) + ": mean outside " +
                ms(low) + "…" + ms(high) + ")";
      }
      if (stat.max_gap_ms && *stat.max_gap_ms > *options.heartbeat_max_gap_ms) {
        ok = false;
        line += " (longer than the " + ms(*options.heartbeat_max_gap_ms) + " allowed)";
      }
    }
    if (device && session.operational_at) {
      if (first_operational == nullptr) {
        ok = false;
        line += "; never reported operational (0x05) after the NMT start";
      } else if (left_operational != nullptr) {
        ok = false;
        line += "; left operational: state " + hex(*left_operational->heartbeat_state, 2) + " at " +
                frame_ref(*left_operational);
      } else {
        line += "; operational from " + frame_ref(*first_operational);
      }
    }
    if (ok) {
      check.note(line);
    } else {
      check.fail(line);
    }
  }
  return check;
}

Check check_emcy(const Session& session) {
  Check check{"emcy", true, {}};
  std::size_t count = 0;
  for (const auto& frame : session.frames) {
    if (!frame.is_emcy()) continue;
    if (count++ == 0) {
      check.fail("EMCY from node " + std::to_string(*frame.node_id) + " at " + frame_ref(frame) +
                 " (error code " +
                 (frame.emcy_error_code ? hex(*frame.emcy_error_code, 4) : std::string("absent")) +
                 ")");
    }
  }
  if (count == 0) {
    check.note("no EMCY frame");
  } else {
    check.note(std::to_string(count) + " EMCY frame(s) in all");
  }
  return check;
}

void print_counts(const Session& session,
                  const std::map<std::uint32_t, HeartbeatStats>& heartbeats) {
  const auto& frames = session.frames;
  std::printf("counts:\n");
  std::size_t canopen = 0;
  std::size_t emcy = 0;
  std::size_t nmt = 0;
  std::size_t sdo_requests = 0;
  std::size_t sdo_responses = 0;
  std::size_t sdo_aborts = 0;
  struct PdoStat {
    long count = 0;
    std::size_t min_bytes = std::numeric_limits<std::size_t>::max();
    std::size_t max_bytes = 0;
  };
  std::map<std::uint32_t, PdoStat> pdos;
  for (const auto& frame : frames) {
    if (frame.canopen && frame.function_code) ++canopen;
    if (frame.is_emcy()) ++emcy;
    if (frame.is_nmt()) ++nmt;
    if (frame.has(&Frame::function_code, kFcSdoRequest)) ++sdo_requests;
    if (frame.has(&Frame::function_code, kFcSdoResponse)) ++sdo_responses;
    if (frame.sdo_abort) ++sdo_aborts;
    if (frame.is_pdo() && frame.cob_id) {
      PdoStat& stat = pdos[*frame.cob_id];
      ++stat.count;
      stat.min_bytes = std::min(stat.min_bytes, frame.pdo_data.size() / 2);
      stat.max_bytes = std::max(stat.max_bytes, frame.pdo_data.size() / 2);
    }
  }
  std::printf("  frames %zu (CANopen %zu, other %zu)\n", frames.size(), canopen,
              frames.size() - canopen);
  std::printf("  NMT commands %zu; SDO requests %zu, responses %zu, aborts %zu\n", nmt,
              sdo_requests, sdo_responses, sdo_aborts);
  std::printf("  SYNC %zu (after the NMT start %zu)\n", session.syncs.size(),
              session.cycles.size());
  for (const auto& [cob_id, stat] : pdos) {
    std::printf("  PDO %s: %ld (data %zu", hex(cob_id).c_str(), stat.count, stat.min_bytes);
    if (stat.max_bytes != stat.min_bytes) std::printf("…%zu", stat.max_bytes);
    std::printf(" bytes)\n");
  }
  for (const auto& [node, stat] : heartbeats) {
    std::printf("  heartbeat %s (node %u): %ld (boot-up %ld)", hex(0x700 + node).c_str(), node,
                stat.heartbeats, stat.boot_ups);
    if (stat.mean_ms) std::printf(", mean interval %s", ms(*stat.mean_ms).c_str());
    std::printf("\n");
  }
  std::printf("  EMCY %zu\n", emcy);
}

}  // namespace vforce::candump_check
