#include "vforce/sim/sweep.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string_view>
#include <utility>

namespace vforce::sim {

namespace {

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;
constexpr std::uint64_t kValuesPerDraw = 8;

// Output n (0-based) of the SplitMix64 stream seeded with seed: the generator's state after n + 1
// steps is seed + (n + 1)·golden, so any output is reached without stepping through the others.
// The same stream as GaussianNoise's underlying generator.
std::uint64_t splitmix64_at(std::uint64_t seed, std::uint64_t n) {
  std::uint64_t z = seed + (n + 1) * kGolden;  // unsigned: wraps modulo 2^64 by definition
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Uniform in [−1, 1): the top 53 bits, exactly.
double uniform_pm1(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-52 - 1.0; }

std::string check_options(const SweepOptions& o) {
  if (o.draws == 0) return "sweep: draws must be at least 1";
  if (!std::isfinite(o.spread) || o.spread < 0.0 || o.spread >= 1.0) return "sweep: spread must lie in [0, 1)";
  if (!std::isfinite(o.dx_bound_px) || o.dx_bound_px < 0.0) return "sweep: dx_bound_px must be finite and >= 0";
  if (!std::isfinite(o.dlambda_bound_n) || o.dlambda_bound_n < 0.0) {
    return "sweep: dlambda_bound_n must be finite and >= 0";
  }
  return "";
}

void append_number(std::string& out, double value) {
  std::array<char, 40> buffer{};
  const auto r = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), r.ptr);
}

void append_number(std::string& out, std::uint64_t value) {
  std::array<char, 24> buffer{};
  const auto r = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), r.ptr);
}

// RFC 4180: quoted (inner quotes doubled) when it holds a comma, a quote or a line break.
void append_text(std::string& out, std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    out.append(text);
    return;
  }
  out.push_back('"');
  for (const char c : text) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
}

// Why a draw that ran failed, for the table ("" when it succeeded).
std::string failure_reason(const SweepDraw& d, const SweepOptions& o) {
  if (!d.error.empty()) return "error: " + d.error;
  const RunSummary& s = d.summary;
  std::string why;
  const auto add = [&why](const char* text) {
    if (!why.empty()) why += ", ";
    why += text;
  };
  if (s.diverged) add("diverged");
  if (!(s.dx_max_last5_px <= o.dx_bound_px)) add("dx over bound");
  if (!(s.dlambda_max_last5_n <= o.dlambda_bound_n)) add("dlambda over bound");
  if (!(s.lambda_min_after_0_5s_n > 0.0)) add("lambda <= 0 after 0.5 s");
  if (s.faulted_ticks != 0) add("faulted ticks");
  return why;
}

}  // namespace

bool sweep_success(const RunSummary& s, const SweepOptions& o) {
  // Written so that a NaN anywhere fails.
  return !s.diverged && s.dx_max_last5_px <= o.dx_bound_px && s.dlambda_max_last5_n <= o.dlambda_bound_n &&
         s.lambda_min_after_0_5s_n > 0.0 && s.faulted_ticks == 0;
}

SweepDraw sweep_draw(const setup::Scenario& base, std::uint64_t seed, double spread, std::uint32_t k) {
  const std::uint64_t first = static_cast<std::uint64_t>(k) * kValuesPerDraw;
  const auto scaled = [&](double nominal, std::uint64_t i) {
    return nominal * (1.0 + spread * uniform_pm1(splitmix64_at(seed, first + i)));
  };
  const model::RigParams& n = base.nominal;
  SweepDraw d;
  d.draw = k;
  d.l1_m = scaled(n.arm.link1_length_m, 0);
  d.l2_m = scaled(n.arm.link2_length_m, 1);
  d.m1_kg = scaled(n.arm.link1_mass_kg, 2);
  d.m2_kg = scaled(n.arm.link2_mass_kg, 3);
  d.a_1_m = scaled(n.surface.a_1_m, 4);
  d.b_rad = scaled(n.surface.b_rad, 5);
  d.focal_m = scaled(n.camera.focal_length_m, 6);
  d.theta_c_rad = scaled(n.camera.rotation_rad, 7);
  return d;
}

setup::Scenario sweep_scenario(const setup::Scenario& base, const SweepDraw& d) {
  setup::Scenario s = base;
  s.name = base.name + "-draw" + std::to_string(d.draw);
  s.truth.arm.link1_length_m = d.l1_m;
  s.truth.arm.link2_length_m = d.l2_m;
  s.truth.arm.link1_mass_kg = d.m1_kg;
  s.truth.arm.link2_mass_kg = d.m2_kg;
  s.truth.surface.a_1_m = d.a_1_m;
  s.truth.surface.b_rad = d.b_rad;
  s.truth.camera.focal_length_m = d.focal_m;
  s.truth.camera.rotation_rad = d.theta_c_rad;
  return s;
}

SweepDraw run_sweep_draw(const setup::Scenario& base, const SweepOptions& options, std::uint32_t k) {
  SweepDraw d = sweep_draw(base, options.seed, options.spread, k);
  const RunResult run = run_scenario(sweep_scenario(base, d), RunOptions{});
  d.error = run.error;
  if (d.error.empty()) {
    d.summary = run.summary;
    d.success = sweep_success(d.summary, options);
  }
  return d;
}

