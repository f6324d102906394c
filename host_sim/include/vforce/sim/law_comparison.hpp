// The adaptive law as the paper prints it against the improved one, on the same scenarios: each
// scenario run three ways, everything but the law as the scenario says.
//   printed   leakage −k·Ŵ (towards zero), updates driven by the whole sliding vector s
//   improved  leakage −k·(Ŵ − Ŵ(0)) (towards the offline fit), updates driven by s_T (the part of
//             s along the surface)
//   frozen    the improved scenario with every adaptation rate and leakage gain 0: the weights
//             never move, so what is left is the offline fit alone
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {

enum class Law : std::uint8_t { kPrinted, kImproved, kFrozen };
inline constexpr std::array<Law, 3> kLaws = {Law::kPrinted, Law::kImproved, Law::kFrozen};

[[nodiscard]] const char* law_name(Law law);  // "printed", "improved", "frozen"

// The scenario with the law's leakage target and update direction (frozen: also its gains 0,
// and the name suffixed "-frozen" as with_frozen_weights does).
[[nodiscard]] setup::Scenario with_law(const setup::Scenario& scenario, Law law);

struct LawRun {
  std::string scenario;  // the scenario's name as given (without the law)
  Law law = Law::kPrinted;
  RunSummary summary;
  std::string error;  // empty on success; otherwise why the run could not start
};

// Runs every scenario under every law: scenario order as given, then printed, improved, frozen.
// The runs are independent and run on `threads` threads (0: one per core); each writes only its
// own result, so the results are the same for any number of threads. An error for a scenario
// whose controller is not the adaptive one (it has no law).
[[nodiscard]] std::vector<LawRun> compare_laws(const std::vector<setup::Scenario>& scenarios,
                                               unsigned threads = 0);

// A number as the table prints it: 3 significant digits in fixed notation ("0.122", "0.0445",
// "12.3"); scientific only outside [1e-4, 1e6), "–" when not finite.
[[nodiscard]] std::string three_significant(double value);

// The results as a Markdown table, one row per run: the worst image and force errors over the
// last 5 s, and over the first and the last lap ("–" without laps).
[[nodiscard]] std::string comparison_markdown(const std::vector<LawRun>& runs);

// The results as JSON: {"SCENARIO": {"printed": SUMMARY, "improved": ..., "frozen": ...}, ...},
// SUMMARY as summary_json writes it (wall_s 0, so that the file does not change from run to
// run), or {"error": "..."}.
[[nodiscard]] std::string comparison_json(const std::vector<LawRun>& runs);

}  // namespace vforce::sim
