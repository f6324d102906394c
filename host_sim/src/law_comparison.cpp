#include "vforce/sim/law_comparison.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <numeric>
#include <system_error>
#include <thread>

#include "vforce/sim/json_text.hpp"

namespace vforce::sim {

const char* law_name(Law law) {
  switch (law) {
    case Law::kPrinted:
      return "printed";
    case Law::kImproved:
      return "improved";
    case Law::kFrozen:
      return "frozen";
  }
  return "unknown";
}

setup::Scenario with_law(const setup::Scenario& scenario, Law law) {
  setup::Scenario s = scenario;
  setup::AdaptiveGains& g = s.controller.adaptive;
  if (law == Law::kPrinted) {
    g.leakage_target = control::LeakageTarget::kZero;
    g.update_direction = control::UpdateDirection::kFull;
    return s;
  }
  g.leakage_target = control::LeakageTarget::kInitial;
  g.update_direction = control::UpdateDirection::kMotion;
  return law == Law::kFrozen ? setup::with_frozen_weights(s) : s;
}

namespace {

// One run, never throwing: an exception escaping a thread would end the process.
void run_one(const setup::Scenario& scenario, Law law, LawRun& out) {
  out.scenario = scenario.name;
  out.law = law;
  if (scenario.controller.kind != setup::ControllerKind::kAdaptive) {
    out.error = "controller.kind: the comparison needs the adaptive controller (it has the laws)";
    return;
  }
  try {
    RunResult result = run_scenario(with_law(scenario, law), RunOptions{});
    out.summary = std::move(result.summary);
    out.error = std::move(result.error);
  } catch (const std::exception& e) {
    out.error = std::string("run failed: ") + e.what();
  } catch (...) {
    out.error = "run failed: unknown exception";
  }
}

}  // namespace

std::vector<LawRun> compare_laws(const std::vector<setup::Scenario>& scenarios, unsigned threads) {
  std::vector<LawRun> runs(scenarios.size() * kLaws.size());
  // The longest runs start first, so that no thread is left with one at the end while the
  // others idle; where a result goes does not depend on when it was run.
  std::vector<std::size_t> order(runs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return scenarios[a / kLaws.size()].task.duration_s >
           scenarios[b / kLaws.size()].task.duration_s;
  });
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < order.size(); i = next++) {
      const std::size_t slot = order[i];
      run_one(scenarios[slot / kLaws.size()], kLaws[slot % kLaws.size()], runs[slot]);
    }
  };
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t count = std::min<std::size_t>(threads, runs.size());
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < count; ++t) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // a thread that cannot start leaves its share to the others
    }
  }
  work();  // this thread is one of them
  for (std::thread& t : pool) t.join();
  return runs;
}

std::string three_significant(double value) {
  if (!std::isfinite(value)) return "–";
  if (value == 0.0) return "0";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.2e", value);
  const double size = std::abs(value);
  if (size < 1e-4 || size >= 1e6) return buffer;
  // The decade after rounding to 3 digits, which the exponent says: 0.09996 is 0.100, three
  // decimals, not 0.1000.
  const int decade = std::atoi(std::strchr(buffer, 'e') + 1);
  std::snprintf(buffer, sizeof buffer, "%.*f", std::max(0, 2 - decade), value);
  return buffer;
}

namespace {

// Characters, not bytes: "λ" and "–" take one column each in a terminal.
std::size_t columns_of(const std::string& text) {
  return static_cast<std::size_t>(std::count_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  }));
}

std::string first_or_dash(const std::vector<double>& laps) {
  return laps.empty() ? "–" : three_significant(laps.front());
}
std::string last_or_dash(const std::vector<double>& laps) {
  return laps.empty() ? "–" : three_significant(laps.back());
}

std::vector<std::string> row_of(const LawRun& run) {
  std::string law = law_name(run.law);
  if (!run.error.empty()) return {run.scenario, law + " (failed)", "–", "–", "–", "–", "–", "–"};
  const RunSummary& s = run.summary;
  if (s.diverged) law += " (diverged)";
  return {run.scenario,
          law,
          three_significant(s.dx_max_last5_px),
          three_significant(s.dlambda_max_last5_n),
          first_or_dash(s.lap_dx_max_px),
          last_or_dash(s.lap_dx_max_px),
          first_or_dash(s.lap_dlambda_max_n),
          last_or_dash(s.lap_dlambda_max_n)};
}

}  // namespace

std::string comparison_markdown(const std::vector<LawRun>& runs) {
  const std::vector<std::string> header = {"scenario",          "law",
                                           "dx_max_last5 [px]", "dλ_max_last5 [N]",
                                           "lap 1 dx_max [px]", "last lap dx_max [px]",
                                           "lap 1 dλ_max [N]",  "last lap dλ_max [N]"};
  std::vector<std::vector<std::string>> rows;
  for (const LawRun& run : runs) rows.push_back(row_of(run));
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    width[c] = columns_of(header[c]);
    for (const auto& row : rows) width[c] = std::max(width[c], columns_of(row[c]));
  }
  // Names left, numbers right, padded so that the table also reads as text.
  const auto line = [&](const std::vector<std::string>& cells) {
    std::string text = "|";
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string pad(width[c] - columns_of(cells[c]), ' ');
      text += " " + (c < 2 ? cells[c] + pad : pad + cells[c]) + " |";
    }
    return text + "\n";
  };
  std::string table = line(header) + "|";
  for (std::size_t c = 0; c < header.size(); ++c) {
    table +=
        c < 2 ? ":" + std::string(width[c] + 1, '-') + "|" : std::string(width[c] + 1, '-') + ":|";
  }
  table += "\n";
  for (const auto& row : rows) table += line(row);
  return table;
}

std::string comparison_json(const std::vector<LawRun>& runs) {
  std::string json = "{";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const LawRun& run = runs[i];
    const bool opens = i == 0 || runs[i - 1].scenario != run.scenario;
    const bool closes = i + 1 == runs.size() || runs[i + 1].scenario != run.scenario;
    if (opens) json += std::string(i == 0 ? "" : ",") + "\n  " + json_string(run.scenario) + ": {";
    std::string object = run.error.empty() ? summary_json(run.summary, 0.0)
                                           : "{\n  \"error\": " + json_string(run.error) + "\n}\n";
    object.pop_back();  // its final line break
    // Nested two levels deeper than summary_json writes it.
    std::string indented;
    for (const char c : object) indented += c == '\n' ? std::string("\n    ") : std::string(1, c);
    json +=
        std::string(opens ? "" : ",") + "\n    " + json_string(law_name(run.law)) + ": " + indented;
    if (closes) json += "\n  }";
  }
  return json + "\n}\n";
}

}  // namespace vforce::sim
