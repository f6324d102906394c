// What the rig's CANopen master is told when it is set up, and the check of it. Times are in ns of
// the clock the caller feeds the master (lockstep: simulated time; real time: CLOCK_MONOTONIC).
#pragma once

#include <cstdint>

namespace vforce::hal::canopen {

struct MasterConfig {
  std::int64_t period_ns = 1'000'000;           // one SYNC per control period
  std::int64_t boot_timeout_ns = 2'000'000'000;  // every node must report boot-up within this
  std::int64_t sdo_timeout_ns = 100'000'000;     // one SDO transfer
  std::int64_t enable_timeout_ns = 500'000'000;  // NMT start → every drive in Operation Enabled
  std::uint32_t stale_cycles = 3;  // a synchronous PDO missing this many cycles in a row: fault
  std::uint16_t max_torque_permille = 2500;  // written to each drive's 0x6072 [‰ of rated torque]
  bool reset_communication = true;  // start with NMT reset communication (every node reports boot-up)
  bool tare_force_sensor = false;   // write 1 to the F/T sensor's 0x2010 during configuration
};

// Which key of a MasterConfig is wrong, and why; key is null when the config is valid.
struct MasterConfigCheck {
  const char* key = nullptr;
  const char* reason = nullptr;
  [[nodiscard]] constexpr bool ok() const { return key == nullptr; }
};

[[nodiscard]] constexpr MasterConfigCheck check(const MasterConfig& c) {
  // A period below 100 µs leaves no bus time for the rig's frames even on CAN FD; above 100 ms the
  // heartbeat and stale-PDO supervision (counted in periods) is too slow to matter.
  if (c.period_ns < 100'000 || c.period_ns > 100'000'000) return {"period_ns", "must be 100 us … 100 ms"};
  if (c.boot_timeout_ns <= 0) return {"boot_timeout_ns", "must be > 0"};
  if (c.sdo_timeout_ns <= 0) return {"sdo_timeout_ns", "must be > 0"};
  if (c.enable_timeout_ns <= 0) return {"enable_timeout_ns", "must be > 0"};
  if (c.stale_cycles < 1 || c.stale_cycles > 100) return {"stale_cycles", "must be 1 … 100"};
  if (c.max_torque_permille == 0 || c.max_torque_permille > 32767) {
    return {"max_torque_permille", "must be 1 … 32767 (the target torque 0x6071 is an int16)"};
  }
  return {};
}

}  // namespace vforce::hal::canopen
