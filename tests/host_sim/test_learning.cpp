// Online learning that helps: the shipped adaptive law against the same controller with its
// weights frozen (every adaptation rate and leakage gain zero), on the repeating task lap after
// lap, on the paper's path, and from exact initial weights. The laws' switches (leakage target,
// update direction) are scenario keys; the printed law is run too, to show what they change.
#include <gtest/gtest.h>

#include <cstddef>
#include <string>
#include <vector>

#include "support/bundled_scenario.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {
namespace {

setup::Scenario bundled(const std::string& name) { return testing::bundled_scenario(name); }

RunSummary run(const setup::Scenario& scenario) {
  const RunResult result = run_scenario(scenario, RunOptions{});
  EXPECT_EQ(result.error, "");
  EXPECT_FALSE(result.summary.diverged);
  EXPECT_EQ(result.summary.faulted_ticks, 0u);
  return result.summary;
}

setup::Scenario with_printed_law(setup::Scenario scenario) {
  scenario.controller.adaptive.leakage_target = control::LeakageTarget::kZero;
  scenario.controller.adaptive.update_direction = control::UpdateDirection::kFull;
  return scenario;
}

std::string laps_text(const std::vector<double>& laps) {
  std::string text;
  for (const double v : laps) text += std::to_string(v) + " ";
  return text;
}

// What every repeating task must show: the last lap well below frozen weights' and not above the
// first, no lap more than 10 % above lap 1 in either error, the force no worse than frozen's.
void expect_learning_helps_lap_after_lap(const RunSummary& adaptive, const RunSummary& frozen,
                                         std::size_t laps) {
  ASSERT_EQ(adaptive.lap_dx_max_px.size(), laps);
  ASSERT_EQ(frozen.lap_dx_max_px.size(), laps);
  const std::vector<double>& dx = adaptive.lap_dx_max_px;
  const std::vector<double>& dlambda = adaptive.lap_dlambda_max_n;
  SCOPED_TRACE("adaptive dx per lap: " + laps_text(dx) +
               "\nfrozen dx per lap: " + laps_text(frozen.lap_dx_max_px) +
               "\nadaptive dlambda per lap: " + laps_text(dlambda) +
               "\nfrozen dlambda per lap: " + laps_text(frozen.lap_dlambda_max_n));
  EXPECT_LE(dx.back(), 0.6 * frozen.lap_dx_max_px.back());
  EXPECT_LE(dx.back(), dx.front());
  for (std::size_t lap = 1; lap < laps; ++lap) {
    EXPECT_LE(dx[lap], 1.1 * dx.front()) << "lap " << lap + 1;
    EXPECT_LE(dlambda[lap], 1.1 * dlambda.front()) << "lap " << lap + 1;
  }
  EXPECT_LE(dlambda.back(), 1.1 * frozen.lap_dlambda_max_n.back() + 0.01);
}

TEST(Learning, LapsBeatFrozenWeightsLapAfterLap) {
  const setup::Scenario laps = bundled("laps");
  expect_learning_helps_lap_after_lap(run(laps), run(setup::with_frozen_weights(laps)), 10);
}

TEST(Learning, LapsLongKeepsItsGainWithoutDrift) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "release build only (600 s of simulated time; the shorter laps run under the sanitizers)";
#endif
  const setup::Scenario laps = bundled("laps-long");
  const RunSummary adaptive = run(laps);
  expect_learning_helps_lap_after_lap(adaptive, run(setup::with_frozen_weights(laps)), 25);
  // The last five laps' maxima do not increase.
  for (std::size_t lap = 21; lap < 25; ++lap) {
    EXPECT_LE(adaptive.lap_dx_max_px[lap], adaptive.lap_dx_max_px[lap - 1]) << "lap " << lap + 1;
    EXPECT_LE(adaptive.lap_dlambda_max_n[lap], adaptive.lap_dlambda_max_n[lap - 1])
        << "lap " << lap + 1;
  }
}

// The printed law (leakage to zero, updates on the whole of s) on the same laps: its errors grow
// lap after lap, which is what the two switches remove.
TEST(Learning, ThePrintedLawDegradesLapAfterLap) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "release build only (the laps run under the sanitizers in LapsBeatFrozenWeightsLapAfterLap)";
#endif
  const RunSummary printed = run(with_printed_law(bundled("laps")));
  ASSERT_EQ(printed.lap_dx_max_px.size(), 10u);
  EXPECT_GT(printed.lap_dx_max_px.back(), 1.5 * printed.lap_dx_max_px.front());
  EXPECT_GT(printed.lap_dlambda_max_n.back(), 1.5 * printed.lap_dlambda_max_n.front());
}

TEST(Learning, PaperRobustBeatsFrozenWeights) {
  const setup::Scenario scenario = bundled("paper-robust");
  const RunSummary adaptive = run(scenario);
  const RunSummary frozen = run(setup::with_frozen_weights(scenario));
  EXPECT_LE(adaptive.dx_max_last5_px, frozen.dx_max_last5_px);
  EXPECT_LE(adaptive.dlambda_max_last5_n, frozen.dlambda_max_last5_n);
}

// From exact initial weights there is nothing to learn: learning must not make it worse.
TEST(Learning, ExactInitialWeightsAreNotDegradedOnLaps) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "release build only (the laps run under the sanitizers in LapsBeatFrozenWeightsLapAfterLap)";
#endif
  setup::Scenario laps = bundled("laps");
  laps.controller.initial_weights = setup::InitialWeights::kTrue;
  const RunSummary adaptive = run(laps);
  const RunSummary frozen = run(setup::with_frozen_weights(laps));
  ASSERT_EQ(adaptive.lap_dx_max_px.size(), 10u);
  EXPECT_LE(adaptive.lap_dx_max_px.back(), frozen.lap_dx_max_px.back() + 0.05);
  EXPECT_LE(adaptive.lap_dlambda_max_n.back(), frozen.lap_dlambda_max_n.back() + 0.02);
}

// The tool's error along the path on paper-robust: it lags x_d (the mean of (x − x_d)·t̂ over the
// last 5 s is negative), by a small fraction of the 0.1–0.2 px maximum error.
TEST(Learning, PaperRobustToolLagsXdSlightly) {
  const RunSummary s = run(bundled("paper-robust"));
  EXPECT_LT(s.dx_lead_mean_last5_px, -0.03);
  EXPECT_GT(s.dx_lead_mean_last5_px, -0.15);
}

// Under the printed law (the paper scenario) the tool runs ahead of x_d: most of its image error
// is a lead along the path.
TEST(Learning, ThePaperScenarioToolLeadsXd) {
  const RunSummary s = run(bundled("paper"));
  EXPECT_GT(s.dx_lead_mean_last5_px, 0.5 * s.dx_max_last5_px);
}

}  // namespace
}  // namespace vforce::sim
