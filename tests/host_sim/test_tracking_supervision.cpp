// The supervision's tracking limits (scenario key supervision; the supervisor stops when an error
// stays beyond its limit for error_limit_periods): the defaults never come near tripping on the
// shipped scenarios, but a law that diverges trips them. (The sweeps' draws are held to the same
// in test_learning_sweeps.cpp.)
#include <gtest/gtest.h>

#include <string>

#include "support/bundled_scenario.hpp"
#include "support/sanitized.hpp"
#include "vforce/sim/law_comparison.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {
namespace {

using vforce::testing::kSanitized;

// The peak count of periods beyond either limit (tracking_monitor.hpp).
std::uint64_t peak_count(const RunSummary& s) {
  return std::max(s.image_error_count_peak, s.force_error_count_peak);
}

class ShippedScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedScenario, StaysFarInsideTheTrackingLimits) {
  const std::string name = GetParam();
  if (kSanitized && (name == "laps" || name == "laps-long")) GTEST_SKIP() << "release build only (minutes of simulated time)";
  const setup::Scenario scenario = testing::bundled_scenario(name);
  const RunResult r = run_scenario(scenario, {});
  ASSERT_EQ(r.error, "");
  // The press builds up from λ = 0 in some tens of periods: the count the limits must allow.
  EXPECT_LT(peak_count(r.summary) * 4, scenario.supervision.error_limit_periods)
      << "image " << r.summary.image_error_count_peak << ", force " << r.summary.force_error_count_peak;
  std::printf("  %-14s peak count beyond the limits: image %llu, force %llu periods (limit %u)\n", name.c_str(),
              static_cast<unsigned long long>(r.summary.image_error_count_peak),
              static_cast<unsigned long long>(r.summary.force_error_count_peak),
              scenario.supervision.error_limit_periods);
}

INSTANTIATE_TEST_SUITE_P(All, ShippedScenario,
                         ::testing::Values("paper", "paper-robust", "exact", "laps", "laps-long", "hil-realtime"),
                         [](const ::testing::TestParamInfo<const char*>& param) {
                           std::string n = param.param;
                           for (char& c : n) {
                             if (c == '-') c = '_';
                           }
                           return n;
                         });

// The printed law drifts on the long laps (its force error grows to over 100 N): the limits catch it.
TEST(TrackingLimits, CatchThePrintedLawDivergingOnTheLongLaps) {
  if (kSanitized) GTEST_SKIP() << "release build only (minutes of simulated time)";
  const setup::Scenario scenario = with_law(testing::bundled_scenario("laps-long"), Law::kPrinted);
  const RunResult r = run_scenario(scenario, {});
  ASSERT_EQ(r.error, "");
  EXPECT_GT(r.summary.dlambda_max_last5_n, scenario.supervision.force_error_limit_n) << "the law no longer diverges";
  EXPECT_GE(peak_count(r.summary), scenario.supervision.error_limit_periods);
}

}  // namespace
}  // namespace vforce::sim
