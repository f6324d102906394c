// Running gnuplot from the simulator: where the executable is, how a string goes into a script,
// and running a script inside the folder its data files are in (so that it names them relative to
// it and can be rerun by hand there).
#pragma once

#include <string>
#include <string_view>

namespace vforce::sim {

// The absolute path of command (a name looked up on PATH, or a path), or "" when there is none.
[[nodiscard]] std::string find_executable(const std::string& command);

// A gnuplot single-quoted string: no backslash escapes and no `command` substitution inside;
// '' stands for ', and a line break would end the command.
[[nodiscard]] std::string gp_quote(std::string_view text);

struct GnuplotRun {
  std::string error;   // empty when gnuplot exited 0
  std::string output;  // what it printed (stdout and stderr), its last 2000 characters
};

// Runs `cd dir && gnuplot script_name` with no input. gnuplot is an executable's absolute path
// (find_executable). The error is "cannot run GNUPLOT" or "gnuplot failed (exit status N) on
// DIR/SCRIPT:\n" and the output.
[[nodiscard]] GnuplotRun run_gnuplot(const std::string& gnuplot, const std::string& dir,
                                     const std::string& script_name);

}  // namespace vforce::sim
