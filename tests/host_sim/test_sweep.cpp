// The parameter sweep: reproducible draws within ±spread of the nominal model, the CSV, the
// success criterion, and the customer's acceptance test over the bundled paper-robust scenario.
#include "vforce/sim/sweep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using vforce::sim::RunSummary;
using vforce::setup::Scenario;
using vforce::sim::SweepDraw;
using vforce::sim::SweepOptions;
using vforce::sim::SweepResult;

Scenario paper_robust() {
  const vforce::setup::ScenarioLoad load =
      vforce::setup::load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/paper-robust.yaml");
  if (!load.scenario) {
    ADD_FAILURE() << load.error;
    return {};
  }
  return *load.scenario;
}

// paper-robust cut to 0.3 s: the same draws and the same loop, for the tests that need runs but
// not their outcome (a 10 s run takes ~0.3 s in release, ~30 s under ASan + UBSan).
Scenario short_paper_robust() {
  Scenario s = paper_robust();
  s.task.duration_s = 0.3;
  return s;
}

std::array<double, 8> values_of(const SweepDraw& d) {
  return {d.l1_m, d.l2_m, d.m1_kg, d.m2_kg, d.a_1_m, d.b_rad, d.focal_m, d.theta_c_rad};
}

std::array<double, 8> nominal_of(const Scenario& s) {
  const vforce::model::RigParams& n = s.nominal;
  return {n.arm.link1_length_m, n.arm.link2_length_m, n.arm.link1_mass_kg, n.arm.link2_mass_kg,
          n.surface.a_1_m,      n.surface.b_rad,      n.camera.focal_length_m, n.camera.rotation_rad};
}

// The summary fields that a run decides (wall-clock free), compared exactly.
void expect_same_summary(const RunSummary& a, const RunSummary& b) {
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.diverged, b.diverged);
  EXPECT_EQ(a.dx_max_last5_px, b.dx_max_last5_px);
  EXPECT_EQ(a.dx_rms_px, b.dx_rms_px);
  EXPECT_EQ(a.dlambda_max_last5_n, b.dlambda_max_last5_n);
  EXPECT_EQ(a.dlambda_rms_last5_n, b.dlambda_rms_last5_n);
  EXPECT_EQ(a.lambda_min_after_0_5s_n, b.lambda_min_after_0_5s_n);
  EXPECT_EQ(a.weight_drift, b.weight_drift);
  EXPECT_EQ(a.faulted_ticks, b.faulted_ticks);
  EXPECT_EQ(a.lambda_min_n, b.lambda_min_n);
  EXPECT_EQ(a.lambda_max_n, b.lambda_max_n);
  EXPECT_EQ(a.tool_drift_max_m, b.tool_drift_max_m);
}

std::vector<std::string> lines_of(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::vector<std::string> lines;
  for (std::string line; std::getline(file, line);) lines.push_back(line);
  return lines;
}

fs::path temp_csv(const std::string& name) { return fs::temp_directory_path() / ("vforce_sweep_" + name + ".csv"); }

TEST(Sweep, SameSeedGivesIdenticalDrawsAndSummariesAndAnotherSeedDiffers) {
  const Scenario base = short_paper_robust();
  SweepOptions options;
  options.draws = 3;
  options.seed = 7;
  const SweepResult a = vforce::sim::run_sweep(base, options);
  const SweepResult b = vforce::sim::run_sweep(base, options);
  ASSERT_EQ(a.error, "");
  ASSERT_EQ(b.error, "");
  ASSERT_EQ(a.draws.size(), 3u);
  ASSERT_EQ(b.draws.size(), 3u);
  EXPECT_EQ(a.successes, b.successes);
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(a.draws[k].draw, k);
    EXPECT_EQ(a.draws[k].error, "");
    EXPECT_EQ(values_of(a.draws[k]), values_of(b.draws[k]));
    expect_same_summary(a.draws[k].summary, b.draws[k].summary);
    EXPECT_EQ(a.draws[k].success, b.draws[k].success);
    EXPECT_GT(a.draws[k].summary.steps, 0u);
  }

  // Another seed: other values (drawn only; the runs are what is slow).
  for (std::uint32_t k = 0; k < 3; ++k) {
    const std::array<double, 8> va = values_of(a.draws[k]);
    const std::array<double, 8> vc = values_of(vforce::sim::sweep_draw(base, 8, options.spread, k));
    for (std::size_t i = 0; i < 8; ++i) EXPECT_NE(va[i], vc[i]) << "draw " << k << " value " << i;
  }
}

