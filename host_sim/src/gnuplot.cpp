#include "vforce/sim/gnuplot.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace vforce::sim {
namespace {

namespace fs = std::filesystem;

bool is_executable(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) && ::access(path.c_str(), X_OK) == 0;
}

// A POSIX shell single-quoted word: nothing inside is special but ' itself, written '\''.
std::string sh_quote(std::string_view text) {
  std::string out = "'";
  for (const char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs the command through the shell; returns its wait status (or -1) and its output.
int run_capturing(const std::string& command, std::string& output) {
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  return ::pclose(pipe);
}

}  // namespace

std::string find_executable(const std::string& command) {
  if (command.empty()) return "";
  if (command.find('/') != std::string::npos) {
    std::error_code ec;
    return is_executable(command) ? fs::absolute(command, ec).string() : "";
  }
  const char* path_env = std::getenv("PATH");
  std::string_view dirs = path_env != nullptr ? path_env : "/usr/bin:/bin";
  while (true) {
    const std::size_t colon = dirs.find(':');
    const std::string_view dir = dirs.substr(0, colon);
    std::error_code ec;
    const fs::path candidate =
        fs::absolute(fs::path(dir.empty() ? "." : std::string(dir)) / command, ec);
    if (!ec && is_executable(candidate)) return candidate.string();
    if (colon == std::string_view::npos) return "";
    dirs.remove_prefix(colon + 1);
  }
}

std::string gp_quote(std::string_view text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'') {
      out += "''";
    } else {
      out += static_cast<unsigned char>(c) < 0x20 ? ' ' : c;
    }
  }
  return out + "'";
}

GnuplotRun run_gnuplot(const std::string& gnuplot, const std::string& dir,
                       const std::string& script_name) {
  GnuplotRun run;
  const int status = run_capturing("cd " + sh_quote(dir) + " && " + sh_quote(gnuplot) + " " +
                                       sh_quote(script_name) + " </dev/null 2>&1",
                                   run.output);
  constexpr std::size_t kOutputTail = 2000;
  if (run.output.size() > kOutputTail) {
    run.output = "..." + run.output.substr(run.output.size() - kOutputTail);
  }
  if (status == -1) {
    run.error = "cannot run " + gnuplot;
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status)
                                ? "exit status " + std::to_string(WEXITSTATUS(status))
                                : "killed by signal " + std::to_string(WTERMSIG(status));
    run.error = "gnuplot failed (" + how + ") on " + (fs::path(dir) / script_name).string() +
                ":\n" + run.output;
  }
  return run;
}

}  // namespace vforce::sim