std::string sweep_csv_header() {
  return "draw,l1_m,l2_m,m1_kg,m2_kg,a_1_m,b_rad,focal_m,theta_c_rad,dx_max_last5_px,dx_rms_px,"
         "dlambda_max_last5_n,dlambda_rms_last5_n,lambda_min_after_0_5s_n,diverged,faulted_ticks,success,"
         "error";
}

std::string sweep_csv_row(const SweepDraw& d) {
  std::string line;
  append_number(line, static_cast<std::uint64_t>(d.draw));
  for (const double v : {d.l1_m, d.l2_m, d.m1_kg, d.m2_kg, d.a_1_m, d.b_rad, d.focal_m, d.theta_c_rad}) {
    line.push_back(',');
    append_number(line, v);
  }
  const RunSummary& s = d.summary;
  if (d.error.empty()) {
    for (const double v : {s.dx_max_last5_px, s.dx_rms_px, s.dlambda_max_last5_n, s.dlambda_rms_last5_n,
                           s.lambda_min_after_0_5s_n}) {
      line.push_back(',');
      append_number(line, v);
    }
    line += s.diverged ? ",1," : ",0,";
    append_number(line, s.faulted_ticks);
  } else {
    line += ",,,,,,,";  // the run's seven columns: it did not start
  }
  line += d.success ? ",1," : ",0,";
  append_text(line, d.error);
  return line;
}

SweepResult run_sweep(const setup::Scenario& base, const SweepOptions& options) {
  SweepResult result;
  result.error = check_options(options);
  if (!result.error.empty()) return result;

  std::FILE* csv = nullptr;
  if (!options.csv_path.empty()) {
    // Opened first so that a bad path fails before the runs; rows are flushed as the draws finish.
    csv = std::fopen(options.csv_path.c_str(), "wb");
    if (csv == nullptr) {
      result.error = "cannot write " + options.csv_path;
      return result;
    }
    const std::string header = sweep_csv_header() + "\n";
    std::fwrite(header.data(), 1, header.size(), csv);
  }

  result.draws.reserve(options.draws);
  for (std::uint32_t k = 0; k < options.draws; ++k) {
    SweepDraw d = run_sweep_draw(base, options, k);
    if (d.success) ++result.successes;
    if (csv != nullptr) {
      const std::string line = sweep_csv_row(d) + "\n";
      std::fwrite(line.data(), 1, line.size(), csv);
      std::fflush(csv);
    }
    result.draws.push_back(std::move(d));
  }

  if (csv != nullptr) {
    const bool ok = std::ferror(csv) == 0;
    const bool closed = std::fclose(csv) == 0;
    if (!ok || !closed) result.error = "write failed: " + options.csv_path;
  }
  return result;
}

std::string sweep_summary_text(const SweepResult& result, const SweepOptions& options) {
  std::string out;
  std::array<char, 256> line{};
  const auto put = [&](int n) {
    if (n > 0) out.append(line.data(), std::min(static_cast<std::size_t>(n), line.size() - 1));
  };
  put(std::snprintf(line.data(), line.size(), "%6s  %16s  %20s  %s\n", "draw", "dx_max_last5_px",
                    "dlambda_max_last5_n", "success"));
  const SweepDraw* worst_dx = nullptr;
  const SweepDraw* worst_dlambda = nullptr;
  for (const SweepDraw& d : result.draws) {
    if (!d.error.empty()) {
      put(std::snprintf(line.data(), line.size(), "%6u  %16s  %20s  no (", static_cast<unsigned>(d.draw), "-", "-"));
      out += failure_reason(d, options) + ")\n";
      continue;
    }
    const RunSummary& s = d.summary;
    put(std::snprintf(line.data(), line.size(), "%6u  %16.4f  %20.4f  %s", static_cast<unsigned>(d.draw), s.dx_max_last5_px,
                      s.dlambda_max_last5_n, d.success ? "yes" : "no"));
    out += d.success ? "\n" : " (" + failure_reason(d, options) + ")\n";
    // Comparisons written so that a NaN counts as the worst.
    if (worst_dx == nullptr || !(s.dx_max_last5_px <= worst_dx->summary.dx_max_last5_px)) worst_dx = &d;
    if (worst_dlambda == nullptr || !(s.dlambda_max_last5_n <= worst_dlambda->summary.dlambda_max_last5_n)) {
      worst_dlambda = &d;
    }
  }
  if (worst_dx != nullptr && worst_dlambda != nullptr) {
    put(std::snprintf(line.data(), line.size(), "worst dx_max_last5: %.4f px (draw %u; bound %g)\n",
                      worst_dx->summary.dx_max_last5_px, static_cast<unsigned>(worst_dx->draw), options.dx_bound_px));
    put(std::snprintf(line.data(), line.size(), "worst dlambda_max_last5: %.4f N (draw %u; bound %g)\n",
                      worst_dlambda->summary.dlambda_max_last5_n,
                      static_cast<unsigned>(worst_dlambda->draw), options.dlambda_bound_n));
  } else {
    out += "worst: none (no draw ran)\n";
  }
  const auto n = static_cast<std::uint32_t>(result.draws.size());
  const double percent = n > 0 ? 100.0 * static_cast<double>(result.successes) / static_cast<double>(n) : 0.0;
  put(std::snprintf(line.data(), line.size(), "success rate: %u/%u (%.1f %%)\n",
                    static_cast<unsigned>(result.successes), static_cast<unsigned>(n), percent));
  return out;
}

}  // namespace vforce::sim
