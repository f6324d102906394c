#include "vforce/sim/device_faults.hpp"

#include <array>
#include <charconv>

#include "vforce/hal/canopen/rig_layout.hpp"
#include "vforce/sim/json_text.hpp"

namespace vforce::sim {
namespace {

namespace co = hal::canopen;
namespace rig = hal::canopen::rig;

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

// What is wrong with a fault, or "".
std::string fault_problem(const DeviceFault& fault) {
  if (!(fault.at_s >= 0.0) || !hal::seconds_to_ns(fault.at_s)) return "the time must be finite and in [0, 9.2e9] s";
  const FaultName& name = fault_name(fault.kind);
  if (!name.has_node) return fault.node == 0 ? "" : std::string(name.name) + " takes no node";
  if (fault.kind == DeviceFaultKind::kDriveFault) {
    return is_drive_node(fault.node) ? "" : "drive-fault needs a drive node (1 or 2)";
  }
  return is_device_node(fault.node) ? "" : std::string(name.name) + " needs a device node (1 … 4)";
}

}  // namespace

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
  const std::string error = fault_problem(fault);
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

std::string device_fault_error(const DeviceFault& fault) {
  const std::string problem = fault_problem(fault);
  return problem.empty() ? "" : "fault " + to_string(fault) + ": " + problem;
}

bool acts_on_node(const DeviceFault& fault) { return fault_name(fault.kind).has_node; }

std::string FaultPlan::add(const DeviceFault& fault) {
  std::string error = device_fault_error(fault);
  if (error.empty()) faults_.push_back({fault, std::nullopt});
  return error;
}

ForceReading FaultPlan::force_as_faulted(ForceReading force) const {
  if (force_zero_) force.force_sensor_n.setZero();
  if (force_saturated_) force.saturated = true;
  return force;
}

void FaultPlan::apply_to_sensors(DeviceFaultKind kind) {
  switch (kind) {
    case DeviceFaultKind::kCameraStop: camera_stopped_ = true; break;
    case DeviceFaultKind::kCameraHide: feature_hidden_ = true; break;
    case DeviceFaultKind::kForceSaturate: force_saturated_ = true; break;
    case DeviceFaultKind::kForceZero: force_zero_ = true; break;
    case DeviceFaultKind::kHeartbeatStop:
    case DeviceFaultKind::kSilent:
    case DeviceFaultKind::kDriveFault: break;  // a node's
  }
}

}  // namespace vforce::sim
