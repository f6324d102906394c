// The replay image (vforce-mps2-replay-float, -double on the M7; vforce-mps2-an385-replay-* on the
// M3): the paper's task, as the board runs it, over the paper-robust run recorded by the host
// simulator (vforce-record; embedded in the image's .recording section). For every tick it counts
// the task's instructions (SysTick under QEMU's -icount: one tick per 40 instructions) and
// compares its torque with the host's. It reports by semihosting: the torque checksum (and the
// host's), the largest torque difference, the instruction count of every step (run-length
// encoded, in order), the stack the step used, and whether each stays within its budget; exit
// status 0 when all do.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "instruction_counter.hpp"
#include "semihosting.hpp"
#include "stack_watermark.hpp"
#include "text_buffer.hpp"
#include "vforce/app/controller_scalar.hpp"
#include "vforce/replay/replay_run.hpp"
#include "vforce/replay/fnv1a.hpp"

#ifndef VFORCE_REPLAY_SCALAR
#error "VFORCE_REPLAY_SCALAR (float, double or fixed) must be defined"
#endif

namespace {

namespace board = vforce::board::mps2;
namespace counter = vforce::board::mps2::instruction_counter;
using fixed = vforce::app::FixedControllerScalar;  // VFORCE_REPLAY_SCALAR=fixed
using Scalar = VFORCE_REPLAY_SCALAR;
constexpr bool kIsFixed = !std::is_floating_point_v<Scalar>;
constexpr bool kIsFloat = std::is_same_v<Scalar, float>;
constexpr const char* kScalarName = kIsFixed ? "fixed" : (kIsFloat ? "float" : "double");

// The host's torque for a tick, in this image's scalar (a template: the untaken branches are
// discarded).
template <typename S = Scalar>
S host_torque(const vforce::replay::RecordedTick& recorded, std::size_t j) {
  if constexpr (!std::is_floating_point_v<S>) {
    return S::from_raw(recorded.host_tau_fixed_raw[j]);
  } else if constexpr (std::is_same_v<S, float>) {
    return recorded.host_tau_float_nm[j];
  } else {
    return recorded.host_tau_double_nm[j];
  }
}
std::uint8_t host_status(const vforce::replay::RecordedTick& recorded) {
  return kIsFixed ? recorded.host_status_fixed : (kIsFloat ? recorded.host_status_float : recorded.host_status_double);
}

// The firmware's sizes, as on the host (vforce::sim::kPaperNeurons, kImagePathCapacity).
constexpr int kNeurons = 40;
constexpr std::size_t kPathCapacity = 1024;
using Replay = vforce::replay::ReplayRun<Scalar, kNeurons, kPathCapacity>;

#if !defined(VFORCE_STEP_INSTRUCTION_BUDGET) || !defined(VFORCE_STEP_STACK_BUDGET_BYTES) || \
    !defined(VFORCE_SOFT_FLOAT_SCALAR)
#error "the board's step budgets and VFORCE_SOFT_FLOAT_SCALAR must be defined (boards/mps2/CMakeLists.txt)"
#endif

// Budgets, the board's (its CMakeLists.txt says why; firmware/README.md, "Fixed cost and the M7
// and M3 boards"): the instructions of one full control step (the task's tick: the HAL reads,
// x_d, λ_d, d̂, the controller, the torque command) and its stack.
constexpr std::uint64_t kStepInstructionBudget = VFORCE_STEP_INSTRUCTION_BUDGET;
constexpr std::size_t kStepStackBudgetBytes = VFORCE_STEP_STACK_BUDGET_BYTES;
// The torques against the host's for the same inputs and scalar type: bit for bit. Every target
// builds without fused multiply-adds (-ffp-contract=off), the step calls no libm function but
// sqrt (correctly rounded everywhere), and soft-float arithmetic (libgcc's) rounds as IEEE 754
// says, so any difference is a miscompilation or a changed flag.
constexpr double kTorqueToleranceNm = 0.0;

// Whether every step after the first must take the same instructions. The step is written to a
// fixed cost, which holds where its arithmetic is the hardware's: integer types, and float and
// double on an FPU that has them (__ARM_FP bit 2: single, bit 3: double precision; the M7's
// FPv5-D16 has both). Soft-float routines (libgcc's __aeabi_dadd, __aeabi_fmul, …, newlib's sqrt)
// take paths that depend on their operands, so there the step's count varies: SysTick cannot
// tell the image's own instructions from the library's, and the counting plugin holds the own
// ones constant instead (tests/timing/qemu_exact_steps.sh). The board states which scalars are
// soft-float (its SOFT_FLOAT_SCALARS); this holds the statement to the compiler's.
#if defined(__ARM_FP)
constexpr unsigned kFpuPrecisions = __ARM_FP;
#else
constexpr unsigned kFpuPrecisions = 0;
#endif
constexpr bool kArithmeticInHardware =
    !std::is_floating_point_v<Scalar> || (kFpuPrecisions & (kIsFloat ? 4u : 8u)) != 0;
constexpr bool kStepCountConstant = VFORCE_SOFT_FLOAT_SCALAR == 0;
static_assert(kStepCountConstant == kArithmeticInHardware,
              "VFORCE_SOFT_FLOAT_SCALAR disagrees with the FPU the image is compiled for");

Replay g_replay;
board::TextBuffer<200> g_line;

}  // namespace

