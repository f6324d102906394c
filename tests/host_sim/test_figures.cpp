// write_figures on small synthetic run folders: the PNGs gnuplot draws, the script it is given, and
// every way it can fail (missing files and columns, paths with spaces and quotes, no gnuplot).
#include "vforce/sim/figures.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "vforce/sim/sim_run.hpp"

namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
  return fields;
}

struct Synthetic {
  int rows = 400;  // 0.4 s at 1 ms
  double force_sensor_bias_n = 0.0;
  std::string drop_column;  // write the header and rows without this column
};

// A run folder as vforce-sim writes it: the full time-series header, rows of a tool that follows
// x_d with a small error and a force that chatters ±0.5 N about λ_d, and a long image path.
void write_run(const fs::path& dir, const Synthetic& options = {}) {
  fs::create_directories(dir);
  const std::vector<std::string> header = split(vforce::sim::timeseries_header());
  std::ofstream ts(dir / "timeseries.csv");
  std::string header_line;
  for (const std::string& name : header) {
    if (name == options.drop_column) continue;
    header_line += (header_line.empty() ? "" : ",") + name;
  }
  ts << header_line << "\n";
  for (int k = 0; k < options.rows; ++k) {
    const double t = 0.001 * k;
    std::map<std::string, double> v;
    v["t_s"] = t;
    v["xd_u_px"] = 520.0 + 5.0 * t;
    v["xd_v_px"] = 199.0 - 10.0 * t;
    v["dx_u_px"] = 0.3 * std::sin(20.0 * t);
    v["dx_v_px"] = -0.5 * std::cos(20.0 * t);
    v["u_px"] = v["xd_u_px"] + v["dx_u_px"];
    v["v_px"] = v["xd_v_px"] + v["dx_v_px"];
    v["frame_counter"] = k + 1;
    v["visible"] = 1.0;
    v["in_contact"] = 1.0;
    v["lambda_d_n"] = 20.0 + 5.0 * std::sin(2.0 * t);
    v["lambda_n"] = v["lambda_d_n"] + (k % 2 == 0 ? 0.5 : -0.5);
    v["lambda_meas_n"] = v["lambda_n"] + options.force_sensor_bias_n;
    std::string row;
    for (const std::string& name : header) {
      if (name == options.drop_column) continue;
      row += (row.empty() ? "" : ",") + std::to_string(v.count(name) != 0 ? v[name] : 0.0);
    }
    ts << row << "\n";
  }
  // Much longer than the 2 x 4 px the tool covers, as the real path is.
  std::ofstream path(dir / "image_path.csv");
  path << "u_px,v_px\n";
  for (int i = 0; i <= 300; ++i) {
    const double u = 300.0 + i;
    path << u << "," << 199.0 - 2.0 * (u - 520.0) + 3.0 * std::sin(0.05 * u) << "\n";
  }
}

struct PngInfo {
  bool signature_ok = false;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uintmax_t bytes = 0;
};

// The 8-byte PNG signature, then the first chunk, which must be IHDR: width and height big-endian.
PngInfo png_info(const fs::path& path) {
  const std::string data = read_file(path);
  PngInfo info;
  info.bytes = data.size();
  constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (data.size() < 24) return info;
  info.signature_ok =
      std::equal(kSignature.begin(), kSignature.end(), data.begin(),
                 [](unsigned char a, char b) { return a == static_cast<unsigned char>(b); }) &&
      data.compare(12, 4, "IHDR") == 0;
  const auto be32 = [&](std::size_t at) {
    std::uint32_t value = 0;
    for (std::size_t i = 0; i < 4; ++i)
      value = (value << 8) | static_cast<unsigned char>(data[at + i]);
    return value;
  };
  info.width = be32(16);
  info.height = be32(20);
  return info;
}

class Figures : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("vforce_figures_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  fs::path dir_;
};

