#include "vforce/sim/can_run.hpp"

#include <algorithm>
#include <cstdint>
#include <memory>

#include "vforce/app/rig_cycle.hpp"
#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/hal/seconds_ns.hpp"
#include "vforce/setup/scenario_task.hpp"
#include "vforce/sim/candump_log.hpp"
#include "vforce/sim/closed_loop.hpp"

namespace vforce::sim {
namespace {

namespace co = hal::canopen;
namespace rig = hal::canopen::rig;

// Endpoints: 0 the master, 1…4 the devices (rig::kDeviceNodes order), 5 a listener (the candump
// log), 6 a stranger (malformed frames, a foreign SYNC).
using Bus = hal::VirtualCanBus<7, 512>;
constexpr std::size_t kMaster = 0;
constexpr std::size_t kListener = 5;
constexpr std::size_t kStranger = 6;
constexpr std::int64_t kStartupRoundNs = 100'000;  // the master's clock per start-up round
constexpr std::uint64_t kMaxStartupRounds = 200'000;

// The malformed frames a stranger sends, in turn: a drive TPDO with the wrong length, an FD TPDO
// with the wrong padding, a COB-ID of no node of the rig, an extended identifier, an SDO answer
// nobody asked for, a three-byte heartbeat, and a remote frame on a drive's TPDO.
hal::CanFrame garbage(std::uint64_t n) {
  hal::CanFrame f;
  switch (n % 7) {
    case 0: f.id = 0x181; f.length = 8; break;
    case 1: f.id = 0x183; f.length = 16; f.fd = true; break;
    case 2: f.id = 0x123; f.length = 2; break;
    case 3: f.id = 0x1234567; f.extended = true; f.length = 4; break;
    case 4: f.id = 0x582; f.length = 8; break;
    case 5: f.id = 0x702; f.length = 3; break;
    default: f.id = 0x182; f.remote = true; f.length = 0; break;
  }
  for (std::size_t i = 0; i < f.length; ++i) f.data[i] = static_cast<std::uint8_t>(0xA5 ^ i);
  return f;
}

// The faults of the bus (foreign-sync, bus-*), which the devices do not see: each takes effect at
// its run time; a foreign SYNC then comes from the stranger in every cycle.
class BusFaults {
 public:
  explicit BusFaults(const std::vector<DeviceFault>& faults) {
    for (const DeviceFault& f : faults) {
      if (acts_on_bus(f)) pending_.push_back(f);
    }
  }
  // Errors: a rule the bus refuses (more rules than it holds), as text.
  [[nodiscard]] std::string apply_due(std::int64_t run_ns, Bus& bus) {
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (hal::seconds_to_ns(it->at_s).value_or(INT64_MAX) > run_ns) {
        ++it;
        continue;
      }
      if (it->kind == DeviceFaultKind::kForeignSync) {
        foreign_sync_ = true;
      } else if (bus.add_fault_rule(rule_of(*it)) != hal::CanStatus::kOk) {
        return "fault " + to_string(*it) + ": the bus holds no more fault rules";
      }
      it = pending_.erase(it);
    }
    return "";
  }
  // Another node's SYNC, without a counter, once per cycle after foreign-sync took effect.
  void send_foreign_sync(Bus& bus) const {
    if (!foreign_sync_) return;
    hal::CanFrame sync;
    sync.id = hal::canopen::kSyncCobId;
    sync.length = 0;
    (void)bus.endpoint(kStranger).send(sync);
  }

 private:
  static hal::CanFaultRule rule_of(const DeviceFault& f) {
    hal::CanFaultRule rule;
    switch (f.kind) {
      case DeviceFaultKind::kBusCorrupt: rule.corrupt_probability = f.value; break;
      case DeviceFaultKind::kBusDuplicate: rule.duplicate_probability = f.value; break;
      case DeviceFaultKind::kBusDelay:
        rule.delay_probability = f.value;
        rule.delay_ns = hal::seconds_to_ns(f.delay_ms * 1e-3).value_or(0);
        break;
      case DeviceFaultKind::kBusReorder: rule.reorder_probability = f.value; break;
      default: break;
    }
    return rule;
  }