// The exact instruction count (tests/timing/qemu_insn_count.cpp, a QEMU plugin) is taken between
// the entries to these two, which do nothing; before the run they are called back to back once,
// so that the plugin can subtract their own cost.
extern "C" __attribute__((noipa, used)) void vforce_step_begin() { asm volatile(""); }
extern "C" __attribute__((noipa, used)) void vforce_step_end() { asm volatile(""); }

namespace {

// One full control step, kept out of line so that what is counted is exactly the task's tick.
__attribute__((noipa)) vforce::app::TickStatus timed_tick(Replay& replay, Scalar* tau_nm) {
  const auto report = replay.tick();
  tau_nm[0] = report.output.tau_nm(0);
  tau_nm[1] = report.output.tau_nm(1);
  return report.status;
}

// The step's instruction readings, run-length encoded as they come.
class RunLengthLine {
 public:
  void add(std::uint64_t instructions) {
    if (count_ > 0 && instructions == value_) {
      ++count_;
      return;
    }
    emit();
    value_ = instructions;
    count_ = 1;
  }
  void finish() {
    emit();
    if (g_line.size() > 0) g_line.append("\n").flush();
  }

 private:
  void emit() {
    if (count_ == 0) return;
    if (g_line.size() > 150) g_line.append("\n").flush();
    if (g_line.size() == 0) g_line.append("step_insns_runs");
    g_line.append(" ").append_uint(value_).append("x").append_uint(count_);
  }
  std::uint64_t value_ = 0;
  std::uint64_t count_ = 0;
};

int report_failure(const char* what) {
  g_line.clear();
  g_line.append("FAIL ").append(what).append("\n").flush();
  return 1;
}

}  // namespace

