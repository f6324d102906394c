// A parameter sweep: true plants drawn uniformly within ±spread of the scenario's nominal model,
// each run to its duration, one CSV row per draw, and the success rate.
//
// Draw k multiplies each of the nominal l1, l2, m1, m2, a, b, f and θc by (1 + spread·u),
// u uniform in [−1, 1), and puts the products into the scenario's true rig (everything else of the
// true rig, the nominal model, sensors, task and controller stay as in the scenario). The values
// come from SplitMix64 outputs 8k … 8k+7 of the stream seeded with `seed` (the generator skips
// ahead), so draw k depends only on (seed, k): the same on every platform and standard library,
// the same whatever the number of draws, and it can be re-run alone (sweep_draw, sweep_scenario).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {

struct SweepOptions {
  std::uint32_t draws = 0;        // ≥ 1
  std::uint64_t seed = 0;
  double spread = 0.2;            // relative half-width of the draws, in [0, 1)
  double dx_bound_px = 2.0;       // success: dx_max_last5_px ≤ this
  double dlambda_bound_n = 0.5;   // success: dlambda_max_last5_n ≤ this
  std::string csv_path;           // empty: no CSV
};

struct SweepDraw {
  std::uint32_t draw = 0;  // k
  // The drawn true values.
  double l1_m = 0.0;
  double l2_m = 0.0;
  double m1_kg = 0.0;
  double m2_kg = 0.0;
  double a_1_m = 0.0;
  double b_rad = 0.0;
  double focal_m = 0.0;
  double theta_c_rad = 0.0;
  RunSummary summary;  // of the run (default when error is set)
  std::string error;   // why the run could not start (e.g. the start point is out of reach)
  bool success = false;
};

struct SweepResult {
  std::vector<SweepDraw> draws;
  std::uint32_t successes = 0;
  std::string error;  // bad options, or the CSV cannot be written; draws may then be incomplete
};

// The sweep's success criterion for one run: not diverged, within dx_bound_px and
// dlambda_bound_n over the last 5 s, in contact with λ > 0 after 0.5 s, and no faulted tick.
[[nodiscard]] bool sweep_success(const RunSummary& summary, const SweepOptions& options);

// Draw k's true values (not run: summary default, success false). Needs a valid spread.
[[nodiscard]] SweepDraw sweep_draw(const setup::Scenario& base, std::uint64_t seed, double spread, std::uint32_t k);

// base with the drawn values put into its true rig (name: "<base name>-draw<k>").
[[nodiscard]] setup::Scenario sweep_scenario(const setup::Scenario& base, const SweepDraw& draw);

// Draws, runs (no files) and judges draw k alone; identical to draw k of run_sweep.
[[nodiscard]] SweepDraw run_sweep_draw(const setup::Scenario& base, const SweepOptions& options, std::uint32_t k);

// Runs draws 0 … N−1 in order and writes the CSV row by row (header: sweep_csv_header()).
// Errors (result.error): draws == 0, spread not in [0, 1), a bound not finite or negative, the CSV
// cannot be written. A draw that cannot start is recorded (SweepDraw::error) and is a failure.
[[nodiscard]] SweepResult run_sweep(const setup::Scenario& base, const SweepOptions& options);

[[nodiscard]] std::string sweep_csv_header();
// One CSV line (no newline): numbers in shortest round-trip form, booleans 0/1, the error quoted
// when it needs to be; the run's columns are empty when the draw could not start.
[[nodiscard]] std::string sweep_csv_row(const SweepDraw& draw);

// One line per draw (draw, dx_max_last5, dlambda_max_last5, success), the worst dx and dλ over the
// draws that ran, and last "success rate: S/N (P %)".
[[nodiscard]] std::string sweep_summary_text(const SweepResult& result, const SweepOptions& options);

}  // namespace vforce::sim
