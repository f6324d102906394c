// The fixed-point controller (controller.scalar fixed) in closed loop, against the double one on
// the same plant: every shipped scenario's image and force errors within 5 % (plus 0.02 px and
// 0.01 N) of double's, with no result held at the format's bound; and the sweep's random plants
// pass and fail as they do in double. The long scenarios are skipped in the sanitizer build.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "support/bundled_scenario.hpp"
#include "support/sanitized.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/sim/range_analysis.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/sweep.hpp"

namespace vforce::sim {
namespace {

using vforce::testing::kSanitized;

setup::Scenario with_scalar(setup::Scenario scenario, setup::ControllerScalar scalar) {
  scenario.controller.scalar = scalar;
  return scenario;
}

RunSummary run(const setup::Scenario& scenario) {
  const RunResult result = run_scenario(scenario, RunOptions{});
  EXPECT_EQ(result.error, "") << scenario.name;
  return result.summary;
}

bool near_double(double fixed, double reference, double absolute) {
  return fixed == reference || std::fabs(fixed - reference) <= 0.05 * std::fabs(reference) + absolute;  // (== for ∞)
}

// peak_force_as_float: the largest force error over the last 5 s is held to float's distance from
// double instead (see PaperAsAccurateAsDouble).
void expect_as_accurate_as_double(const std::string& name, bool peak_force_as_float = false) {
  const setup::Scenario scenario = testing::bundled_scenario(name);
  const RunSummary d = run(with_scalar(scenario, setup::ControllerScalar::kDouble));
  const RunSummary f = run(with_scalar(scenario, setup::ControllerScalar::kFixed));
  EXPECT_FALSE(f.diverged);
  // The fixed-point run is one of its own, not double's again: its rounding shows in the last bits.
  EXPECT_TRUE(f.dx_rms_px != d.dx_rms_px || f.dlambda_rms_last5_n != d.dlambda_rms_last5_n ||
              f.weight_norm_final != d.weight_norm_final)
      << "fixed point and double gave identical runs";
  EXPECT_EQ(f.steps, d.steps);
  EXPECT_EQ(f.faulted_ticks, d.faulted_ticks);
  EXPECT_EQ(f.saturation_events, 0u);
  EXPECT_EQ(d.saturation_events, 0u);  // not counted in double: the check above can only see fixed point
  EXPECT_TRUE(near_double(f.dx_max_last5_px, d.dx_max_last5_px, 0.02)) << f.dx_max_last5_px << " vs " << d.dx_max_last5_px;
  EXPECT_TRUE(near_double(f.dx_rms_px, d.dx_rms_px, 0.02)) << f.dx_rms_px << " vs " << d.dx_rms_px;
  if (peak_force_as_float) {
    const RunSummary single = run(with_scalar(scenario, setup::ControllerScalar::kFloat));
    EXPECT_LE(std::fabs(f.dlambda_max_last5_n - d.dlambda_max_last5_n),
              std::fabs(single.dlambda_max_last5_n - d.dlambda_max_last5_n))
        << "fixed " << f.dlambda_max_last5_n << ", float " << single.dlambda_max_last5_n << ", double "
        << d.dlambda_max_last5_n;
  } else {
    EXPECT_TRUE(near_double(f.dlambda_max_last5_n, d.dlambda_max_last5_n, 0.01))
        << f.dlambda_max_last5_n << " vs " << d.dlambda_max_last5_n;
  }
  EXPECT_TRUE(near_double(f.dlambda_rms_last5_n, d.dlambda_rms_last5_n, 0.01))
      << f.dlambda_rms_last5_n << " vs " << d.dlambda_rms_last5_n;
  // The fixed-point weights learn: they move as far as double's.
  for (std::size_t network = 0; network < 4; ++network) {
    EXPECT_TRUE(near_double(f.weight_drift[network], d.weight_drift[network], 1e-12))
        << "network " << network << ": " << f.weight_drift[network] << " vs " << d.weight_drift[network];
  }
}

TEST(FixedPointLoop, PaperRobustAsAccurateAsDouble) { expect_as_accurate_as_double("paper-robust"); }
// The printed R makes the force chatter (period two ticks, spikes of several newtons: README), so
// the largest force error over the last 5 s is a peak of that chatter, which any rounding moves:
// measured 6.22 N in double, 8.23 N in fixed point and 9.08 N in float, while the RMS agree
// within 2.2 % (0.672, 0.668, 0.687 N; toolchain/scalar_accuracy.sh). That peak is held to float's distance from double; the
// RMS and the image errors to the 5 % bound.
// Under the sanitizers paper-robust alone (the same code; the rest in the release build).
TEST(FixedPointLoop, PaperAsAccurateAsDouble) {
  if (kSanitized) GTEST_SKIP() << "release build only";
  expect_as_accurate_as_double("paper", true);
}
TEST(FixedPointLoop, ExactAsAccurateAsDouble) {
  if (kSanitized) GTEST_SKIP() << "release build only";
  expect_as_accurate_as_double("exact");
}
TEST(FixedPointLoop, HilRealtimeAsAccurateAsDouble) {
  if (kSanitized) GTEST_SKIP() << "release build only";
  expect_as_accurate_as_double("hil-realtime");
}
TEST(FixedPointLoop, LapsAsAccurateAsDouble) {
  if (kSanitized) GTEST_SKIP() << "release build only (120 s of simulated time, twice)";
  expect_as_accurate_as_double("laps");
}
TEST(FixedPointLoop, LapsLongAsAccurateAsDouble) {
  if (kSanitized) GTEST_SKIP() << "release build only (300 s of simulated time, twice)";
  expect_as_accurate_as_double("laps-long");
}

// A value the format cannot hold is refused at set-up, naming the cause (in double it runs).
TEST(FixedPointLoop, AConfiguredValueBeyondTheFormatIsRefused) {
  setup::Scenario scenario = testing::bundled_scenario("paper-robust");
  scenario.task.duration_s = 0.1;
  scenario.controller.adaptive.bounds_x = {-1e7, 1e7};  // |x| < 8.4e6 in Q23.40
  EXPECT_EQ(run_scenario(with_scalar(scenario, setup::ControllerScalar::kDouble), RunOptions{}).error, "");
  const RunResult fixed = run_scenario(with_scalar(scenario, setup::ControllerScalar::kFixed), RunOptions{});
  EXPECT_NE(fixed.error.find("beyond the fixed-point range"), std::string::npos) << fixed.error;
  EXPECT_NE(fixed.error.find("bounds_x"), std::string::npos) << fixed.error;  // the key it names
  EXPECT_EQ(fixed.summary.steps, 0u);
}

// The sweep's plants (seed 17: not the range analysis's seed 3): the same draws pass in fixed
// point as in double, each within the accuracy bounds above.
TEST(FixedPointLoop, TheSweepPassesTheSameDrawsAsDouble) {
  if (kSanitized) GTEST_SKIP() << "release build only (20 draws, twice)";
  SweepOptions options;
  options.draws = 20;
  options.seed = 17;
  const setup::Scenario base = testing::bundled_scenario("paper-robust");
  const SweepResult d = run_sweep(with_scalar(base, setup::ControllerScalar::kDouble), options);
  const SweepResult f = run_sweep(with_scalar(base, setup::ControllerScalar::kFixed), options);
  ASSERT_EQ(d.error, "");
  ASSERT_EQ(f.error, "");
  ASSERT_EQ(f.draws.size(), d.draws.size());
  EXPECT_EQ(f.successes, d.successes);
  std::size_t own_runs = 0;  // draws whose fixed-point run is not double's again
  for (std::size_t k = 0; k < d.draws.size(); ++k) {
    own_runs += f.draws[k].summary.dx_rms_px != d.draws[k].summary.dx_rms_px;
    EXPECT_EQ(f.draws[k].success, d.draws[k].success) << "draw " << k;
    EXPECT_EQ(f.draws[k].summary.saturation_events, 0u) << "draw " << k;
    if (!d.draws[k].error.empty()) continue;
    EXPECT_TRUE(near_double(f.draws[k].summary.dx_max_last5_px, d.draws[k].summary.dx_max_last5_px, 0.02)) << "draw " << k;
    EXPECT_TRUE(near_double(f.draws[k].summary.dlambda_max_last5_n, d.draws[k].summary.dlambda_max_last5_n, 0.01))
        << "draw " << k;
  }
  EXPECT_GT(own_runs, 0u);
}

// The range check can fail: a value within 4 bits of the format's largest, and a network whose
// largest increment is a few LSB, are each named; values as the paper's are not.
TEST(FixedPointRanges, AValueNearTheFormatsBoundAndATinyIncrementAreNamed) {
  RangeProbe probe;
  probe(control::StepSignal::kJx, Eigen::Vector2d(-781.0, 435.0));
  probe(control::StepSignal::kIncrementX, 1.2e-9);
  EXPECT_TRUE(range_violations(probe).empty());
  probe(control::StepSignal::kJx, Eigen::Vector2d(6.0e5, 1.0e6));  // 8.4e6 / 1e6 < 2^4
  probe(control::StepSignal::kIncrementF, 1.0e-11);                // 11 LSB < 2^8
  const std::vector<std::string> violations = range_violations(probe);
  ASSERT_EQ(violations.size(), 2u);
  EXPECT_EQ(violations[0].rfind("jx:", 0), 0u) << violations[0];
  EXPECT_EQ(violations[1].rfind("increment_f:", 0), 0u) << violations[1];
}

}  // namespace
}  // namespace vforce::sim
