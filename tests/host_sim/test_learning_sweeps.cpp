// The shipped law on random true plants (±20 % in l1, l2, m1, m2, a, b, f, θc; vforce-sim sweep's
// draws): every draw within the sweep's bounds (2 px, 0.5 N over the last 5 s, in contact, no
// fault), and none near the supervision's tracking limits. The seeds were chosen before these runs were first made, not tuned to. Several minutes
// of simulated time each: skipped in the sanitizer build, whose other tests run the same code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>

#include "support/bundled_scenario.hpp"
#include "support/sanitized.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sweep.hpp"

namespace vforce::sim {
namespace {

using vforce::testing::kSanitized;

// The scenario's sweep of `draws` plants at `seed`, with the sweep's own success bounds.
SweepResult sweep(const std::string& name, std::uint32_t draws, std::uint64_t seed, SweepOptions& options) {
  options.draws = draws;
  options.seed = seed;
  return run_sweep(testing::bundled_scenario(name), options);
}

// The supervision's default tracking limits never trip on a draw that runs: no count of periods beyond them
// comes within a factor of 4 of error_limit_periods.
void expect_within_tracking_limits(const std::string& name, const SweepResult& result) {
  const std::uint32_t limit = testing::bundled_scenario(name).supervision.error_limit_periods;
  for (const SweepDraw& d : result.draws) {
    if (!d.error.empty()) continue;
    EXPECT_LT(4 * std::max(d.summary.image_error_count_peak, d.summary.force_error_count_peak), limit)
        << "draw " << d.draw << ": image " << d.summary.image_error_count_peak << ", force "
        << d.summary.force_error_count_peak;
  }
}

void expect_every_draw_succeeds(const std::string& name, std::uint32_t draws, std::uint64_t seed) {
  if (kSanitized) GTEST_SKIP() << "release build only (minutes of simulated time)";
  SweepOptions options;
  const SweepResult result = sweep(name, draws, seed, options);
  ASSERT_EQ(result.error, "");
  EXPECT_EQ(result.successes, draws) << sweep_summary_text(result, options);
  expect_within_tracking_limits(name, result);
}

TEST(LearningSweep, PaperRobustSeed3EveryDrawOf100) {
  expect_every_draw_succeeds("paper-robust", 100, 3);
}
TEST(LearningSweep, PaperRobustSeed17EveryDrawOf100) {
  expect_every_draw_succeeds("paper-robust", 100, 17);
}
TEST(LearningSweep, PaperRobustSeed101EveryDrawOf100) {
  expect_every_draw_succeeds("paper-robust", 100, 101);
}
// The laps' far end, 80 px to the right of the start, lies beyond what some drawn cameras see of
// the surface (a longer focal length sees the path leave the top of the image first): those draws
// cannot be run and are refused at set-up, saying where the path ends. Every draw that runs
// succeeds.
TEST(LearningSweep, LapsSeed5EveryDrawThatFitsTheImageOf20) {
  if (kSanitized) GTEST_SKIP() << "release build only (minutes of simulated time)";
  SweepOptions options;
  const SweepResult result = sweep("laps", 20, 5, options);
  ASSERT_EQ(result.error, "");
  std::uint32_t ran = 0;
  for (const SweepDraw& draw : result.draws) {
    if (draw.error.empty()) {
      ++ran;
      EXPECT_TRUE(draw.success) << "draw " << draw.draw << "\n"
                                << sweep_summary_text(result, options);
    } else {
      EXPECT_NE(draw.error.find("leaves the image path"), std::string::npos) << draw.error;
    }
  }
  EXPECT_GE(ran, 15u) << sweep_summary_text(result, options);
  expect_within_tracking_limits("laps", result);
}

}  // namespace
}  // namespace vforce::sim
