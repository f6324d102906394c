#include <cstdio>

#include "commands.hpp"
#include "vforce/sim/range_analysis.hpp"

namespace vforce::sim::cli {

int ranges_command(const Arguments& args) {
  // Every shipped scenario, and random plants around the paper's robust set-up: the values a
  // user's rig reaches, and those of the plants the sweep judges.
  const std::vector<std::string> names =
      args.scenarios.empty()
          ? std::vector<std::string>{"paper", "paper-robust", "exact", "laps", "laps-long", "hil-realtime"}
          : args.scenarios;
  std::vector<setup::Scenario> scenarios;
  std::vector<setup::Scenario> sweep_base;
  if (!load_scenarios(names, true, scenarios) || !load_scenarios({"paper-robust"}, true, sweep_base)) return 2;
  RangeSweep sweep;
  sweep.base = &sweep_base.front();
  sweep.draws = args.draws > 0 ? args.draws : 20;
  sweep.seed = args.has_seed ? args.seed : 3;
  const RangeAnalysis analysis = analyse_ranges(scenarios, sweep);
  if (!analysis.error.empty()) {
    std::fprintf(stderr, "vforce-sim: ranges: %s\n", analysis.error.c_str());
    return 2;
  }
  const std::string table = range_table_markdown(analysis);
  if (!args.quiet) std::fputs(table.c_str(), stdout);
  if (!args.out_dir.empty() && !write_text(args.out_dir, table)) {
    std::fprintf(stderr, "vforce-sim: ranges: cannot write %s\n", args.out_dir.c_str());
    return 2;
  }
  for (const std::string& v : analysis.violations) std::fprintf(stderr, "vforce-sim: ranges: %s\n", v.c_str());
  return analysis.violations.empty() ? 0 : 1;
}

}  // namespace vforce::sim::cli
