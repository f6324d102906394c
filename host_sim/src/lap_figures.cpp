// The per-lap figure: a CSV and a gnuplot script per scenario with laps, and gnuplot run on it.
// Whether an axis is logarithmic is decided here from the numbers, so that the script stays a
// plain list of settings.
#include "vforce/sim/lap_figures.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "vforce/sim/gnuplot.hpp"

namespace vforce::sim {
namespace {

namespace fs = std::filesystem;

// Above this ratio of the largest to the smallest value a panel is drawn on a log scale: on a
// linear one the laws that do well would lie flat on the axis.
constexpr double kLogScaleRatio = 30.0;
// Up to this many laps every lap gets its tick; beyond, gnuplot's own (the numbers would touch).
constexpr std::size_t kMaxLapTics = 12;

// The runs of one scenario, by law (null: not among the runs).
struct ScenarioRuns {
  std::string name;
  std::array<const LawRun*, kLaws.size()> by_law{};
};

std::vector<ScenarioRuns> group(const std::vector<LawRun>& runs) {
  std::vector<ScenarioRuns> groups;
  for (const LawRun& run : runs) {
    auto found = std::find_if(groups.begin(), groups.end(),
                              [&](const ScenarioRuns& g) { return g.name == run.scenario; });
    if (found == groups.end()) found = groups.insert(groups.end(), ScenarioRuns{run.scenario, {}});
    found->by_law[static_cast<std::size_t>(run.law)] = &run;
  }
  return groups;
}

// The lap values of a run (empty when it failed or is not there).
const std::vector<double>* laps_of(const LawRun* run, bool force) {
  if (run == nullptr || !run->error.empty()) return nullptr;
  return force ? &run->summary.lap_dlambda_max_n : &run->summary.lap_dx_max_px;
}

std::size_t lap_count(const ScenarioRuns& g) {
  std::size_t laps = 0;
  for (const LawRun* run : g.by_law) {
    if (const std::vector<double>* v = laps_of(run, false)) laps = std::max(laps, v->size());
  }
  return laps;
}

// Shortest round-trip form; NaN (gnuplot skips the point) for what is missing or not finite.
std::string number(double value) {
  if (!std::isfinite(value)) return "NaN";
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

double lap_value(const LawRun* run, bool force, std::size_t lap) {
  const std::vector<double>* v = laps_of(run, force);
  return v != nullptr && lap < v->size() ? (*v)[lap] : std::numeric_limits<double>::quiet_NaN();
}

std::string column(Law law, bool force) {
  return std::string(law_name(law)) + (force ? "_dlambda_max_n" : "_dx_max_px");
}

std::string csv_text(const ScenarioRuns& g, std::size_t laps) {
  std::string text = "lap";
  for (const bool force : {false, true}) {
    for (const Law law : kLaws) text += "," + column(law, force);
  }
  text += "\n";
  for (std::size_t lap = 0; lap < laps; ++lap) {
    text += std::to_string(lap + 1);
    for (const bool force : {false, true}) {
      for (const Law law : kLaws) {
        text += "," + number(lap_value(g.by_law[static_cast<std::size_t>(law)], force, lap));
      }
    }
    text += "\n";
  }
  return text;
}

bool wants_log_scale(const ScenarioRuns& g, bool force, std::size_t laps) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = 0.0;
  for (const LawRun* run : g.by_law) {
    for (std::size_t lap = 0; lap < laps; ++lap) {
      const double v = lap_value(run, force, lap);
      if (std::isfinite(v) && v > 0.0) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  return hi > kLogScaleRatio * lo;
}

// The script text is laid out as gnuplot lines, one C++ line each; clang-format would rewrap them.
// clang-format off
std::string script(const ScenarioRuns& g, std::size_t laps, const std::string& csv_name,
                   const std::string& png_name) {
  constexpr std::array<const char*, kLaws.size()> kTitles = {
      "printed: −k·Ŵ, on s", "improved: −k·(Ŵ − Ŵ(0)), on s_T", "frozen: Ŵ = Ŵ(0)"};
  const std::string data = gp_quote(csv_name);
  std::ostringstream gp;
  gp << "# The worst errors of each lap of " << gp_quote(g.name) << " under each adaptive law, written by\n"
     << "# vforce-sim compare (host_sim/src/lap_figures.cpp). Files are named relative to this folder;\n"
     << "# to redraw: cd FOLDER && gnuplot " << g.name << "_laps.gp\n"
     << "set datafile separator comma\n"
     << "set datafile columnheaders\n"
     << "set encoding utf8\n"
     << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
     << "  set terminal pngcairo size 1200,520 enhanced font 'DejaVu Sans,11'\n"
     << "} else {\n"
     << "  set terminal png size 1200,520 enhanced\n"
     << "}\n"
     << "set output " << gp_quote(png_name) << "\n"
     << "set grid\n"
     << "set style line 1 lc rgb '#d62728' lw 1.5 pt 7 ps 0.9        # printed\n"
     << "set style line 2 lc rgb '#1f5fbf' lw 1.5 pt 5 ps 0.9        # improved\n"
     << "set style line 3 lc rgb '#555555' lw 1.5 pt 9 ps 1.0 dt 2   # frozen\n"
     << "set xlabel 'lap'\n"
     << "set xrange [0.5:" << number(static_cast<double>(laps) + 0.5) << "]\n"
     << (laps <= kMaxLapTics ? "set xtics 1\n" : "")
     << "unset key\n"
     << "set multiplot title " << gp_quote(g.name + ": the worst error of each lap, per adaptive law") << " noenhanced\n";
  const auto lines = [&](bool force) {
    for (std::size_t i = 0; i < kLaws.size(); ++i) {
      gp << (i == 0 ? "" : ", \\\n     ") << data << " using 'lap':" << gp_quote(column(kLaws[i], force))
         << " with linespoints ls " << i + 1 << " title '" << kTitles[i] << "'";
    }
    gp << "\n";
  };
  const auto panel = [&](bool force, const char* origin_x, const char* title, const char* ylabel) {
    gp << "set origin " << origin_x << ", 0.08\nset size 0.5, 0.86\n"
       << "set title '" << title << "'\n"
       << "set ylabel '" << ylabel << "'\n"
       << (wants_log_scale(g, force, laps) ? "set logscale y\nset yrange [*:*]\n" : "unset logscale y\nset yrange [0:*]\n")
       << "plot ";
    lines(force);
  };
  panel(false, "0", "image error: max ‖x − x_d‖ in the lap", "max image error [px]");
  panel(true, "0.5", "force error: max |λ − λ_d| in the lap", "max force error [N]");
  gp << "# One key for both panels: the same lines without data, plotted across the bottom strip,\n"
     << "# so that the key has the figure's whole width to lie in one row.\n"
     << "set origin 0, 0\nset size 1, 0.08\n"
     << "unset logscale y\nunset border\nunset tics\nunset grid\nunset title\nunset xlabel\nunset ylabel\n"
     << "set margins 0, 0, 0, 0\n"
     << "set xrange [0:1]\nset yrange [0:1]\n"
     << "set key center center horizontal nobox width 2\n"
     << "plot ";
  for (std::size_t i = 0; i < kLaws.size(); ++i) {
    gp << (i == 0 ? "" : ", ") << "NaN with linespoints ls " << i + 1 << " title '" << kTitles[i] << "'";
  }
  gp << "\nunset multiplot\n";
  return gp.str();
}
// clang-format on

bool write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return static_cast<bool>(out.flush());
}

FigureResult write_unguarded(const std::string& out_dir, const std::vector<LawRun>& runs,
                             const std::string& gnuplot_command) {
  FigureResult result;
  std::error_code ec;
  const fs::path dir = fs::absolute(out_dir, ec);
  if (ec) return {{}, "bad output folder " + out_dir + ": " + ec.message()};
  std::string gnuplot;
  for (const ScenarioRuns& g : group(runs)) {
    const std::size_t laps = lap_count(g);
    if (laps == 0) continue;
    const std::string csv_name = g.name + "_laps.csv";
    const std::string script_name = g.name + "_laps.gp";
    const std::string png_name = g.name + "_laps.png";
    if (!write_file(dir / csv_name, csv_text(g, laps)))
      return {{}, "cannot write " + (dir / csv_name).string()};
    if (!write_file(dir / script_name, script(g, laps, csv_name, png_name))) {
      return {{}, "cannot write " + (dir / script_name).string()};
    }
    if (gnuplot.empty()) gnuplot = find_executable(gnuplot_command);
    if (gnuplot.empty())
      return {{}, "gnuplot not found: install gnuplot-nox (toolchain/deps.sh does)"};
    // An old figure must not pass for the new one if gnuplot stops early.
    fs::remove(dir / png_name, ec);
    const GnuplotRun run = run_gnuplot(gnuplot, dir.string(), script_name);
    if (!run.error.empty()) return {{}, run.error};
    if (fs::file_size(dir / png_name, ec) == 0 || ec) {
      return {
          {},
          "gnuplot exited 0 but did not write " + (dir / png_name).string() + ":\n" + run.output};
    }
    result.written.push_back((fs::path(out_dir) / png_name).string());
  }
  return result;
}

}  // namespace

FigureResult write_lap_figures(const std::string& out_dir, const std::vector<LawRun>& runs,
                               const std::string& gnuplot_command) {
  // As write_figures: what is left to throw is running out of memory, and the caller must not
  // die of a figure.
  try {
    return write_unguarded(out_dir, runs, gnuplot_command);
  } catch (const std::exception& e) {
    return {{}, std::string("lap figures: ") + e.what()};
  } catch (...) {
    return {{}, "lap figures: unknown exception"};
  }
}

}  // namespace vforce::sim
