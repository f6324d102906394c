// The paper's scenarios end to end in the host simulator: the customer's acceptance bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "support/bundled_scenario.hpp"
#include "vforce/sim/closed_loop.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {
namespace {

setup::Scenario bundled(const std::string& name) { return testing::bundled_scenario(name); }

RunSummary run(const setup::Scenario& scenario) {
  const RunResult result = run_scenario(scenario, RunOptions{});
  EXPECT_EQ(result.error, "");
  return result.summary;
}

TEST(ClosedLoop, PaperRobustTracksWithinBounds) {
  const setup::Scenario scenario = bundled("paper-robust");
  ASSERT_EQ(scenario.task.control_period_s, 1e-3);
  const RunSummary s = run(scenario);
  EXPECT_FALSE(s.diverged);
  EXPECT_EQ(s.steps, 10000u);
  EXPECT_EQ(s.faulted_ticks, 0u);
  EXPECT_LE(s.dx_max_last5_px, 1.0);
  EXPECT_LE(s.dlambda_max_last5_n, 0.5);
  EXPECT_GT(s.lambda_min_after_0_5s_n, 0.0);
  // Weights bounded: no projection needed, and they move by percent, not multiples.
  EXPECT_EQ(s.projection_hits, 0u);
  for (const std::size_t network : {0u, 1u, 3u}) {
    EXPECT_LT(s.weight_drift[network], 0.1) << network;
    EXPECT_GT(s.weight_drift[network], 0.0) << network;  // and they do adapt
  }
}

// The weights move by learning, not by leakage: with every adaptation rate zero (the leakage
// gains kept) they stay exactly at their offline fit, which the leakage pulls towards.
TEST(ClosedLoop, PaperRobustWeightsMoveOnlyByLearning) {
  setup::Scenario scenario = bundled("paper-robust");
  auto& g = scenario.controller.adaptive;
  ASSERT_GT(g.k1 + g.k2 + g.k3 + g.k4, 0.0);
  g.l_d = g.l_m = g.l_x = g.l_f = 0.0;
  const RunSummary s = run(scenario);
  for (const double drift : s.weight_drift) EXPECT_EQ(drift, 0.0);
}

// The printed R at K_v = 200: it must not diverge; it does chatter (README: ±several N at the
// control period), which this pins so the README's statement stays true.
TEST(ClosedLoop, PaperDoesNotDivergeButItsForceChatters) {
  const RunSummary s = run(bundled("paper"));
  EXPECT_FALSE(s.diverged);
  EXPECT_EQ(s.steps, 10000u);
  EXPECT_EQ(s.faulted_ticks, 0u);
  EXPECT_LE(s.dx_max_last5_px, 1.0);
  EXPECT_GT(s.lambda_min_after_0_5s_n, 0.0);
  EXPECT_GT(s.dlambda_max_last5_n, 1.0);
}

// Perfect calibration removes most of the image error the nominal fit leaves.
TEST(ClosedLoop, ExactWeightsTrackBetterThanNominalOnes) {
  const RunSummary exact = run(bundled("exact"));
  const RunSummary nominal = run(bundled("paper-robust"));
  EXPECT_FALSE(exact.diverged);
  EXPECT_LE(exact.dx_max_last5_px, 0.2 * nominal.dx_max_last5_px);
  EXPECT_LE(exact.dlambda_max_last5_n, 0.5);
}

TEST(ClosedLoop, FloatAndDoubleControllersAgreeWithinTenPercent) {
  setup::Scenario scenario = bundled("paper-robust");
  scenario.controller.scalar = setup::ControllerScalar::kDouble;
  const RunSummary d = run(scenario);
  scenario.controller.scalar = setup::ControllerScalar::kFloat;
  const RunSummary f = run(scenario);
  EXPECT_FALSE(f.diverged);
  const auto within_10_percent = [](double a, double b) { return std::abs(a - b) <= 0.1 * std::abs(b); };
  EXPECT_TRUE(within_10_percent(f.dx_max_last5_px, d.dx_max_last5_px)) << f.dx_max_last5_px << " vs " << d.dx_max_last5_px;
  EXPECT_TRUE(within_10_percent(f.dx_rms_px, d.dx_rms_px)) << f.dx_rms_px << " vs " << d.dx_rms_px;
  EXPECT_TRUE(within_10_percent(f.dlambda_max_last5_n, d.dlambda_max_last5_n))
      << f.dlambda_max_last5_n << " vs " << d.dlambda_max_last5_n;
  EXPECT_TRUE(within_10_percent(f.dlambda_rms_last5_n, d.dlambda_rms_last5_n))
      << f.dlambda_rms_last5_n << " vs " << d.dlambda_rms_last5_n;
}

// A task whose x_d would leave the image path is refused before it runs, saying when and where
// (paper-robust's path leaves the image at u ≈ 623 px: x_d = 520 + 5t reaches it at about 20.6 s).
TEST(ClosedLoop, AScenarioWhoseXdLeavesThePathIsRefusedSayingWhenAndWhere) {
  setup::Scenario scenario = bundled("paper-robust");
  scenario.task.duration_s = 30.0;
  const RunResult result = run_scenario(scenario, RunOptions{});
  EXPECT_NE(result.error.find("leaves the image path at t = 20."), std::string::npos)
      << result.error;
  EXPECT_NE(result.error.find("u_d = 62"), std::string::npos) << result.error;
  EXPECT_EQ(result.summary.steps, 0u);
}

// The firmware's task itself never holds x_d at the path's end: the first tick beyond it is a
// named stop with zero torque.
TEST(ClosedLoop, TheTaskStopsNamedAtThePathsEnd) {
  const setup::Scenario scenario = bundled("paper-robust");
  RunResult setup;
  std::vector<Eigen::Vector2d> path_px;
  const std::unique_ptr<SimRig> rig = prepare_rig(scenario, RunOptions{}, setup, path_px);
  ASSERT_TRUE(rig) << setup.error;
  auto task = std::make_unique<AdaptiveSimTask<double>>();
  ASSERT_EQ(task->init(scenario, path_px), "");
  EXPECT_EQ(task->tick(*rig, 0).status, app::TickStatus::kOk);
  const TickRecord beyond = task->tick(*rig, 25'000'000'000);  // u_d = 645 px
  EXPECT_EQ(beyond.status, app::TickStatus::kPathEnded);
  EXPECT_TRUE(beyond.tau_nm.isZero(0.0));
  EXPECT_STREQ(app::to_string(app::TickStatus::kPathEnded),
               "desired feature beyond the image path");
}

}  // namespace
}  // namespace vforce::sim