  std::vector<DeviceFault> pending_;
  bool foreign_sync_ = false;
};

template <typename Scalar>
CanRunResult run(const setup::Scenario& scenario, const CanRunOptions& options) {
  CanRunResult result;
  // The image path the camera sees, as the in-process run forms it (the firmware gets it as data).
  std::vector<Eigen::Vector2d> path_px;
  {
    RunResult prepared;
    RunOptions files;
    if (!prepare_rig(scenario, files, prepared, path_px)) {
      result.error = prepared.error;
      return result;
    }
  }
  auto task = std::make_unique<setup::ScenarioTask<Scalar>>();  // the firmware's set-up, as vforce-fw's
  if (const std::string error = task->init(scenario, path_px); !error.empty()) {
    result.error = error;
    return result;
  }
  const std::uint32_t saturated_before = fixed::saturation_events();

  auto bus = std::make_unique<Bus>(options.seed);
  for (std::size_t i = 0; i < Bus::kEndpoints; ++i) (void)bus->open(i, true);
  CanDevicesOptions device_options;
  device_options.timeseries_csv_path = options.timeseries_csv_path;
  device_options.image_path_csv_path = options.image_path_csv_path;
  device_options.faults = options.faults;
  // The firmware's orderly end (as vforce-fw): after the last control tick one cycle sends the
  // quick stop and two more confirm it; the devices serve them, the summary scores the run only.
  constexpr int kEndCycles = 3;
  device_options.duration_s = scenario.task.duration_s + kEndCycles * scenario.task.control_period_s;
  device_options.score_duration_s = scenario.task.duration_s;
  const auto run_ticks = static_cast<std::uint64_t>(std::llround(scenario.task.duration_s / scenario.task.control_period_s)) + 1;
  device_options.mode = options.realtime ? CanDevicesMode::kRealtime : CanDevicesMode::kLockstep;
  const CanDevicesTransports transports{&bus->endpoint(1), &bus->endpoint(2), &bus->endpoint(3), &bus->endpoint(4)};
  std::unique_ptr<SimCanDevices> devices = SimCanDevices::create(scenario, transports, device_options, result.error);
  if (!devices) return result;

  using Task = typename setup::ScenarioTask<Scalar>::Task;
  auto cycle = std::make_unique<app::RigCycle<Task>>(bus->endpoint(kMaster), task->mutable_task(), task->supervision());
  CandumpLog log;
  if (!options.candump_path.empty() && !log.open(options.candump_path)) {
    result.error = "cannot write " + options.candump_path;
    return result;
  }
  std::int64_t now_ns = 0;
  const auto drain_listener = [&] {
    hal::CanFrame frame;
    while (bus->endpoint(kListener).receive(frame) == hal::CanStatus::kOk) log.write(frame, now_ns);
  };

  // The frame loss, from the first frame on or (by default) from the first cycle on.
  const auto add_frame_loss = [&] {
    hal::CanFaultRule loss;
    loss.drop_probability = options.frame_loss;
    if (bus->add_fault_rule(loss) == hal::CanStatus::kOk) return true;
    result.error = "frame_loss: must be a probability in [0, 1]";
    return false;
  };
  if (options.frame_loss > 0.0 && options.loss_from_start && !add_frame_loss()) return result;
  co::MasterConfig config;
  config.period_ns = static_cast<std::int64_t>(std::llround(scenario.task.control_period_s * 1e9));
  config.sdo_retries = options.sdo_retries;
  devices->power_on();
  if (!cycle->start(config, now_ns)) {
    result.error = std::string("master: ") + co::to_string(cycle->master().fault().fault);
    return result;
  }
  // Start-up takes no simulated time on the devices; the master's own clock runs for its timeouts.
  while (!cycle->running() && !cycle->stopped() && result.startup_rounds < kMaxStartupRounds) {
    if (options.realtime) {
      (void)devices->service_realtime(now_ns);
    } else {
      (void)devices->service();
    }
    cycle->poll(now_ns);
    drain_listener();
    now_ns += kStartupRoundNs;
    ++result.startup_rounds;
  }

  if (options.frame_loss > 0.0 && !options.loss_from_start && !add_frame_loss()) return result;
  const std::int64_t first_ns = now_ns;
  // How the run stood before the orderly end (its quick stop is not the run's outcome).
  struct Snapshot {
    co::MasterPhase phase;
    co::MasterFaultInfo fault;
    app::StopRecord supervisor;
  };
  std::optional<Snapshot> snapshot;
  std::optional<std::int64_t> run_origin_ns;  // the master's time of the first control tick
  const auto note_quick_stops = [&](std::int64_t run_ns) {
    for (std::size_t i = 0; i < 2; ++i) {
      if (!result.drive_quick_stop_ns[i] && devices->drive(i).state() == co::cia402::State::kQuickStopActive) {
        result.drive_quick_stop_ns[i] = run_ns;
      }
    }
  };
  const auto run_time = [&](std::int64_t t_ns) { return run_origin_ns ? t_ns - *run_origin_ns : 0; };
  // Checked when the options were read; a time without nanoseconds never comes.
  const auto seconds_ns = [](double s) { return hal::seconds_to_ns(s).value_or(INT64_MAX); };
  BusFaults bus_faults(options.faults);

  if (!options.realtime) {
    std::uint64_t cycles_since_stop = 0;
    int end_cycles = 0;
    for (std::uint64_t k = 0; cycle->running() && end_cycles < kEndCycles; ++k) {
      const bool ending = result.control_ticks == run_ticks;
      const std::int64_t t_ns = first_ns + static_cast<std::int64_t>(k) * config.period_ns;
      now_ns = t_ns;
      (void)bus->set_time_ns(t_ns);
      cycle->begin(t_ns);
      if (run_origin_ns) {
        if (result.error = bus_faults.apply_due(run_time(t_ns), *bus); !result.error.empty()) return result;
      }
      bus_faults.send_foreign_sync(*bus);
      (void)devices->service();
      if (options.garbage_every_cycles > 0 && k % options.garbage_every_cycles == 0) {
        (void)bus->endpoint(kStranger).send(garbage(k / options.garbage_every_cycles));
      }
      cycle->poll(t_ns);
      if (ending && end_cycles++ == 0) {
        snapshot = Snapshot{cycle->master().phase(), cycle->master().fault(), cycle->supervisor().record()};
        if (!cycle->stopped()) cycle->drives().quick_stop();
      }
      const auto outcome = cycle->complete(t_ns);
      (void)devices->service();
      drain_listener();
      if (outcome.ran_task) {
        if (!run_origin_ns) run_origin_ns = t_ns;
        ++result.control_ticks;
      }
      result.last_cycle_ns = run_time(t_ns);
      if (!ending) note_quick_stops(run_time(t_ns));  // the orderly end is no reaction to a fault
      if (!ending && cycle->stopped() && ++cycles_since_stop > options.cycles_after_stop) break;
      if (devices->diverged()) break;
    }
  } else {
    // One clock, stepped by a tenth of the period: SYNC at t_k, inputs closed at t_k + T/2.
    const std::int64_t step_ns = config.period_ns / 10;
    std::int64_t next_sync_ns = first_ns;
    std::int64_t cycle_t_ns = 0;
    bool in_cycle = false;
    bool bus_off_done = false;
    std::optional<std::int64_t> ended_ns;  // the master stopped or died
    // Long enough for the drives' own supervision (their consumer heartbeat time) to act.
    const std::int64_t after_ns = std::max<std::int64_t>(static_cast<std::int64_t>(options.cycles_after_stop) * config.period_ns,
                                                         3 * std::int64_t{rig::kHeartbeatConsumerMs} * 1'000'000);
    for (now_ns = first_ns; !devices->finished(); now_ns += step_ns) {
      (void)bus->set_time_ns(now_ns);
      const std::int64_t run_ns = run_time(now_ns);
      const bool master_alive = !(run_origin_ns && options.master_dies_at_s >= 0.0 && run_ns >= seconds_ns(options.master_dies_at_s));
      if (run_origin_ns && options.master_bus_off_at_s >= 0.0 && !bus_off_done && run_ns >= seconds_ns(options.master_bus_off_at_s)) {
        (void)bus->set_bus_off(kMaster, true);
        bus_off_done = true;
      }
      if (master_alive && !in_cycle && now_ns >= next_sync_ns) {
        cycle_t_ns = next_sync_ns;
        cycle->begin(cycle_t_ns);
        in_cycle = true;
        if (run_origin_ns) {
          if (result.error = bus_faults.apply_due(run_ns, *bus); !result.error.empty()) return result;
        }
        bus_faults.send_foreign_sync(*bus);
      }
      (void)devices->service_realtime(now_ns);
      if (master_alive) {
        cycle->poll(now_ns);
        if (in_cycle && now_ns >= cycle_t_ns + config.period_ns / 2) {
          const auto outcome = cycle->complete(cycle_t_ns);
          in_cycle = false;
          next_sync_ns += config.period_ns;
          if (outcome.ran_task) {
            if (!run_origin_ns) run_origin_ns = cycle_t_ns;
            ++result.control_ticks;
          }
          result.last_cycle_ns = run_time(cycle_t_ns);
          (void)devices->service_realtime(now_ns);
        }
      }
      drain_listener();
      note_quick_stops(run_time(now_ns));
      if (!ended_ns && (cycle->stopped() || !master_alive)) ended_ns = now_ns;
      if (ended_ns && now_ns - *ended_ns > after_ns) break;
      if (devices->diverged()) break;
    }
  }

  const std::int64_t origin_ns = run_origin_ns.value_or(first_ns);
  result.phase = snapshot ? snapshot->phase : cycle->master().phase();
  result.master_fault = snapshot ? snapshot->fault : cycle->master().fault();
  if (result.master_fault.fault != co::MasterFault::kNone) result.master_fault.t_ns -= origin_ns;
  result.supervisor = snapshot ? snapshot->supervisor : cycle->supervisor().record();
  if (result.supervisor.reason != app::StopReason::kNone) result.supervisor.t_ns -= origin_ns;
  result.counters = cycle->master().counters();
  if (const std::string error = devices->finish(); !error.empty()) result.error = error;
  if (!log.close()) result.error = "write failed: " + options.candump_path;
  result.summary = devices->summary();
  result.summary.weight_drift = task->weight_drift();
  result.summary.weight_norm_ratio = task->weight_norm_ratio();
  const auto norms = task->task().controller().weight_norms();
  for (std::size_t i = 0; i < 4; ++i) result.summary.weight_norm_final[i] = static_cast<double>(norms[i]);
  result.summary.projection_hits = task->projection_hits();
  result.summary.saturation_events = fixed::saturation_events() - saturated_before;
  result.records = devices->records();
  result.summary.image_error_count_peak = cycle->supervisor().tracking().peak_image_count();
  result.summary.force_error_count_peak = cycle->supervisor().tracking().peak_force_count();
  note_ending(options, result);
  return result;
}

}  // namespace