TEST(Sweep, DrawsLieWithinSpreadOfNominalAndCoverIt) {
  const Scenario base = paper_robust();
  const std::array<double, 8> nominal = nominal_of(base);
  constexpr std::uint32_t kDraws = 1000;
  for (const double spread : {0.2, 0.05}) {
    SCOPED_TRACE(spread);
    std::array<double, 8> lowest{}, highest{};
    lowest.fill(1.0);
    highest.fill(-1.0);
    std::array<double, 8> first{};
    bool all_equal = true;
    for (std::uint32_t k = 0; k < kDraws; ++k) {
      const SweepDraw d = vforce::sim::sweep_draw(base, 2026, spread, k);
      const std::array<double, 8> v = values_of(d);
      if (k == 0) first = v;
      if (v != first) all_equal = false;
      for (std::size_t i = 0; i < 8; ++i) {
        const double u = (v[i] / nominal[i] - 1.0) / spread;  // should be uniform in [−1, 1]
        EXPECT_GE(u, -1.0 - 1e-12) << "draw " << k << " value " << i;
        EXPECT_LE(u, 1.0 + 1e-12) << "draw " << k << " value " << i;
        lowest[i] = std::min(lowest[i], u);
        highest[i] = std::max(highest[i], u);
      }
    }
    EXPECT_FALSE(all_equal);
    for (std::size_t i = 0; i < 8; ++i) {
      // 1000 uniform draws reach within 2 % of each end (a miss has odds 0.99^1000 ≈ 4e-5; the
      // generator is fixed, so this is a deterministic check that the whole range is used).
      EXPECT_LT(lowest[i], -0.98) << "value " << i;
      EXPECT_GT(highest[i], 0.98) << "value " << i;
    }
  }
  // The eight values of one draw are not one shared u.
  const SweepDraw d = vforce::sim::sweep_draw(base, 2026, 0.2, 0);
  const std::array<double, 8> v = values_of(d);
  EXPECT_NE(v[0] / nominal[0], v[1] / nominal[1]);
}

TEST(Sweep, DrawsAreOfTheNominalModelAndTheRestOfTheTrueRigStays) {
  Scenario base = paper_robust();
  base.truth.arm.gravity_m_s2 = 9.5;  // a true value the sweep must keep
  base.truth.camera.depth_m = 1.3;
  const SweepDraw d = vforce::sim::sweep_draw(base, 11, 0.2, 4);
  const Scenario s = vforce::sim::sweep_scenario(base, d);
  EXPECT_EQ(s.truth.arm.link1_length_m, d.l1_m);
  EXPECT_EQ(s.truth.arm.link2_length_m, d.l2_m);
  EXPECT_EQ(s.truth.arm.link1_mass_kg, d.m1_kg);
  EXPECT_EQ(s.truth.arm.link2_mass_kg, d.m2_kg);
  EXPECT_EQ(s.truth.surface.a_1_m, d.a_1_m);
  EXPECT_EQ(s.truth.surface.b_rad, d.b_rad);
  EXPECT_EQ(s.truth.camera.focal_length_m, d.focal_m);
  EXPECT_EQ(s.truth.camera.rotation_rad, d.theta_c_rad);
  EXPECT_EQ(s.truth.arm.gravity_m_s2, 9.5);
  EXPECT_EQ(s.truth.camera.depth_m, 1.3);
  EXPECT_EQ(s.truth.camera.pixel_density_px_m, base.truth.camera.pixel_density_px_m);
  // The controller is still told the nominal model.
  EXPECT_EQ(s.nominal.arm.link1_length_m, base.nominal.arm.link1_length_m);
  EXPECT_EQ(s.nominal.camera.focal_length_m, base.nominal.camera.focal_length_m);
  // Drawn around the nominal model, not the scenario's truth: a different truth, the same draw.
  Scenario other = base;
  other.truth.arm.link1_length_m = 0.7;
  other.truth.camera.focal_length_m = 0.02;
  EXPECT_EQ(values_of(vforce::sim::sweep_draw(other, 11, 0.2, 4)), values_of(d));
  // ...and a different nominal model scales it.
  other.nominal.arm.link1_length_m *= 2.0;
  EXPECT_EQ(vforce::sim::sweep_draw(other, 11, 0.2, 4).l1_m, 2.0 * d.l1_m);
}

