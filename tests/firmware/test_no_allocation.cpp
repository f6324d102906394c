// The controller allocates nothing after init: 10,000 closed-loop ticks of the paper's task (the
// controller step with its trajectory, force profile and HAL reads) with every heap entry point
// counted. The plant's own integration (the host simulator, not firmware) runs outside the window.
//
// Counted: global operator new/new[] (all forms), and — outside sanitizer builds, whose runtime
// owns malloc — malloc/calloc/realloc themselves. Eigen's own guard is armed as well:
// EIGEN_RUNTIME_NO_MALLOC with set_is_malloc_allowed(false), reported through eigen_assert, which
// is redefined here so that it also counts in release builds (NDEBUG would compile it out).
#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "support/counting_heap.hpp"

#include "support/eigen_malloc_guard.hpp"  // before Eigen

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "vforce/app/rig_cycle.hpp"
#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/sim/canopen/virtual_drive.hpp"
#include "vforce/sim/canopen/virtual_sensors.hpp"
#include "vforce/sim/closed_loop.hpp"

namespace vforce::sim {
namespace {

// Counts heap calls and Eigen violations while alive.
class HeapWatch {
 public:
  HeapWatch() {
    Eigen::internal::set_is_malloc_allowed(false);
    vforce::testing::start_counting_heap_calls();
  }
  ~HeapWatch() {
    heap_calls_ += vforce::testing::stop_counting_heap_calls();
    Eigen::internal::set_is_malloc_allowed(true);
  }
  HeapWatch(const HeapWatch&) = delete;
  HeapWatch& operator=(const HeapWatch&) = delete;
  static inline std::atomic<std::size_t> heap_calls_{0};  // summed over every watch
};

struct Counts {
  std::size_t heap_calls;
  std::size_t eigen_violations;
};

Counts reset_counts() {
  const Counts before{HeapWatch::heap_calls_.exchange(0), vforce::testing::eigen_violations.exchange(0)};
  return before;
}

TEST(NoAllocation, TheCounterSeesAnAllocation) {
  (void)reset_counts();
  int* volatile leaked_on_purpose = nullptr;  // volatile: new/delete pairs may be elided
  {
    HeapWatch watch;
    leaked_on_purpose = new int(7);
  }
  delete leaked_on_purpose;
  EXPECT_GE(reset_counts().heap_calls, 1u);
  if (vforce::testing::heap_counts_malloc()) {
    {
      HeapWatch watch;
      void* volatile p = std::malloc(16);  // volatile: the pair may not be elided
      std::free(p);
    }
    EXPECT_EQ(reset_counts().heap_calls, 1u);
  }
}

TEST(NoAllocation, EigensGuardSeesADynamicMatrix) {
  (void)reset_counts();
  {
    HeapWatch watch;
    Eigen::MatrixXd dynamic(3, 3);  // heap-allocated by Eigen
    dynamic.setZero();
  }
  EXPECT_GE(reset_counts().eigen_violations, 1u);
}

// paper-robust's rig and its adaptive task, set up (which may allocate; what is measured may not).
template <typename Scalar>
struct PaperRobust {
  setup::Scenario scenario;
  std::unique_ptr<SimRig> rig;
  std::unique_ptr<AdaptiveSimTask<Scalar>> task;
};

template <typename Scalar>
void set_up(PaperRobust<Scalar>& out) {
  const setup::ScenarioLoad load = setup::load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/paper-robust.yaml");
  ASSERT_TRUE(load.scenario.has_value()) << load.error;
  out.scenario = *load.scenario;
  std::string error;
  out.rig = SimRig::create(out.scenario, error);
  ASSERT_TRUE(out.rig) << error;
  const auto path_px = model::image_path_px(out.rig->camera_model(), out.scenario.truth.surface,
                                     out.scenario.task.image_path_r1_range_m, out.scenario.task.image_path_spacing_m);
  out.task = std::make_unique<AdaptiveSimTask<Scalar>>();
  ASSERT_EQ(out.task->init(out.scenario, path_px), "");
}

template <typename Scalar>
void expect_no_heap_in_ticks() {
  PaperRobust<Scalar> setup;
  ASSERT_NO_FATAL_FAILURE(set_up(setup));
  std::unique_ptr<SimRig>& rig = setup.rig;
  std::unique_ptr<AdaptiveSimTask<Scalar>>& task = setup.task;

  (void)reset_counts();
  std::size_t faulted = 0;
  for (int k = 0; k < 10000; ++k) {
    {
      HeapWatch watch;
      const TickRecord record = task->tick(*rig, rig->now_ns());
      faulted += record.status != vforce::app::TickStatus::kOk ? 1u : 0u;
    }
    rig->advance();
  }
  const Counts counts = reset_counts();
  EXPECT_EQ(counts.heap_calls, 0u);
  EXPECT_EQ(counts.eigen_violations, 0u);
  EXPECT_EQ(faulted, 0u);  // the ticks did the real work, not an early return
  EXPECT_GT(rig->plant().tool_position_m()(0), rig->start_point_m()(0) + 0.01);  // the tool moved
}

TEST(NoAllocation, TenThousandClosedLoopTicksInDouble) { expect_no_heap_in_ticks<double>(); }
TEST(NoAllocation, TenThousandClosedLoopTicksInFloat) { expect_no_heap_in_ticks<float>(); }

// The same task over the CANopen master: each cycle's SYNC, TPDOs (encoded here from the rig's
// samples and sent from the devices' endpoints), the master's decoding, the HAL conversions, the
// supervisor and the RPDOs, 10,000 times with every heap entry point counted. The virtual devices
// take the rig through start-up (they allocate: host code) and are then left out.
namespace canloop {

namespace co = hal::canopen;
using Bus = hal::VirtualCanBus<5, 64>;

hal::CanFrame fd_frame(std::uint32_t id, std::uint8_t length) {
  hal::CanFrame f;
  f.id = id;
  f.fd = true;
  f.bit_rate_switch = true;
  f.length = length;
  return f;
}

template <typename Scalar>
void expect_no_heap_in_can_cycles() {
  PaperRobust<Scalar> setup;
  ASSERT_NO_FATAL_FAILURE(set_up(setup));
  const setup::Scenario& scenario = setup.scenario;
  std::unique_ptr<SimRig>& rig = setup.rig;
  std::unique_ptr<AdaptiveSimTask<Scalar>>& task = setup.task;

  auto bus = std::make_unique<Bus>();
  for (std::size_t i = 0; i < 5; ++i) ASSERT_EQ(bus->open(i, true), hal::CanStatus::kOk);
  co::DriveUnits units;
  units.counts_per_rev = static_cast<std::int32_t>(scenario.encoder.counts_per_rev);
  units.rated_torque_nm = 20.0;
  units.max_torque_permille = 2500;
  canopen::VirtualDrive drive1(bus->endpoint(1), 1, units);
  canopen::VirtualDrive drive2(bus->endpoint(2), 2, units);
  canopen::VirtualForceSensor ft(bus->endpoint(3), 3);
  canopen::VirtualCamera camera(bus->endpoint(4), 4);
  std::array<canopen::CanopenDevice*, 4> devices{&drive1, &drive2, &ft, &camera};
  using Task = typename AdaptiveSimTask<Scalar>::Task;
  auto cycle = std::make_unique<app::RigCycle<Task>>(bus->endpoint(0), task->mutable_task());

  std::int64_t now_ns = 0;
  for (canopen::CanopenDevice* d : devices) d->power_on(now_ns);
  ASSERT_TRUE(cycle->start(co::MasterConfig{}, now_ns));
  for (int round = 0; round < 5000 && !cycle->running(); ++round) {
    for (canopen::CanopenDevice* d : devices) d->process(now_ns);
    cycle->poll(now_ns);
    now_ns += 100'000;
  }
  ASSERT_TRUE(cycle->running()) << co::to_string(cycle->master().fault().fault);
  for (int k = 0; k < 10 && cycle->master().phase() == co::MasterPhase::kEnabling; ++k) {
    now_ns += 1'000'000;
    cycle->begin(now_ns);
    const CameraFrame& first = rig->last_feature();  // the task's first tick needs a frame
    camera.frame_ready(first.frame_counter, now_ns, now_ns, {first.x_px(0), first.x_px(1)}, first.visible);
    drive1.set_joint_state(rig->last_joints().q_rad(0), rig->last_joints().dq_rad_s(0));
    drive2.set_joint_state(rig->last_joints().q_rad(1), rig->last_joints().dq_rad_s(1));
    ft.set_reading({rig->last_force().force_sensor_n(0), rig->last_force().force_sensor_n(1)}, false);
    for (canopen::CanopenDevice* d : devices) d->process(now_ns);
    (void)cycle->complete(now_ns);
    for (canopen::CanopenDevice* d : devices) d->process(now_ns);
  }
  ASSERT_EQ(cycle->master().phase(), co::MasterPhase::kOperational)
      << co::to_string(cycle->master().fault().fault) << " / " << app::to_string(cycle->supervisor().record().reason)
      << " " << app::to_string(cycle->supervisor().record().tick_status) << " "
      << control::to_string(cycle->supervisor().record().step);

  (void)reset_counts();
  std::uint64_t ran = 0;
  const double counts_per_rad = static_cast<double>(units.counts_per_rev) / co::kTwoPi;
  for (int k = 0; k < 10000; ++k) {
    now_ns += 1'000'000;
    std::array<std::int16_t, 2> permille{};
    {
      HeapWatch watch;
      cycle->begin(now_ns);
      if (k % 10 == 0) {  // the devices' heartbeats, every 10 ms
        for (std::size_t i = 1; i <= 4; ++i) {
          (void)bus->endpoint(i).send(co::heartbeat_frame(static_cast<co::NodeId>(i), co::NmtState::kOperational));
        }
      }
      const EncoderReading& j = rig->last_joints();
      for (std::size_t i = 0; i < 2; ++i) {
        hal::CanFrame f = fd_frame(0x181 + static_cast<std::uint32_t>(i), 12);
        co::put_le(&f.data[0], 0x0037, 2);
        co::put_le(&f.data[2], static_cast<std::uint32_t>(static_cast<std::int32_t>(std::llround(j.q_rad(static_cast<Eigen::Index>(i)) * counts_per_rad))), 4);
        co::put_le(&f.data[6], static_cast<std::uint32_t>(static_cast<std::int32_t>(std::llround(j.dq_rad_s(static_cast<Eigen::Index>(i)) * counts_per_rad))), 4);
        (void)bus->endpoint(1 + i).send(f);
      }
      const CameraFrame& x = rig->last_feature();
      hal::CanFrame c = fd_frame(0x184, 16);
      co::put_le(&c.data[0], static_cast<std::uint32_t>(static_cast<std::int32_t>(std::llround(x.x_px(0) * 64.0))), 4);
      co::put_le(&c.data[4], static_cast<std::uint32_t>(static_cast<std::int32_t>(std::llround(x.x_px(1) * 64.0))), 4);
      co::put_le(&c.data[8], x.frame_counter, 4);
      co::put_le(&c.data[12], 0, 4);
      (void)bus->endpoint(4).send(c);
      const ForceReading& fs = rig->last_force();
      hal::CanFrame f = fd_frame(0x183, 12);
      co::put_le(&f.data[0], static_cast<std::uint32_t>(static_cast<std::int32_t>(std::llround(fs.force_sensor_n(0) * 1e3))), 4);
      co::put_le(&f.data[4], static_cast<std::uint32_t>(static_cast<std::int32_t>(std::llround(fs.force_sensor_n(1) * 1e3))), 4);
      (void)bus->endpoint(3).send(f);
      cycle->poll(now_ns);
      ran += cycle->complete(now_ns).ran_task && !cycle->stopped() ? 1u : 0u;
      hal::CanFrame rx;
      for (std::size_t i = 0; i < 2; ++i) {
        while (bus->endpoint(1 + i).receive(rx) == hal::CanStatus::kOk) {
          if (rx.id == 0x201 + i) permille[i] = static_cast<std::int16_t>(co::get_le(&rx.data[2], 2));
        }
      }
      for (std::size_t i = 3; i < 5; ++i) {
        while (bus->endpoint(i).receive(rx) == hal::CanStatus::kOk) {
        }
      }
    }
    ASSERT_TRUE(rig->drives().command_torque({permille[0] * 0.02, permille[1] * 0.02}) == hal::DeviceStatus::kOk);
    rig->advance();
  }
  const Counts counts = reset_counts();
  EXPECT_EQ(counts.heap_calls, 0u);
  EXPECT_EQ(counts.eigen_violations, 0u);
  EXPECT_EQ(ran, 10000u) << co::to_string(cycle->master().fault().fault) << " / "
                         << app::to_string(cycle->supervisor().record().reason);
  EXPECT_GT(rig->plant().tool_position_m()(0), rig->start_point_m()(0) + 0.01);  // the tool moved
}

}  // namespace canloop

TEST(NoAllocation, TenThousandCanCyclesOfMasterAndTaskInDouble) { canloop::expect_no_heap_in_can_cycles<double>(); }
TEST(NoAllocation, TenThousandCanCyclesOfMasterAndTaskInFloat) { canloop::expect_no_heap_in_can_cycles<float>(); }

}  // namespace
}  // namespace vforce::sim