void expect_three_pngs(const fs::path& run, const vforce::sim::FigureResult& result) {
  ASSERT_EQ(result.error, "");
  ASSERT_EQ(result.written.size(), 3U);
  for (const char* name : {"fig2_image_path.png", "fig3_image_error.png", "fig4_force.png"}) {
    const fs::path png = run / name;
    EXPECT_NE(std::find(result.written.begin(), result.written.end(), png.string()),
              result.written.end())
        << name;
    const PngInfo info = png_info(png);
    EXPECT_TRUE(info.signature_ok) << name;
    EXPECT_EQ(info.width, 1000U) << name;
    EXPECT_EQ(info.height, 700U) << name;
    // A blank 1000x700 PNG is about 3 KB; axes, text and curves make tens of KB.
    EXPECT_GT(info.bytes, 15U * 1024U) << name;
  }
}

TEST_F(Figures, WritesThreeValidPngsAndTheScript) {
  const fs::path run = dir_ / "run";
  write_run(run);
  const vforce::sim::FigureResult result = vforce::sim::write_figures(run.string(), "synthetic");
  expect_three_pngs(run, result);
  const std::string gp = read_file(run / "figures.gp");
  EXPECT_NE(gp.find("'synthetic'"), std::string::npos);
  EXPECT_NE(gp.find("set multiplot"), std::string::npos);  // fig. 4 has its zoomed panels
}

TEST_F(Figures, ScriptNamesFilesRelativeToTheRunFolder) {
  const fs::path run = dir_ / "run";
  write_run(run);
  ASSERT_EQ(vforce::sim::write_figures(run.string(), "synthetic").error, "");
  const std::string gp = read_file(run / "figures.gp");
  EXPECT_EQ(gp.find(dir_.string()), std::string::npos)
      << "the folder can be moved and the script rerun";
  EXPECT_NE(gp.find("'timeseries.csv'"), std::string::npos);
  EXPECT_NE(gp.find("'image_path.csv'"), std::string::npos);
}

TEST_F(Figures, RunFolderWithSpacesAndQuotes) {
  const fs::path run = dir_ / "my run's folder (1) $HOME `true`";
  write_run(run);
  // A title that gnuplot would run as a command if it were not quoted right.
  const std::string title = "it's a \"test\"\nrun `touch " + (dir_ / "ran").string() + "`";
  const vforce::sim::FigureResult result = vforce::sim::write_figures(run.string(), title);
  expect_three_pngs(run, result);
  // The title stays one gnuplot string: the quote doubled, the line break gone.
  EXPECT_NE(read_file(run / "figures.gp").find("run = 'it''s a \"test\" run `touch "),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "ran"));
}

TEST_F(Figures, ImagePlotZoomsOnTheToolNotTheWholePath) {
  const fs::path run = dir_ / "run";
  write_run(run);
  ASSERT_EQ(vforce::sim::write_figures(run.string(), "synthetic").error, "");
  const std::string gp = read_file(run / "figures.gp");
  // The first ranges set are fig. 2's: u ⊃ [519.7, 522.3] and v ⊃ [194.5, 199.5], reversed.
  double u_lo = 0, u_hi = 0, v_hi = 0, v_lo = 0;
  ASSERT_EQ(std::sscanf(gp.c_str() + gp.find("set xrange ["), "set xrange [%lf:%lf]", &u_lo, &u_hi),
            2);
  ASSERT_EQ(std::sscanf(gp.c_str() + gp.find("set yrange ["), "set yrange [%lf:%lf]", &v_hi, &v_lo),
            2);
  EXPECT_LT(u_lo, 519.7);
  EXPECT_GT(u_hi, 522.3);
  EXPECT_LT(v_lo, 194.5);
  EXPECT_GT(v_hi, 199.5);  // v down: the larger v is the bottom, written first
  EXPECT_LT(u_hi - u_lo, 60.0) << "the path spans 300 px in u";
  EXPECT_LT(v_hi - v_lo, 60.0);
}