TEST(Sweep, DrawKDoesNotDependOnTheNumberOfDraws) {
  const Scenario base = short_paper_robust();
  SweepOptions options;
  options.seed = 99;
  options.draws = 3;
  const SweepResult three = vforce::sim::run_sweep(base, options);
  options.draws = 5;
  const SweepResult five = vforce::sim::run_sweep(base, options);
  ASSERT_EQ(three.error, "");
  ASSERT_EQ(five.error, "");
  ASSERT_EQ(three.draws.size(), 3u);
  ASSERT_EQ(five.draws.size(), 5u);
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(values_of(three.draws[k]), values_of(five.draws[k]));
    expect_same_summary(three.draws[k].summary, five.draws[k].summary);
  }
  // A draw re-run alone is the same draw.
  const SweepDraw alone = vforce::sim::run_sweep_draw(base, options, 4);
  EXPECT_EQ(values_of(alone), values_of(five.draws[4]));
  expect_same_summary(alone.summary, five.draws[4].summary);
  EXPECT_EQ(alone.success, five.draws[4].success);
}

TEST(Sweep, CsvHasTheHeaderAndOneRowPerDraw) {
  const Scenario base = short_paper_robust();
  const fs::path path = temp_csv("rows");
  fs::remove(path);
  SweepOptions options;
  options.draws = 3;
  options.seed = 3;
  options.csv_path = path.string();
  const SweepResult result = vforce::sim::run_sweep(base, options);
  ASSERT_EQ(result.error, "");
  const std::vector<std::string> lines = lines_of(path);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0],
            "draw,l1_m,l2_m,m1_kg,m2_kg,a_1_m,b_rad,focal_m,theta_c_rad,dx_max_last5_px,dx_rms_px,"
            "dlambda_max_last5_n,dlambda_rms_last5_n,lambda_min_after_0_5s_n,diverged,faulted_ticks,"
            "success,error");
  EXPECT_EQ(lines[0], vforce::sim::sweep_csv_header());
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const std::string& row = lines[k + 1];
    EXPECT_EQ(std::count(row.begin(), row.end(), ','), 17);
    EXPECT_EQ(row, vforce::sim::sweep_csv_row(result.draws[k]));
    EXPECT_EQ(row.substr(0, row.find(',')), std::to_string(k));
    // Shortest round-trip numbers: the drawn l1 reads back exactly.
    const std::size_t from = row.find(',') + 1;
    EXPECT_EQ(std::stod(row.substr(from, row.find(',', from) - from)), result.draws[k].l1_m);
  }
  fs::remove(path);
}

TEST(Sweep, ADrawThatCannotStartIsRecordedAsAFailure) {
  Scenario base = short_paper_robust();
  base.task.start_r1_m = 3.0;  // out of reach of every drawn arm (l1 + l2 ≤ 1.2·0.95 m)
  const fs::path path = temp_csv("unreachable");
  SweepOptions options;
  options.draws = 2;
  options.seed = 1;
  options.csv_path = path.string();
  const SweepResult result = vforce::sim::run_sweep(base, options);
  ASSERT_EQ(result.error, "");
  ASSERT_EQ(result.draws.size(), 2u);
  EXPECT_EQ(result.successes, 0u);
  for (const SweepDraw& d : result.draws) {
    EXPECT_NE(d.error, "");
    EXPECT_FALSE(d.success);
  }
  const std::vector<std::string> lines = lines_of(path);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[1].find(",,,,,,,0,"), std::string::npos) << lines[1];  // no run columns, success 0
  const std::string text = vforce::sim::sweep_summary_text(result, options);
  EXPECT_NE(text.find("success rate: 0/2 (0.0 %)"), std::string::npos) << text;
  fs::remove(path);
}

