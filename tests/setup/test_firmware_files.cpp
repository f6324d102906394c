// The files vforce-config writes for vforce-fw, read by an independent reader (Python's struct and
// zlib, from the documented layout alone: tests/setup/decode_task_file.py): every value of the
// task file is the scenario's, bit for bit, and the CRC-32 is zlib's. And what the set-up refuses
// before a file is written.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "vforce/app/task_config_file.hpp"
#include "vforce/setup/controller_setup.hpp"
#include "vforce/setup/firmware_files.hpp"
#include "vforce/setup/scenario.hpp"

namespace vforce::setup {
namespace {

namespace fs = std::filesystem;

Scenario bundled(const std::string& name) {
  const ScenarioLoad load = load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/" + name + ".yaml");
  EXPECT_TRUE(load.scenario.has_value()) << load.error;
  return *load.scenario;
}

// A path as a camera sees the surface: u strictly increasing over 430 … 660 px (every bundled
// task's x_d stays inside), smooth v.
std::vector<Eigen::Vector2d> some_path(std::size_t points) {
  std::vector<Eigen::Vector2d> path;
  const double step_px = points > 1 ? 230.0 / static_cast<double>(points - 1) : 0.0;
  for (std::size_t i = 0; i < points; ++i) {
    const double u = 430.0 + step_px * static_cast<double>(i);
    path.emplace_back(u, 300.0 + 20.0 * std::sin(0.01 * u));
  }
  return path;
}

// The reader's lines; its exit status must say whether the file is good.
std::vector<std::string> decode_independently(const std::vector<std::uint8_t>& file, bool good = true) {
  const fs::path dir = fs::temp_directory_path() / ("vforce-firmware-files-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string error;
  EXPECT_TRUE(write_binary_file((dir / "task.bin").string(), file, error)) << error;
  const std::string command = "python3 " + std::string(VFORCE_TESTS_DIR) + "/setup/decode_task_file.py " +
                              (dir / "task.bin").string() + " > " + (dir / "decoded.txt").string() + " 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, good ? 0 : 1);
  std::ifstream in(dir / "decoded.txt");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  fs::remove_all(dir);
  return lines;
}

TEST(FirmwareFiles, AnIndependentReaderFindsEveryValueOfTheScenario) {
  for (const char* name : {"paper", "paper-robust", "laps"}) {
    SCOPED_TRACE(name);
    const Scenario scenario = bundled(name);
    const std::vector<Eigen::Vector2d> path = some_path(250);
    const FirmwareFiles files = firmware_files_for(scenario, path);
    ASSERT_EQ(files.error, "");
    const std::vector<std::string> lines = decode_independently(files.task_file);
    ASSERT_FALSE(lines.empty());
    ASSERT_EQ(lines[0].rfind("header 1 2 2 ", 0), 0u) << lines[0];

    const auto expected = std::make_unique<app::TaskConfig>();
    task_config_from(scenario, path, *expected);
    std::size_t line = 1;
    app::visit_task_config_fields(*expected, *expected, [&](const char* group, const char* key, const auto& field, const auto&) {
      using Field = std::remove_cvref_t<decltype(field)>;
      using Element = app::task_file_detail::ElementOf<Field>;
      for (std::size_t i = 0; i < app::task_file_detail::count_of<Field>(); ++i, ++line) {
        ASSERT_LT(line, lines.size());
        std::istringstream text(lines[line]);
        std::string tag, real_text;
        long long integer = 0;
        text >> tag >> real_text >> integer;
        ASSERT_EQ(tag, "value") << lines[line];
        const Element value = app::task_file_detail::element(field, i);
        if constexpr (std::is_floating_point_v<Element>) {
          EXPECT_EQ(std::bit_cast<std::uint64_t>(std::strtod(real_text.c_str(), nullptr)),
                    std::bit_cast<std::uint64_t>(static_cast<double>(value)))
              << group << "." << key << " = " << value << ", read " << real_text;
        } else {
          EXPECT_EQ(integer, static_cast<long long>(value)) << group << "." << key;
        }
      }
    });
    ASSERT_EQ(lines.size(), line + path.size());
    for (std::size_t p = 0; p < path.size(); ++p) {
      std::istringstream text(lines[line + p]);
      std::string tag, u, v;
      text >> tag >> u >> v;
      EXPECT_EQ(std::strtod(u.c_str(), nullptr), path[p](0));
      EXPECT_EQ(std::strtod(v.c_str(), nullptr), path[p](1));
    }
  }
}

TEST(FirmwareFiles, TheIndependentReaderRefusesACorruptedFile) {
  FirmwareFiles files = firmware_files_for(bundled("paper-robust"), some_path(100));
  ASSERT_EQ(files.error, "");
  files.task_file[40] ^= 0x04;
  const std::vector<std::string> lines = decode_independently(files.task_file, false);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "CRC-32 mismatch");
}

TEST(FirmwareFiles, WhatTheFirmwareWouldRefuseIsNotWritten) {
  const Scenario scenario = bundled("paper-robust");
  EXPECT_NE(firmware_files_for(scenario, some_path(1025)).error.find("at most 1024"), std::string::npos);
  EXPECT_NE(firmware_files_for(scenario, some_path(1)).error, "");
  Scenario pulls = scenario;
  pulls.task.lambda_d_amplitude_n = pulls.task.lambda_d_offset_n + 1.0;
  EXPECT_NE(firmware_files_for(pulls, some_path(100)).error.find("task.lambda_d_*"), std::string::npos);
  Scenario hold = scenario;
  hold.controller.kind = ControllerKind::kHoldPd;
  EXPECT_NE(firmware_files_for(hold, some_path(100)).error.find("controller.kind"), std::string::npos);
}

}  // namespace
}  // namespace vforce::setup
