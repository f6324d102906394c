// The law comparison: what each law changes in the scenario, that the frozen run's weights stay
// put while the improved law's move, that threads do not change the results, and the table's and
// the JSON's layout.
#include "vforce/sim/law_comparison.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using vforce::sim::Law;
using vforce::sim::LawRun;
using vforce::setup::Scenario;
namespace control = vforce::control;

// paper-robust cut to duration_s: long enough for the weights to move, short enough for ASan.
Scenario paper_robust(double duration_s) {
  const vforce::setup::ScenarioLoad load =
      vforce::setup::load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/paper-robust.yaml");
  if (!load.scenario) {
    ADD_FAILURE() << load.error;
    return {};
  }
  Scenario s = *load.scenario;
  s.task.duration_s = duration_s;
  return s;
}

TEST(LawComparison, EachLawSetsItsLeakageAndDirectionAndNothingElse) {
  const Scenario base = paper_robust(2.0);
  const Scenario printed = vforce::sim::with_law(base, Law::kPrinted);
  EXPECT_EQ(printed.controller.adaptive.leakage_target, control::LeakageTarget::kZero);
  EXPECT_EQ(printed.controller.adaptive.update_direction, control::UpdateDirection::kFull);
  EXPECT_EQ(printed.controller.adaptive.l_m, base.controller.adaptive.l_m);
  EXPECT_EQ(printed.name, base.name);
  const Scenario improved = vforce::sim::with_law(base, Law::kImproved);
  EXPECT_EQ(improved.controller.adaptive.leakage_target, control::LeakageTarget::kInitial);
  EXPECT_EQ(improved.controller.adaptive.update_direction, control::UpdateDirection::kMotion);
  EXPECT_EQ(improved.controller.adaptive.k1, base.controller.adaptive.k1);
  const Scenario frozen = vforce::sim::with_law(base, Law::kFrozen);
  EXPECT_EQ(frozen.controller.adaptive.l_m, 0.0);
  EXPECT_EQ(frozen.controller.adaptive.k1, 0.0);
  EXPECT_EQ(frozen.name, base.name + "-frozen");
  EXPECT_EQ(frozen.task.duration_s, base.task.duration_s);
}

TEST(LawComparison, FrozenWeightsStayImprovedOnesMoveAndThePrintedLawDiffers) {
  const std::vector<LawRun> runs = vforce::sim::compare_laws({paper_robust(2.0)});
  ASSERT_EQ(runs.size(), 3u);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ASSERT_TRUE(runs[i].error.empty()) << runs[i].error;
    EXPECT_EQ(runs[i].law, vforce::sim::kLaws[i]);
    EXPECT_EQ(runs[i].scenario, "paper-robust");
    EXPECT_FALSE(runs[i].summary.diverged);
  }
  const vforce::sim::RunSummary& printed = runs[0].summary;
  const vforce::sim::RunSummary& improved = runs[1].summary;
  const vforce::sim::RunSummary& frozen = runs[2].summary;
  for (const double drift : frozen.weight_drift) EXPECT_EQ(drift, 0.0);
  EXPECT_GT(improved.weight_drift[0], 0.0);
  EXPECT_NE(printed.weight_drift[0], improved.weight_drift[0]);
  EXPECT_NE(printed.dx_rms_px, improved.dx_rms_px);
}

TEST(LawComparison, ResultsDoNotDependOnTheNumberOfThreads) {
  Scenario other = paper_robust(0.5);
  other.name = "other";
  other.task.lambda_d_offset_n = 15.0;
  const std::vector<Scenario> scenarios = {paper_robust(0.5), other};
  const std::vector<LawRun> one = vforce::sim::compare_laws(scenarios, 1);
  const std::vector<LawRun> many = vforce::sim::compare_laws(scenarios, 4);
  ASSERT_EQ(one.size(), 6u);
  EXPECT_EQ(vforce::sim::comparison_json(one), vforce::sim::comparison_json(many));
  EXPECT_EQ(vforce::sim::comparison_markdown(one), vforce::sim::comparison_markdown(many));
}

