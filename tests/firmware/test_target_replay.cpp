// On a Linux cross target (under QEMU user mode): the paper-robust run that the host simulator
// recorded (the host build's vforce-record, compiled in) replayed through the HAL's interfaces by
// this target's build of the task. Its 10,001 ticks allocate nothing (every heap entry point
// counted, Eigen's own guard armed), and its torques, float, double and fixed point, are the host's
// bit for bit.
#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "support/counting_heap.hpp"

#include "support/eigen_malloc_guard.hpp"  // before Eigen

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <bit>
#include <cstdint>
#include <memory>
#include <type_traits>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/app/paper_task.hpp"
#include "vforce/replay/replay_run.hpp"

namespace {

using vforce::replay::Recording;
using vforce::replay::recorded_run;
using vforce::replay::ReplayStatus;
template <typename Scalar>
using Replay = vforce::replay::ReplayRun<Scalar, vforce::app::kPaperNeurons, vforce::app::kImagePathCapacity>;

TEST(TargetReplay, TheCounterSeesAnAllocationAndEigensGuardADynamicMatrix) {
  vforce::testing::start_counting_heap_calls();
  int* volatile leaked_on_purpose = new int(7);  // volatile: the pair may not be elided
  const std::size_t calls = vforce::testing::stop_counting_heap_calls();
  delete leaked_on_purpose;
  EXPECT_GE(calls, 1u);
  vforce::testing::eigen_violations = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  {
    Eigen::MatrixXd dynamic(3, 3);
    dynamic.setZero();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GE(vforce::testing::eigen_violations.load(), 1u);
}

template <typename Scalar>
void expect_the_hosts_run_without_the_heap() {
  const Recording& recording = recorded_run();
  auto replay = std::make_unique<Replay<Scalar>>();
  ASSERT_EQ(replay->init(recording), ReplayStatus::kOk);
  std::size_t heap_calls = 0, ok_ticks = 0, other_torques = 0;
  vforce::testing::eigen_violations = 0;
  for (std::size_t k = 0; k < recording.tick_count; ++k) {
    replay->present(k);
    Eigen::internal::set_is_malloc_allowed(false);
    vforce::testing::start_counting_heap_calls();
    const auto report = replay->tick();
    heap_calls += vforce::testing::stop_counting_heap_calls();
    Eigen::internal::set_is_malloc_allowed(true);
    const vforce::replay::RecordedTick& tick = recording.ticks[k];
    ok_ticks += report.status == vforce::app::TickStatus::kOk;
    for (std::size_t j = 0; j < 2; ++j) {
      const Scalar here = report.output.tau_nm(static_cast<Eigen::Index>(j));
      if constexpr (std::is_same_v<Scalar, double>) {
        other_torques += std::bit_cast<std::uint64_t>(here) != std::bit_cast<std::uint64_t>(tick.host_tau_double_nm[j]);
      } else if constexpr (std::is_same_v<Scalar, float>) {
        other_torques += std::bit_cast<std::uint32_t>(here) != std::bit_cast<std::uint32_t>(tick.host_tau_float_nm[j]);
      } else {
        other_torques += here.raw() != tick.host_tau_fixed_raw[j];
      }
    }
  }
  EXPECT_EQ(heap_calls, 0u);
  EXPECT_EQ(vforce::testing::eigen_violations.load(), 0u);
  EXPECT_EQ(ok_ticks, recording.tick_count);  // every tick did the whole step
  EXPECT_EQ(other_torques, 0u) << "torques (of " << 2 * recording.tick_count << ") not the host's bit for bit";
}

TEST(TargetReplay, DoubleRunsTheHostsTorquesWithoutTheHeap) { expect_the_hosts_run_without_the_heap<double>(); }
TEST(TargetReplay, FloatRunsTheHostsTorquesWithoutTheHeap) { expect_the_hosts_run_without_the_heap<float>(); }
TEST(TargetReplay, FixedPointRunsTheHostsTorquesWithoutTheHeap) {
  expect_the_hosts_run_without_the_heap<vforce::app::FixedControllerScalar>();
}

}  // namespace
