// vforce-replay-steps: the recorded paper-robust run through the task on the host, in float or
// double, one call of vforce_timed_tick_<scalar>() per tick: the function whose instructions
// callgrind counts per call (tests/timing/callgrind_steps.sh). Prints the ticks, the failures
// and the torques' checksum (replay/fnv1a.hpp; compare the bare-metal image's).
#include <cstdio>
#include <cstring>
#include <memory>

#include "vforce/replay/replay_run.hpp"
#include "vforce/replay/fnv1a.hpp"
#include "vforce/sim/closed_loop.hpp"

namespace {

template <typename Scalar>
using Replay = vforce::replay::ReplayRun<Scalar, vforce::setup::kPaperNeurons, vforce::setup::kImagePathCapacity>;

}  // namespace

// noipa: neither inlined nor cloned, so every tick is one call of exactly this function; C
// linkage: its name is the same on every host (callgrind is told it).
extern "C" {
__attribute__((noipa)) vforce::app::TickStatus vforce_timed_tick_float(Replay<float>& replay, float* tau_nm) {
  const auto report = replay.tick();
  tau_nm[0] = report.output.tau_nm(0);
  tau_nm[1] = report.output.tau_nm(1);
  return report.status;
}
__attribute__((noipa)) vforce::app::TickStatus vforce_timed_tick_double(Replay<double>& replay, double* tau_nm) {
  const auto report = replay.tick();
  tau_nm[0] = report.output.tau_nm(0);
  tau_nm[1] = report.output.tau_nm(1);
  return report.status;
}
}  // extern "C"

namespace {

template <typename Scalar>
int run(vforce::app::TickStatus (*timed_tick)(Replay<Scalar>&, Scalar*), const char* name) {
  const vforce::replay::Recording& recording = vforce::replay::recorded_run();
  auto replay = std::make_unique<Replay<Scalar>>();
  const vforce::replay::ReplayStatus status = replay->init(recording);
  if (status != vforce::replay::ReplayStatus::kOk) {
    std::fprintf(stderr, "vforce-replay-steps: %s\n", vforce::replay::to_string(status));
    return 2;
  }
  vforce::replay::Fnv1a64 checksum;
  std::size_t failed = 0;
  for (std::size_t k = 0; k < recording.tick_count; ++k) {
    replay->present(k);
    Scalar tau_nm[2];
    failed += timed_tick(*replay, tau_nm) != vforce::app::TickStatus::kOk;
    checksum.add_bits(tau_nm[0]);
    checksum.add_bits(tau_nm[1]);
  }
  std::printf("%s: %zu ticks, %zu failed, torque checksum %016llx\n", name, recording.tick_count, failed,
              static_cast<unsigned long long>(checksum.value()));
  return failed == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "float") == 0) return run<float>(vforce_timed_tick_float, "float");
  if (argc == 2 && std::strcmp(argv[1], "double") == 0) return run<double>(vforce_timed_tick_double, "double");
  std::fputs("usage: vforce-replay-steps float|double\n", stderr);
  return 2;
}