int main() {
  counter::start();
  const vforce::replay::Recording& recording = vforce::replay::recorded_run();
  const vforce::replay::ReplayStatus status = g_replay.init(recording);
  if (status != vforce::replay::ReplayStatus::kOk) return report_failure(vforce::replay::to_string(status));

  vforce::replay::Fnv1a64 checksum;
  vforce::replay::Fnv1a64 host_checksum;
  double max_difference_nm = 0.0;
  std::size_t failed_ticks = 0;
  std::size_t status_mismatches = 0;
  std::uint64_t first_insns = 0, min_insns = ~std::uint64_t{0}, max_insns = 0, total_insns = 0;
  RunLengthLine runs;

  vforce_step_begin();
  vforce_step_end();
  const std::uintptr_t loop_sp = board::repaint_below_current_sp();
  for (std::size_t k = 0; k < recording.tick_count; ++k) {
    const vforce::replay::RecordedTick& recorded = recording.ticks[k];
    g_replay.present(k);
    Scalar tau_nm[2];
    const std::uint32_t start = counter::now_ticks();
    vforce_step_begin();
    const vforce::app::TickStatus tick_status = timed_tick(g_replay, tau_nm);
    vforce_step_end();
    const std::uint32_t end = counter::now_ticks();
    const std::uint64_t insns = counter::ticks_to_instructions(counter::elapsed_ticks(start, end));

    runs.add(insns);
    if (k == 0) {
      first_insns = insns;
    } else {  // the first step differs (no previous q̇_r yet): the constant count is from the second on
      min_insns = insns < min_insns ? insns : min_insns;
      max_insns = insns > max_insns ? insns : max_insns;
      total_insns += insns;
    }
    failed_ticks += tick_status != vforce::app::TickStatus::kOk;
    status_mismatches += static_cast<std::uint8_t>(tick_status) != host_status(recorded);
    for (std::size_t j = 0; j < 2; ++j) {
      const Scalar host = host_torque(recorded, j);
      checksum.add_bits(tau_nm[j]);
      host_checksum.add_bits(host);
      const double difference = std::fabs(static_cast<double>(tau_nm[j]) - static_cast<double>(host));
      max_difference_nm = difference > max_difference_nm || difference != difference ? difference : max_difference_nm;
    }
  }
  const std::size_t step_stack_bytes = board::depth_below(loop_sp);
  runs.finish();

  const std::uint64_t steps_after_first = recording.tick_count - 1;
  g_line.clear();
  g_line.append("replay ").append(recording.scenario).append(" ").append(kScalarName).append(": ")
      .append_uint(recording.tick_count).append(" ticks, ").append_uint(failed_ticks).append(" failed\n").flush();
  g_line.append("torque_checksum ").append_hex_digits(checksum.value(), 16).append(" host ")
      .append_hex_digits(host_checksum.value(), 16).append("\n").flush();
  g_line.append("max_abs_dtau_vs_host_nm ").append_fixed(max_difference_nm, 12).append(" tolerance ")
      .append_fixed(kTorqueToleranceNm, 1).append(" (bit for bit)\n").flush();
  g_line.append("step_insns first ").append_uint(first_insns).append(" min ").append_uint(min_insns)
      .append(" max ").append_uint(max_insns).append(" mean ")
      .append_fixed(static_cast<double>(total_insns) / static_cast<double>(steps_after_first), 1)
      .append(" quantum ").append_uint(counter::kInstructionsPerTick).append(" budget ")
      .append_uint(kStepInstructionBudget).append("\n").flush();
  g_line.append("step_stack_bytes ").append_uint(step_stack_bytes).append(" budget ")
      .append_uint(kStepStackBudgetBytes).append("\n").flush();
  g_line.append("replay_object_bytes ").append_uint(sizeof(Replay)).append(" task_bytes ")
      .append_uint(sizeof(Replay::Task)).append("\n").flush();

  int failures = 0;
  if (failed_ticks != 0 || status_mismatches != 0) failures += report_failure("a tick failed or its status differs from the host's");
  if (!(max_difference_nm <= kTorqueToleranceNm) || checksum.value() != host_checksum.value()) {
    failures += report_failure("torques differ from the host's");
  }
  if (kStepCountConstant && max_insns - min_insns > counter::kInstructionsPerTick) {
    failures += report_failure("step instruction count not constant (max - min > one quantum)");
  }
  if (max_insns > kStepInstructionBudget) failures += report_failure("step instructions over budget");
  if (step_stack_bytes > kStepStackBudgetBytes) failures += report_failure("step stack over budget");
  g_line.clear();
  g_line.append(failures == 0 ? "replay: pass\n" : "replay: FAIL\n").flush();
  return failures == 0 ? 0 : 1;
}