void note_ending(const CanRunOptions& options, CanRunResult& result) {
  RunSummary& s = result.summary;
  if (result.supervisor.reason != app::StopReason::kNone) {
    // The supervisor's stop is the first cause; the master then reports the stop it was asked for.
    std::string reason = std::string("supervisor: ") + app::to_string(result.supervisor.reason);
    if (result.supervisor.reason == app::StopReason::kTaskFault) {
      reason += std::string(" (") + app::to_string(result.supervisor.tick_status);
      if (result.supervisor.tick_status == app::TickStatus::kControllerFault) {
        reason += std::string(": ") + control::to_string(result.supervisor.step);
      }
      reason += ")";
    }
    s.stop_reason = reason;
    s.stop_time_s = static_cast<double>(result.supervisor.t_ns) * 1e-9;
  } else if (result.master_fault.fault != hal::canopen::MasterFault::kNone) {
    std::string reason = std::string("master: ") + hal::canopen::to_string(result.master_fault.fault);
    if (result.master_fault.node != 0) reason += " (node " + std::to_string(result.master_fault.node) + ")";
    s.stop_reason = reason;
    s.stop_time_s = static_cast<double>(result.master_fault.t_ns) * 1e-9;
  } else if (s.diverged) {
    s.stop_reason = "plant diverged";
    s.stop_time_s = s.sim_time_s;
  }
  std::optional<double> first;
  const auto earliest = [&first](double at_s) {
    if (at_s >= 0.0 && (!first || at_s < *first)) first = at_s;
  };
  for (const DeviceFault& f : options.faults) earliest(f.at_s);
  earliest(options.master_dies_at_s);
  earliest(options.master_bus_off_at_s);
  s.fault_time_s = first;
}

CanRunResult run_can_lockstep(const setup::Scenario& scenario, const CanRunOptions& options) {
  if (scenario.controller.kind != setup::ControllerKind::kAdaptive) {
    CanRunResult result;
    result.error = "controller.kind: the CAN run needs the adaptive controller";
    return result;
  }
  return app::with_controller_scalar(scenario.controller.scalar, [&](auto scalar) {
    return run<typename decltype(scalar)::type>(scenario, options);
  });
}

}  // namespace vforce::sim
