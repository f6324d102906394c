// The supervisor of the control task: after each tick it decides whether the rig may go on. Any
// tick the task could not complete (a device unavailable, stale or saturated, the feature stale or
// out of view, a non-finite value, a refused command) and a lost contact (λ below a threshold for
// some ticks, once the task has pressed for a while) stop every drive: the HAL's quick_stop(),
// which is zero torque and the drives' quick stop at once. The first reason is kept. The bus-level
// faults (heartbeats, EMCY, stale PDOs, bus-off) are the CANopen master's; it stops the drives
// itself and the task then sees the drives refuse.
#pragma once

#include <cstdint>

#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/step_status.hpp"
#include "vforce/hal/joint_drives.hpp"

namespace vforce::app {

enum class StopReason : std::uint8_t {
  kNone = 0,
  kTaskFault,    // the task's TickStatus says which (device, saturation, controller step)
  kContactLost,  // λ stayed below contact_lost_n for contact_lost_ticks ticks
};

[[nodiscard]] constexpr const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::kNone: return "none";
    case StopReason::kTaskFault: return "task fault";
    case StopReason::kContactLost: return "contact lost";
  }
  return "unknown";
}

struct SupervisorConfig {
  double contact_lost_n = 1.0;              // λ below this is no contact [N]
  std::uint32_t contact_lost_ticks = 5;     // … for this many ticks in a row
  std::uint32_t contact_grace_ticks = 500;  // not judged in the first ticks (the press builds up)
};

struct StopRecord {
  StopReason reason = StopReason::kNone;
  TickStatus tick_status = TickStatus::kOk;
  control::StepStatus step = control::StepStatus::kOk;
  std::int64_t t_ns = 0;
  std::uint64_t tick = 0;  // 0-based index of the tick that stopped
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorConfig& config = {}) : config_(config) {}

  // Judges one tick of the task; on a stop reason calls drives.quick_stop() (once) and keeps the
  // record. Returns true while the rig may go on.
  template <typename Report, std::size_t Joints>
  bool after_tick(const Report& report, hal::JointDrives<Joints>& drives, std::int64_t t_ns) {
    const std::uint64_t tick = ticks_++;
    if (stopped()) return false;
    if (report.status != TickStatus::kOk) return stop(drives, StopReason::kTaskFault, report, t_ns, tick);
    const double lambda_n = static_cast<double>(report.lambda_n);
    low_lambda_ticks_ = lambda_n < config_.contact_lost_n ? low_lambda_ticks_ + 1 : 0;
    if (tick >= config_.contact_grace_ticks && low_lambda_ticks_ >= config_.contact_lost_ticks) {
      return stop(drives, StopReason::kContactLost, report, t_ns, tick);
    }
    return true;
  }

  [[nodiscard]] bool stopped() const { return record_.reason != StopReason::kNone; }
  [[nodiscard]] const StopRecord& record() const { return record_; }

 private:
  template <typename Report, std::size_t Joints>
  bool stop(hal::JointDrives<Joints>& drives, StopReason reason, const Report& report, std::int64_t t_ns,
            std::uint64_t tick) {
    drives.quick_stop();
    record_ = StopRecord{reason, report.status, report.step, t_ns, tick};
    return false;
  }

  SupervisorConfig config_;
  StopRecord record_{};
  std::uint32_t low_lambda_ticks_ = 0;
  std::uint64_t ticks_ = 0;
};

}  // namespace vforce::app
