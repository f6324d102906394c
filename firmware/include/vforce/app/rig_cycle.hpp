// One control cycle of the rig over CANopen: the master's SYNC and PDOs around one tick of the
// control task, and the supervisor after it. The same code runs in vforce-fw (SocketCAN, real time
// or lockstep) and in the host simulator's in-process CAN run (virtual bus), so both follow one
// timing model: the samples latched at SYNC k (t_k) give a torque that is sent before SYNC k+1
// and that the drives apply on receipt; in lockstep the plant stands still meanwhile, so the
// torque acts from t_k, as in the in-process loop.
//
// Usage per cycle: begin(t_k); poll(now) until inputs_complete() or the caller's deadline;
// complete(t_k). Start-up: start(config, now), then poll(now) until running() or stopped().
#pragma once

#include <cstdint>

#include "vforce/app/supervisor.hpp"
#include "vforce/hal/canopen/rig_devices.hpp"
#include "vforce/hal/canopen/rig_master.hpp"

namespace vforce::app {

template <class Task>
class RigCycle {
 public:
  using Report = typename Task::Report;

  RigCycle(hal::CanTransport& bus, Task& task, const SupervisorConfig& supervision = {})
      : master_(bus), drives_(master_), force_(master_), camera_(master_), task_(task), supervisor_(supervision) {}
  RigCycle(const RigCycle&) = delete;
  RigCycle& operator=(const RigCycle&) = delete;

  [[nodiscard]] bool start(const hal::canopen::MasterConfig& config, std::int64_t now_ns) {
    return master_.start(config, now_ns);
  }
  void poll(std::int64_t now_ns) { master_.poll(now_ns); }
  [[nodiscard]] bool running() const { return master_.cycles_running(); }
  [[nodiscard]] bool stopped() const { return master_.phase() == hal::canopen::MasterPhase::kStopped; }

  void begin(std::int64_t t_ns) { (void)master_.begin_cycle(t_ns); }
  [[nodiscard]] bool inputs_complete() const { return master_.inputs_complete(); }

  // Closes the input window, runs the task when the drives are enabled (else it reports kOk with
  // ran_task false), lets the supervisor judge it, and sends the RPDOs.
  struct Outcome {
    bool ran_task = false;
    Report report{};
  };
  Outcome complete(std::int64_t t_ns) {
    Outcome outcome;
    master_.poll(t_ns);
    master_.close_inputs(t_ns);
    if (master_.phase() == hal::canopen::MasterPhase::kOperational) {
      outcome.ran_task = true;
      outcome.report = task_.tick(drives_, force_, camera_, t_ns);
      (void)supervisor_.after_tick(outcome.report, drives_, t_ns);
    }
    master_.finish_cycle(t_ns);
    return outcome;
  }

  [[nodiscard]] const hal::canopen::RigMaster& master() const { return master_; }
  [[nodiscard]] const Supervisor& supervisor() const { return supervisor_; }
  [[nodiscard]] hal::canopen::RigJointDrives& drives() { return drives_; }

 private:
  hal::canopen::RigMaster master_;
  hal::canopen::RigJointDrives drives_;
  hal::canopen::RigForceSensor force_;
  hal::canopen::RigFeatureCamera camera_;
  Task& task_;
  Supervisor supervisor_;
};

}  // namespace vforce::app
