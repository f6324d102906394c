// Deterministic timing on the host (label timing): under the simulated clock every control tick
// is at exactly k·T, and the lockstep runs are bit-reproducible (the same hash of the time
// series, run after run). The instruction counts: callgrind_steps.sh (host) and the
// bare-metal replay images (preset m7).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "vforce/replay/fnv1a.hpp"
#include "vforce/replay/recording.hpp"
#include "vforce/sim/can_run.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"

namespace {

namespace fs = std::filesystem;
namespace sim = vforce::sim;
namespace setup = vforce::setup;

setup::Scenario paper_robust() {
  const setup::ScenarioLoad load =
      setup::load_scenario_file(setup::scenario_file_path("paper-robust", VFORCE_SCENARIO_DIR));
  EXPECT_TRUE(load.scenario) << load.error;
  return *load.scenario;
}

// FNV-1a (64 bit) of a file's bytes.
std::uint64_t file_hash(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string text = bytes.str();
  vforce::replay::Fnv1a64 hash;
  hash.add_bytes(text.data(), text.size());
  return hash.value();
}

fs::path temp_csv(const std::string& name) {
  return fs::temp_directory_path() / ("vforce-timing-" + std::to_string(::getpid()) + "-" + name + ".csv");
}

TEST(SimulatedClock, EveryRecordedTickOfTheInProcessLoopIsAtExactlyKT) {
  const vforce::replay::Recording& recording = vforce::replay::recorded_run();
  const auto period_ns = static_cast<std::int64_t>(recording.params.control_period_s * 1e9 + 0.5);
  ASSERT_EQ(period_ns, 1'000'000);
  for (std::size_t k = 0; k < recording.tick_count; ++k) {
    ASSERT_EQ(recording.ticks[k].t_ns, static_cast<std::int64_t>(k) * period_ns) << "tick " << k;
  }
}

TEST(SimulatedClock, EveryCanCycleOfTheLockstepRunIsAtExactlyKT) {
  setup::Scenario scenario = paper_robust();
  scenario.task.duration_s = 2.0;
  const sim::CanRunResult run = sim::run_can_lockstep(scenario, {});
  ASSERT_TRUE(run.error.empty()) << run.error;
  ASSERT_GT(run.records.size(), 2000u);
  const std::int64_t period_ns = 1'000'000;
  // The run's time starts at the first SYNC with both drives enabled; the SYNCs before it (the
  // enabling) read 0.
  std::size_t first = 0;
  while (first + 1 < run.records.size() && run.records[first + 1].t_ns == 0) ++first;
  for (std::size_t i = first; i < run.records.size(); ++i) {
    ASSERT_EQ(run.records[i].t_ns, static_cast<std::int64_t>(i - first) * period_ns) << "SYNC " << i;
  }
  EXPECT_GE(run.records.size() - first, 2001u);
}

TEST(BitReproducible, TheInProcessLoopHasTheSameTimeSeriesHashEveryRun) {
  const setup::Scenario scenario = paper_robust();
  std::uint64_t hashes[2] = {};
  for (int run = 0; run < 2; ++run) {
    sim::RunOptions options;
    options.timeseries_csv_path = temp_csv("loop-" + std::to_string(run)).string();
    const sim::RunResult result = sim::run_scenario(scenario, options);
    ASSERT_TRUE(result.error.empty()) << result.error;
    hashes[run] = file_hash(options.timeseries_csv_path);
    fs::remove(options.timeseries_csv_path);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  std::printf("paper-robust in-process time series hash %016llx\n", static_cast<unsigned long long>(hashes[0]));
}

TEST(BitReproducible, TheCanLockstepRunHasTheSameTimeSeriesHashEveryRun) {
  setup::Scenario scenario = paper_robust();
  scenario.task.duration_s = 2.0;
  std::uint64_t hashes[2] = {};
  for (int run = 0; run < 2; ++run) {
    sim::CanRunOptions options;
    options.timeseries_csv_path = temp_csv("can-" + std::to_string(run)).string();
    const sim::CanRunResult result = sim::run_can_lockstep(scenario, options);
    ASSERT_TRUE(result.error.empty()) << result.error;
    hashes[run] = file_hash(options.timeseries_csv_path);
    fs::remove(options.timeseries_csv_path);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  std::printf("paper-robust (2 s) over CANopen, lockstep, time series hash %016llx\n",
              static_cast<unsigned long long>(hashes[0]));
}

}  // namespace
