#include <cstdio>

#include "commands.hpp"
#include "vforce/sim/lap_figures.hpp"
#include "vforce/sim/law_comparison.hpp"

namespace vforce::sim::cli {

int compare_command(const Arguments& args) {
  const std::vector<std::string> names =
      args.scenarios.empty()
          ? std::vector<std::string>{"paper-robust", "laps", "laps-long", "exact"}
          : args.scenarios;
  std::vector<setup::Scenario> scenarios;
  if (!load_scenarios(names, args.quiet, scenarios)) return 2;
  // The name keys compare.json and names the figure's files: two of one name would overwrite.
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (scenarios[j].name == scenarios[i].name)
        return usage_error("compare: two scenarios named '" + scenarios[i].name + "'");
    }
  }
  const std::filesystem::path out_dir = args.out_dir.empty()
                                            ? std::filesystem::path("results") / "compare"
                                            : std::filesystem::path(args.out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return usage_error("cannot create " + out_dir.string() + ": " + ec.message());

  const std::vector<LawRun> runs = compare_laws(scenarios);
  const std::string table = comparison_markdown(runs);
  if (!write_text((out_dir / "compare.md").string(), table) ||
      !write_text((out_dir / "compare.json").string(), comparison_json(runs))) {
    std::fprintf(stderr, "vforce-sim: compare: cannot write into %s\n", out_dir.string().c_str());
    return 2;
  }
  if (!args.quiet) std::fputs(table.c_str(), stdout);
  bool failed = false;
  for (const LawRun& run : runs) {
    if (run.error.empty()) continue;
    std::fprintf(stderr, "vforce-sim: compare: %s, %s: %s\n", run.scenario.c_str(),
                 law_name(run.law), run.error.c_str());
    failed = true;
  }
  if (failed) return 2;
  if (args.figures) {
    const FigureResult figures =
        write_lap_figures(out_dir.string(), runs);
    if (!figures.error.empty()) {
      std::fprintf(stderr, "vforce-sim: figures: %s\n", figures.error.c_str());
      return 3;
    }
    if (!args.quiet) {
      for (const std::string& png : figures.written) std::printf("figure %s\n", png.c_str());
    }
  }
  if (!args.quiet) std::printf("results in %s/\n", out_dir.string().c_str());
  return 0;
}

}  // namespace vforce::sim::cli
