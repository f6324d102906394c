// vforce-record's work: runs a scenario's adaptive task in the host simulator (double), records
// what the task read from the HAL at every tick and what it commanded, replays the same inputs
// through a float task on the host, and writes it all as a C++ source file that defines
// vforce::replay::recorded_run() (firmware/include/vforce/replay/recording.hpp).
#pragma once

#include <string>

#include "vforce/setup/scenario.hpp"
#include "vforce/sim/sim_run.hpp"

namespace vforce::sim {

struct RecordingResult {
  std::string error;     // empty on success
  RunSummary summary;    // of the recorded closed-loop run
  std::size_t ticks = 0;
  double max_float_vs_double_nm = 0.0;  // max |τ_float − τ_double| over the run
};

// Errors: the scenario's controller is not adaptive, its set-up fails, the double replay does
// not reproduce the closed loop bit for bit (the recording would be incomplete), the file cannot
// be written.
[[nodiscard]] RecordingResult write_recording_source(const setup::Scenario& scenario, const std::string& out_path);

}  // namespace vforce::sim