TEST(Sweep, BadOptionsAndAnUnwritableCsvAreErrors) {
  const Scenario base = short_paper_robust();
  SweepOptions options;
  options.draws = 0;
  EXPECT_NE(vforce::sim::run_sweep(base, options).error, "");
  options.draws = 1;
  for (const double spread : {-0.1, 1.0, std::nan("")}) {
    options.spread = spread;
    EXPECT_NE(vforce::sim::run_sweep(base, options).error, "") << spread;
  }
  options.spread = 0.2;
  options.dx_bound_px = -1.0;
  EXPECT_NE(vforce::sim::run_sweep(base, options).error, "");
  options.dx_bound_px = 2.0;
  options.dlambda_bound_n = std::nan("");
  EXPECT_NE(vforce::sim::run_sweep(base, options).error, "");
  options.dlambda_bound_n = 0.5;
  options.csv_path = "/nonexistent-dir/sweep.csv";
  const SweepResult result = vforce::sim::run_sweep(base, options);
  EXPECT_NE(result.error.find("/nonexistent-dir/sweep.csv"), std::string::npos) << result.error;
  EXPECT_TRUE(result.draws.empty());  // failed before spending time on runs
}

TEST(Sweep, SuccessNeedsEveryCondition) {
  SweepOptions options;
  RunSummary good;
  good.dx_max_last5_px = 2.0;
  good.dlambda_max_last5_n = 0.5;
  good.lambda_min_after_0_5s_n = 1.0;
  EXPECT_TRUE(vforce::sim::sweep_success(good, options));
  RunSummary s = good;
  s.diverged = true;
  EXPECT_FALSE(vforce::sim::sweep_success(s, options));
  s = good;
  s.dx_max_last5_px = 2.0001;
  EXPECT_FALSE(vforce::sim::sweep_success(s, options));
  s = good;
  s.dlambda_max_last5_n = 0.5001;
  EXPECT_FALSE(vforce::sim::sweep_success(s, options));
  s = good;
  s.lambda_min_after_0_5s_n = 0.0;
  EXPECT_FALSE(vforce::sim::sweep_success(s, options));
  s = good;
  s.faulted_ticks = 1;
  EXPECT_FALSE(vforce::sim::sweep_success(s, options));
  s = good;
  s.dx_max_last5_px = std::nan("");
  EXPECT_FALSE(vforce::sim::sweep_success(s, options));
  options.dx_bound_px = 1.0;
  EXPECT_FALSE(vforce::sim::sweep_success(good, options));
}

// The customer's acceptance test: ten true plants within ±20 % of nominal, every one tracked
// within 2 px and 0.5 N over the last 5 s of the bundled paper-robust scenario.
TEST(Sweep, PaperRobustTracksTenDrawnPlants) {
  const Scenario base = paper_robust();
  SweepOptions options;
  options.draws = 10;
  options.seed = 1;
  const SweepResult result = vforce::sim::run_sweep(base, options);
  ASSERT_EQ(result.error, "");
  ASSERT_EQ(result.draws.size(), 10u);
  const std::string text = vforce::sim::sweep_summary_text(result, options);
  for (const SweepDraw& d : result.draws) {
    SCOPED_TRACE(d.draw);
    EXPECT_EQ(d.error, "");
    EXPECT_FALSE(d.summary.diverged);
    EXPECT_DOUBLE_EQ(d.summary.sim_time_s, base.task.duration_s);
    EXPECT_LE(d.summary.dx_max_last5_px, 2.0);
    EXPECT_LE(d.summary.dlambda_max_last5_n, 0.5);
    EXPECT_GT(d.summary.lambda_min_after_0_5s_n, 0.0);
    EXPECT_EQ(d.summary.faulted_ticks, 0u);
    EXPECT_TRUE(d.success);
  }
  EXPECT_EQ(result.successes, 10u) << text;
  EXPECT_NE(text.find("success rate: 10/10 (100.0 %)"), std::string::npos) << text;
}

}  // namespace
