// The range analysis of the fixed-point controller: the double controller run with a range probe
// over scenarios and a sweep's random plants, each named value's extremes set against the
// fixed-point format (app::FixedControllerScalar), as a Markdown table (docs/fixed-point-ranges.md
// is this table, written by `vforce-sim ranges`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vforce/setup/scenario.hpp"
#include "vforce/sim/range_probe.hpp"

namespace vforce::sim {

// What the format must leave: every value's magnitude at least 2^kRangeHeadroomBits below the
// format's largest, and the largest weight increment of each network at least
// 2^kIncrementResolutionBits LSB (so that the learning does not round to nothing).
inline constexpr int kRangeHeadroomBits = 4;
inline constexpr int kIncrementResolutionBits = 8;

struct RangeSweep {
  const setup::Scenario* base = nullptr;  // none: no sweep
  std::uint32_t draws = 0;
  std::uint64_t seed = 0;
};

struct RangeAnalysis {
  RangeProbe probe;                // over every step of every run
  std::vector<std::string> runs;   // what was run, for the table's heading
  std::vector<std::string> violations;  // signals that leave the format's headroom, and why
  std::string error;               // a run that could not start
};

// The signals of a probe's record that leave the format's headroom, or whose largest increment is
// below the resolution, each with why (none: all within).
[[nodiscard]] std::vector<std::string> range_violations(const RangeProbe& probe);

// Runs each scenario and the sweep's draws with the double controller under the probe.
[[nodiscard]] RangeAnalysis analyse_ranges(const std::vector<setup::Scenario>& scenarios, const RangeSweep& sweep);

// The table: per signal its observed range, smallest nonzero magnitude, the format, the headroom
// and resolution in bits; then the violations (none: "every signal within").
[[nodiscard]] std::string range_table_markdown(const RangeAnalysis& analysis);

}  // namespace vforce::sim