TEST(LawComparison, AScenarioWithoutTheAdaptiveControllerIsAnError) {
  Scenario s = paper_robust(0.1);
  s.controller.kind = vforce::setup::ControllerKind::kHoldPd;
  const std::vector<LawRun> runs = vforce::sim::compare_laws({s});
  ASSERT_EQ(runs.size(), 3u);
  for (const LawRun& run : runs) EXPECT_NE(run.error.find("controller.kind"), std::string::npos);
}

TEST(LawComparison, NumbersHaveThreeSignificantDigitsWithoutExponent) {
  using vforce::sim::three_significant;
  EXPECT_EQ(three_significant(0.12249), "0.122");
  EXPECT_EQ(three_significant(0.04451), "0.0445");
  EXPECT_EQ(three_significant(0.0500), "0.0500");
  EXPECT_EQ(three_significant(0.09996), "0.100");  // rounds up into the next decade
  EXPECT_EQ(three_significant(4.777), "4.78");
  EXPECT_EQ(three_significant(156.6), "157");
  EXPECT_EQ(three_significant(1234.0), "1234");
  EXPECT_EQ(three_significant(-0.25), "-0.250");
  EXPECT_EQ(three_significant(0.0), "0");
  EXPECT_EQ(three_significant(std::numeric_limits<double>::quiet_NaN()), "–");
}

LawRun made_up(const std::string& scenario, Law law, std::vector<double> laps_px) {
  LawRun run;
  run.scenario = scenario;
  run.law = law;
  run.summary.scenario = scenario;
  run.summary.dx_max_last5_px = 0.25;
  run.summary.dlambda_max_last5_n = 0.0445;
  run.summary.lap_dx_max_px = laps_px;
  run.summary.lap_dlambda_max_n = std::vector<double>(laps_px.size(), 0.5);
  return run;
}

TEST(LawComparison, TableHasARowPerRunAndDashesWithoutLaps) {
  const std::vector<LawRun> runs = {made_up("ramp", Law::kPrinted, {}),
                                    made_up("laps", Law::kImproved, {0.3, 0.2, 0.1})};
  const std::string table = vforce::sim::comparison_markdown(runs);
  EXPECT_EQ(table.rfind("| scenario | law      | dx_max_last5 [px] | dλ_max_last5 [N] |", 0), 0u)
      << table;
  EXPECT_NE(
      table.find(
          "| ramp     | printed  |             0.250 |           0.0445 |                 – |"),
      std::string::npos)
      << table;
  EXPECT_NE(table.find(
                "| laps     | improved |             0.250 |           0.0445 |             0.300 |"
                "                0.100 |            0.500 |               0.500 |"),
            std::string::npos)
      << table;
}

TEST(LawComparison, JsonNestsTheLawsInTheirScenario) {
  std::vector<LawRun> runs = {made_up("a", Law::kPrinted, {}), made_up("a", Law::kFrozen, {}),
                              made_up("b", Law::kImproved, {1.0})};
  runs[1].error = "the \"reason\"";
  const std::string json = vforce::sim::comparison_json(runs);
  EXPECT_EQ(json.rfind("{\n  \"a\": {\n    \"printed\": {\n      \"scenario\": \"a\",", 0), 0u)
      << json;
  EXPECT_NE(json.find("},\n    \"frozen\": {\n      \"error\": \"the \\\"reason\\\"\"\n    }\n  "
                      "},\n  \"b\": {"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"lap_dx_max_px\": [1]"), std::string::npos) << json;
  const std::string end = "]\n    }\n  }\n}\n";  // b's last list, b's law, b, the whole
  EXPECT_EQ(json.substr(json.size() - end.size()), end) << json;
}

}  // namespace
