#include <chrono>
#include <cstdio>
#include <fstream>

#include "commands.hpp"
#include "vforce/sim/figures.hpp"
#include "vforce/sim/sim_run.hpp"
#include "vforce/sim/sweep.hpp"

namespace vforce::sim::cli {

bool write_text(const std::string& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
  return static_cast<bool>(file);
}

bool load_scenarios(const std::vector<std::string>& names, bool quiet, std::vector<setup::Scenario>& scenarios) {
  for (const std::string& name : names) {
    const std::string path = setup::scenario_file_path(name, VFORCE_SCENARIO_DIR);
    const setup::ScenarioLoad load = setup::load_scenario_file(path, VFORCE_SCENARIO_DIR);
    if (!load.scenario) {
      std::fprintf(stderr, "vforce-sim: %s: %s\n", path.c_str(), load.error.c_str());
      return false;
    }
    if (!quiet) {
      for (const std::string& note : load.notes) std::fprintf(stderr, "vforce-sim: note: %s\n", note.c_str());
    }
    scenarios.push_back(*load.scenario);
  }
  return true;
}

bool write_summary(const Arguments& args, const std::filesystem::path& out_dir, const std::string& json) {
  if (write_text((out_dir / "summary.json").string(), json) &&
      (args.summary_json_path.empty() || write_text(args.summary_json_path, json))) {
    return true;
  }
  std::fprintf(stderr, "vforce-sim: cannot write the summary\n");
  return false;
}

int run_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  RunOptions options;
  options.timeseries_csv_path = (out_dir / "timeseries.csv").string();
  options.image_path_csv_path = (out_dir / "image_path.csv").string();

  // The only clock in the simulator: wall time of the whole run, for the speed figure.
  const auto wall_start = std::chrono::steady_clock::now();
  const RunResult result = run_scenario(scenario, options);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (!result.error.empty()) {
    std::fprintf(stderr, "vforce-sim: %s\n", result.error.c_str());
    return 2;
  }

  if (!write_summary(args, out_dir, summary_json(result.summary, wall_s))) return 2;
  if (!args.quiet) {
    std::fputs(summary_text(result.summary, wall_s).c_str(), stdout);
    std::printf("results in %s/\n", out_dir.string().c_str());
  }
  if (result.summary.diverged) {
    std::fprintf(stderr, "vforce-sim: the run diverged at t = %g s\n", result.summary.sim_time_s);
    return 1;
  }
  if (args.figures) {
    const FigureResult figures = write_figures(out_dir.string(), scenario.name);
    if (!figures.error.empty()) {
      std::fprintf(stderr, "vforce-sim: figures: %s\n", figures.error.c_str());
      return 3;
    }
    if (!args.quiet) {
      for (const std::string& png : figures.written) std::printf("figure %s\n", png.c_str());
    }
  }
  return 0;
}

int sweep_command(const Arguments& args, const setup::Scenario& scenario, const std::filesystem::path& out_dir) {
  SweepOptions options;
  options.draws = args.draws;
  options.seed = args.seed;
  options.csv_path = (out_dir / "sweep.csv").string();
  const SweepResult result = run_sweep(scenario, options);
  if (!result.error.empty()) {
    std::fprintf(stderr, "vforce-sim: sweep: %s\n", result.error.c_str());
    return 2;
  }
  if (!args.quiet) {
    std::fputs(sweep_summary_text(result, options).c_str(), stdout);
    std::printf("results in %s\n", options.csv_path.c_str());
  }
  return 0;
}

}  // namespace vforce::sim::cli
