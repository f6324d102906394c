// The per-lap figure of a law comparison (law_comparison.hpp): how the worst image error and the
// worst force error of each lap develop under each law, for the scenarios with laps.
#pragma once

#include <string>
#include <vector>

#include "vforce/sim/figures.hpp"
#include "vforce/sim/law_comparison.hpp"

namespace vforce::sim {

// For every scenario among runs whose runs have laps, writes into out_dir
//   SCENARIO_laps.csv  one row per lap: lap, then the lap's max image error [px] and max force
//                      error [N] under each law (NaN where a run has no such lap or failed)
//   SCENARIO_laps.gp   the gnuplot script, naming the CSV relative to out_dir:
//                      `cd OUT_DIR && gnuplot SCENARIO_laps.gp` redraws it
// and runs gnuplot on it, which writes SCENARIO_laps.png: the image error per lap left, the force
// error per lap right, one line with points per law. written: the PNGs (out_dir/...png). Never
// throws; the error names the file or gnuplot's exit status and output, as write_figures does.
[[nodiscard]] FigureResult write_lap_figures(const std::string& out_dir,
                                             const std::vector<LawRun>& runs,
                                             const std::string& gnuplot_command = "gnuplot");

}  // namespace vforce::sim
