// Each sign of the adaptive law, pinned in closed loop. The printed paper has several signs wrong;
// the controller uses the ones derived from (37)–(38). For every sign, the loop runs the
// paper-robust scenario with that sign's gain raised until it matters (at the paper's gains a
// flipped sign changes nothing visible in 10 s), once with the derived sign and once flipped:
// the derived one must track, the flipped one must not. Raised gains, measured on this plant:
//   L_d = 500, L_m = 5, L_x = 5e6, L_f = 0.5, k = 0.1 (leakage), k̄_m = k_f = 0.25 (boundary layer),
// all within the schema's ranges (each test checks that the scenario file would be accepted).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "support/bundled_scenario.hpp"
#include "vforce/sim/closed_loop.hpp"
#include "vforce/setup/scenario.hpp"

namespace vforce::sim {
namespace {

using control::CorrectedSigns;
using control::CustomSigns;
// CustomSigns<AdaptD, AdaptM, AdaptX, AdaptF, Leakage, RobustM, RobustF>; derived: <−,+,+,+,−,+,+>.
using FlippedAdaptD = CustomSigns<+1, +1, +1, +1, -1, +1, +1>;
using FlippedAdaptM = CustomSigns<-1, -1, +1, +1, -1, +1, +1>;
using FlippedAdaptX = CustomSigns<-1, +1, -1, +1, -1, +1, +1>;
using FlippedAdaptF = CustomSigns<-1, +1, +1, -1, -1, +1, +1>;
using FlippedLeakage = CustomSigns<-1, +1, +1, +1, +1, +1, +1>;  // the printed +kŴ
using FlippedRobustM = CustomSigns<-1, +1, +1, +1, -1, -1, +1>;  // the printed −k̄ sgn(·)
using FlippedRobustF = CustomSigns<-1, +1, +1, +1, -1, +1, -1>;

setup::Scenario paper_robust_for_6_s() {
  setup::Scenario scenario = testing::bundled_scenario("paper-robust");
  scenario.task.duration_s = 6.0;  // the "last 5 s" window then starts after the first second
  return scenario;
}

template <typename Signs>
RunSummary run(const setup::Scenario& scenario) {
  const RunResult result = run_adaptive<double, Signs>(scenario, RunOptions{});
  EXPECT_EQ(result.error, "");
  return result.summary;
}

// Tracking as the sweep judges it: within 2 px and 0.5 N over the last 5 s, never a fault.
bool tracks(const RunSummary& s) {
  return !s.diverged && s.faulted_ticks == 0 && s.dx_max_last5_px <= 2.0 && s.dlambda_max_last5_n <= 0.5;
}

std::string describe(const RunSummary& s) {
  return "dx_max " + std::to_string(s.dx_max_last5_px) + " px, dlambda_max " +
         std::to_string(s.dlambda_max_last5_n) + " N, faulted ticks " + std::to_string(s.faulted_ticks) +
         (s.diverged ? ", diverged" : "");
}

// The raised gains are ones a user can write: the scenario, written back as YAML over its base,
// passes the schema.
void expect_schema_accepts(const setup::Scenario& s) {
  const control::LeakageTarget target = s.controller.adaptive.leakage_target;
  const auto& g = s.controller.adaptive;
  const std::string yaml =
      "base: " + std::string(VFORCE_SCENARIO_DIR) +
      "/paper-robust\nname: raised\ncontroller:\n  adaptive:\n" +
      "    leakage_target: " + (target == control::LeakageTarget::kZero ? "zero" : "initial") +
      "\n" + "    l_d: " + std::to_string(g.l_d) + "\n    l_m: " + std::to_string(g.l_m) +
      "\n    l_x: " + std::to_string(g.l_x) + "\n    l_f: " + std::to_string(g.l_f) +
      "\n    k1: " + std::to_string(g.k1) + "\n    k2: " + std::to_string(g.k2) +
      "\n    k3: " + std::to_string(g.k3) + "\n    k4: " + std::to_string(g.k4) +
      "\n    km_bar: " + std::to_string(g.km_bar) + "\n    kf: " + std::to_string(g.kf) + "\n";
  // One file per test and process: ctest runs the sign tests side by side.
  const std::string path = ::testing::TempDir() + "raised_gains_" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                           std::to_string(::getpid()) + ".yaml";
  {
    std::ofstream file(path);
    file << yaml;
  }
  const setup::ScenarioLoad load = setup::load_scenario_file(path);
  std::remove(path.c_str());
  EXPECT_TRUE(load.scenario.has_value()) << load.error << "\n" << yaml;
}

template <typename Flipped>
void expect_only_derived_sign_tracks(const setup::Scenario& scenario) {
  expect_schema_accepts(scenario);
  const RunSummary derived = run<CorrectedSigns>(scenario);
  const RunSummary flipped = run<Flipped>(scenario);
  EXPECT_TRUE(tracks(derived)) << "derived sign: " << describe(derived);
  EXPECT_FALSE(tracks(flipped)) << "flipped sign: " << describe(flipped);
}

TEST(LawSigns, DynamicsNetworkAdaptation29) {
  setup::Scenario s = paper_robust_for_6_s();
  s.controller.adaptive.l_d = 500.0;
  expect_only_derived_sign_tracks<FlippedAdaptD>(s);
}

TEST(LawSigns, ManipulatorJacobianAdaptation30) {
  setup::Scenario s = paper_robust_for_6_s();
  s.controller.adaptive.l_m = 5.0;
  expect_only_derived_sign_tracks<FlippedAdaptM>(s);
}

TEST(LawSigns, ImageJacobianAdaptation31) {
  setup::Scenario s = paper_robust_for_6_s();
  s.controller.adaptive.l_x = 5e6;
  expect_only_derived_sign_tracks<FlippedAdaptX>(s);
}

TEST(LawSigns, NormalCorrectionAdaptation32) {
  setup::Scenario s = paper_robust_for_6_s();
  s.controller.adaptive.l_f = 0.5;
  expect_only_derived_sign_tracks<FlippedAdaptF>(s);
}

TEST(LawSigns, RobustTermKm28) {
  setup::Scenario s = paper_robust_for_6_s();
  s.controller.adaptive.switching = control::SwitchingMode::kBoundaryLayer;
  s.controller.adaptive.km_bar = 0.25;  // inside the layer: an extra damping k̄λ²/φ ≈ 100 Nm·s/rad
  expect_only_derived_sign_tracks<FlippedRobustM>(s);
}

TEST(LawSigns, RobustTermKf28) {
  setup::Scenario s = paper_robust_for_6_s();
  s.controller.adaptive.switching = control::SwitchingMode::kBoundaryLayer;
  s.controller.adaptive.kf = 0.25;
  expect_only_derived_sign_tracks<FlippedRobustF>(s);
}

// σ-modification towards zero (the printed law's target): −kŴ shrinks the weights (e^{−k·t} with
// nothing else pulling), the printed +kŴ makes them grow (e^{+k·t}). With k = 0.1 over 6 s: about
// 0.55 and 1.82.
TEST(LawSigns, LeakageShrinksTheWeights) {
  setup::Scenario s = paper_robust_for_6_s();
  auto& g = s.controller.adaptive;
  g.leakage_target = control::LeakageTarget::kZero;
  g.k1 = g.k2 = g.k3 = g.k4 = 0.1;
  expect_schema_accepts(s);
  const RunSummary derived = run<CorrectedSigns>(s);
  const RunSummary flipped = run<FlippedLeakage>(s);
  for (const std::size_t network : {0u, 1u, 3u}) {  // Ŵ_f starts at zero: no ratio
    EXPECT_LT(derived.weight_norm_ratio[network], 0.6) << network;
    EXPECT_GT(flipped.weight_norm_ratio[network], 1.7) << network;
  }
}

// Leakage towards the initial weights, −k(Ŵ − Ŵ(0)): with a raised learning rate moving Ŵ_m away
// from its fit and k = 2, the derived sign holds the weights near the fit and tracks; the flipped
// +k(Ŵ − Ŵ(0)) amplifies every deviation by e^{k·t} (e^12 in 6 s) and does not.
TEST(LawSigns, LeakageTowardsTheInitialWeights) {
  setup::Scenario s = paper_robust_for_6_s();
  auto& g = s.controller.adaptive;
  ASSERT_EQ(g.leakage_target, control::LeakageTarget::kInitial);
  g.l_m = 5.0;
  g.k1 = g.k2 = g.k3 = g.k4 = 2.0;
  expect_only_derived_sign_tracks<FlippedLeakage>(s);
}

}  // namespace
}  // namespace vforce::sim