TEST_F(Figures, MeasuredForceIsDrawnOnlyWhenItDiffersFromTheTruth) {
  const fs::path exact = dir_ / "exact";
  const fs::path biased = dir_ / "biased";
  write_run(exact);
  Synthetic with_bias;
  with_bias.force_sensor_bias_n = 0.3;
  write_run(biased, with_bias);
  ASSERT_EQ(vforce::sim::write_figures(exact.string(), "exact").error, "");
  ASSERT_EQ(vforce::sim::write_figures(biased.string(), "biased").error, "");
  EXPECT_EQ(read_file(exact / "figures.gp").find("'lambda_meas_n'"), std::string::npos);
  EXPECT_NE(read_file(biased / "figures.gp").find("'lambda_meas_n'"), std::string::npos);
}

TEST_F(Figures, MissingTimeseriesIsAnErrorNamingTheFile) {
  const fs::path run = dir_ / "run";
  write_run(run);
  fs::remove(run / "timeseries.csv");
  const vforce::sim::FigureResult result = vforce::sim::write_figures(run.string(), "synthetic");
  EXPECT_NE(result.error.find((run / "timeseries.csv").string()), std::string::npos)
      << result.error;
  EXPECT_TRUE(result.written.empty());
  EXPECT_FALSE(fs::exists(run / "fig2_image_path.png"));
}

TEST_F(Figures, MissingImagePathIsAnErrorNamingTheFile) {
  const fs::path run = dir_ / "run";
  write_run(run);
  fs::remove(run / "image_path.csv");
  const vforce::sim::FigureResult result = vforce::sim::write_figures(run.string(), "synthetic");
  EXPECT_NE(result.error.find("image_path.csv"), std::string::npos) << result.error;
  EXPECT_TRUE(result.written.empty());
}

TEST_F(Figures, MissingColumnIsAnErrorNamingIt) {
  const fs::path run = dir_ / "run";
  Synthetic without;
  without.drop_column = "lambda_d_n";
  write_run(run, without);
  const vforce::sim::FigureResult result = vforce::sim::write_figures(run.string(), "synthetic");
  EXPECT_NE(result.error.find("no column lambda_d_n"), std::string::npos) << result.error;
}

TEST_F(Figures, HeaderOnlyTimeseriesIsAnError) {
  const fs::path run = dir_ / "run";
  Synthetic header_only;
  header_only.rows = 0;
  write_run(run, header_only);
  const vforce::sim::FigureResult result = vforce::sim::write_figures(run.string(), "synthetic");
  EXPECT_NE(result.error.find("no rows"), std::string::npos) << result.error;
}

TEST_F(Figures, GnuplotNotFoundIsAnErrorAndTheScriptIsKept) {
  const fs::path run = dir_ / "run";
  write_run(run);
  for (const std::string& command :
       std::vector<std::string>{"vforce-no-such-gnuplot", (dir_ / "no" / "gnuplot").string()}) {
    const vforce::sim::FigureResult result =
        vforce::sim::write_figures(run.string(), "synthetic", command);
    EXPECT_EQ(result.error, "gnuplot not found: install gnuplot-nox (toolchain/deps.sh does)")
        << command;
    EXPECT_TRUE(result.written.empty());
  }
  EXPECT_TRUE(fs::exists(run / "figures.gp")) << "to be run by hand once gnuplot is installed";
}

TEST_F(Figures, GnuplotFailureReportsItsExitStatusAndOutput) {
  const fs::path run = dir_ / "run";
  write_run(run);
  ASSERT_EQ(vforce::sim::write_figures(run.string(), "synthetic").error,
            "");  // figures of an older run
  // A stand-in gnuplot that fails the way a bad script would.
  const fs::path fake = dir_ / "fake gnuplot";
  std::ofstream(fake) << "#!/bin/sh\necho \"line 7: undefined variable\" >&2\nexit 3\n";
  fs::permissions(fake, fs::perms::owner_all);
  const vforce::sim::FigureResult result =
      vforce::sim::write_figures(run.string(), "synthetic", fake.string());
  EXPECT_NE(result.error.find("exit status 3"), std::string::npos) << result.error;
  EXPECT_NE(result.error.find("line 7: undefined variable"), std::string::npos) << result.error;
  EXPECT_TRUE(result.written.empty());
  EXPECT_FALSE(fs::exists(run / "fig4_force.png"))
      << "an older figure must not pass for this run's";
}

}  // namespace
