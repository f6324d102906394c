#include "vforce/sim/range_analysis.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "vforce/app/controller_scalar.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/sweep.hpp"

namespace vforce::sim {
namespace {

using Fixed = app::FixedControllerScalar;
const double kFormatMax = static_cast<double>(Fixed::max());
const double kFormatLsb = static_cast<double>(Fixed::lsb());

bool is_increment(control::StepSignal s) {
  return s == control::StepSignal::kIncrementD || s == control::StepSignal::kIncrementM ||
         s == control::StepSignal::kIncrementX || s == control::StepSignal::kIncrementF;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

std::string run_with_probe(const setup::Scenario& scenario, RangeProbe& probe) {
  setup::Scenario in_double = scenario;
  in_double.controller.scalar = setup::ControllerScalar::kDouble;
  RunOptions options;
  options.range_probe = &probe;
  return run_scenario(in_double, options).error;
}

}  // namespace

RangeAnalysis analyse_ranges(const std::vector<setup::Scenario>& scenarios, const RangeSweep& sweep) {
  RangeAnalysis analysis;
  for (const setup::Scenario& scenario : scenarios) {
    if (const std::string error = run_with_probe(scenario, analysis.probe); !error.empty()) {
      analysis.error = scenario.name + ": " + error;
      return analysis;
    }
    analysis.runs.push_back(scenario.name);
  }
  if (sweep.base != nullptr && sweep.draws > 0) {
    for (std::uint32_t k = 0; k < sweep.draws; ++k) {
      const SweepDraw draw = sweep_draw(*sweep.base, sweep.seed, 0.2, k);
      // A draw whose start is out of reach runs nowhere: the sweep counts it a failure too.
      (void)run_with_probe(sweep_scenario(*sweep.base, draw), analysis.probe);
    }
    analysis.runs.push_back(sweep.base->name + " sweep (seed " + std::to_string(sweep.seed) + ", draws 0-" +
                            std::to_string(sweep.draws - 1) + ", ±20 %)");
  }
  analysis.violations = range_violations(analysis.probe);
  return analysis;
}

std::vector<std::string> range_violations(const RangeProbe& probe) {
  std::vector<std::string> violations;
  for (std::size_t i = 0; i < control::kStepSignalCount; ++i) {
    const auto signal = static_cast<control::StepSignal>(i);
    const SignalRange& r = probe.range(signal);
    const char* name = control::step_signal_info(signal).name;
    if (r.values == 0) continue;
    const double largest = r.largest_magnitude();
    if (!(largest * std::ldexp(1.0, kRangeHeadroomBits) <= kFormatMax)) {
      violations.push_back(std::string(name) + ": |x| reaches " + number(largest) + ", less than " +
                           std::to_string(kRangeHeadroomBits) + " bits below the format's " + number(kFormatMax));
    }
    if (is_increment(signal) && !(largest >= std::ldexp(kFormatLsb, kIncrementResolutionBits))) {
      violations.push_back(std::string(name) + ": the largest increment " + number(largest) + " is below " +
                           std::to_string(kIncrementResolutionBits) + " bits of the LSB " + number(kFormatLsb));
    }
  }
  return violations;
}

std::string range_table_markdown(const RangeAnalysis& analysis) {
  std::string out = "# Fixed-point ranges\n\nWritten by `vforce-sim ranges --out docs/fixed-point-ranges.md`; do not edit.\n\n";
  out += "The double controller's values at every step of: ";
  for (std::size_t i = 0; i < analysis.runs.size(); ++i) out += (i ? ", " : "") + analysis.runs[i];
  out += ". The fixed-point controller holds every one in Q" + std::to_string(Fixed::kIntegerBits) + "." +
         std::to_string(Fixed::kFractionBits) + " (int64: |x| < " + number(kFormatMax) + ", LSB " + number(kFormatLsb) +
         "); its two inverses work on matrices scaled to [½, 1) by a power of two (control/checked_inverse.hpp), "
         "so the values between (ĴĴᵀ, determinants) are bounded by construction and not listed.\n\n";
  out += "Headroom: log2(format max / max |x|), at least " + std::to_string(kRangeHeadroomBits) +
         " required. Resolution: log2(smallest nonzero |x| / LSB); negative means such values round to 0 "
         "(the largest weight increments must have at least " + std::to_string(kIncrementResolutionBits) + ").\n\n";
  out += "| signal | what | min | max | smallest nonzero \\|x\\| | headroom (bits) | resolution (bits) | largest / LSB (bits) |\n";
  out += "|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < control::kStepSignalCount; ++i) {
    const auto signal = static_cast<control::StepSignal>(i);
    const SignalRange& r = analysis.probe.range(signal);
    const control::StepSignalInfo& info = control::step_signal_info(signal);
    out += std::string("| ") + info.name + " | " + info.meaning + " | ";
    if (r.values == 0) {
      out += "— | — | — | — | — | — |\n";
      continue;
    }
    const double largest = r.largest_magnitude();
    const bool any_nonzero = std::isfinite(r.smallest_magnitude);
    out += number(r.min) + " | " + number(r.max) + " | " + (any_nonzero ? number(r.smallest_magnitude) : "0") + " | ";
    out += (largest > 0.0 ? number(std::floor(std::log2(kFormatMax / largest))) : "—") + " | ";
    out += (any_nonzero ? number(std::floor(std::log2(r.smallest_magnitude / kFormatLsb))) : "—") + " | ";
    out += (largest > 0.0 ? number(std::floor(std::log2(largest / kFormatLsb))) : "—") + " |\n";
  }
  out += "\n";
  if (analysis.violations.empty()) {
    out += "Every signal within the format's headroom, and every network's largest increment above its resolution.\n";
  } else {
    out += "Outside the format:\n\n";
    for (const std::string& v : analysis.violations) out += "- " + v + "\n";
  }
  return out;
}

}  // namespace vforce::sim
