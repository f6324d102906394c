// The task file (app/task_config_file.hpp) and the task set up from it (app/configured_task.hpp):
// every value survives the bytes bit for bit; each kind of bad file is refused with its own status
// (and, for a bad value, the field's name) and leaves the configuration as it was; a value the
// decoder cannot judge (a gain, an enumeration's number) is refused by the set-up, naming it.
// Core only: runs on every target. (vforce-config's files against an independent reader:
// tests/host_sim/test_firmware_files.cpp.)
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "vforce/app/configured_task.hpp"
#include "vforce/app/task_config_file.hpp"
#include "vforce/control/blob_codec.hpp"
#include "vforce/control/weight_blob.hpp"

namespace vforce::app {
namespace {

namespace codec = control::blob_codec;

std::unique_ptr<TaskConfig> sample_config(std::uint32_t points = 12) {
  auto c = std::make_unique<TaskConfig>();
  c->controller.rbf_grid = {8, 5};
  c->controller.rbf_lower_rad = Eigen::Vector2d(-0.25, 1.25);
  c->controller.rbf_upper_rad = Eigen::Vector2d(1.25, 2.75);
  c->controller.leakage_target = control::LeakageTarget::kInitial;
  c->controller.update_direction = control::UpdateDirection::kMotion;
  c->controller.switching = control::SwitchingMode::kBoundaryLayer;
  c->controller.rotation = control::RotationMode::kSmoothed;
  c->controller.feature_max_age_ns = 123'456'789;
  c->controller.alpha = 0.1 + 0.2;  // not a short decimal: must survive bit for bit
  c->scalar = ControllerScalar::kFloat;
  c->task.control_period_s = 1e-3;
  c->duration_s = 10.0;
  c->task.u_start_px = 520.0;
  c->task.u_rate_px_s = 5.0;
  c->task.lambda_d_offset_n = 5.0;
  c->task.lambda_d_amplitude_n = 1.0;
  c->task.lambda_d_omega_rad_s = 1.0;
  c->task.link1_length_m = 1.0;
  c->task.link2_length_m = 0.8;
  c->task.surface_a_1_m = 0.5;
  c->task.surface_b_rad = -0.1;
  c->task.limits = {250.0, {800.0, 600.0}, 7.5};
  c->supervision.image_error_limit_px = 12.5;
  c->supervision.force_error_limit_n = 3.25;
  c->supervision.error_limit_ticks = 321;
  c->path_points = points;
  for (std::uint32_t i = 0; i < points; ++i) {
    c->path_px[i] = Eigen::Vector2d(500.0 + 10.0 * i, 240.0 + std::sin(0.1 * i));
  }
  return c;
}

std::vector<std::uint8_t> encode(const TaskConfig& c) {
  std::vector<std::uint8_t> bytes(task_file_max_size(c));
  bytes.resize(encode_task_file(c, bytes.data(), bytes.size()));
  return bytes;
}

void fix_crc(std::vector<std::uint8_t>& bytes) {
  codec::write_u32(bytes.data() + bytes.size() - 4, control::crc32_ieee(bytes.data(), bytes.size() - 4));
}

// A weight blob of zero weights (within every bound), laid out as weight_blob.hpp describes.
std::vector<std::uint8_t> zero_weight_blob() {
  constexpr std::size_t kCount = control::weight_blob_value_count<kPaperJoints, kPaperFeatures, kPaperNeurons>();
  std::vector<std::uint8_t> blob(control::weight_blob_size<kPaperJoints, kPaperFeatures, kPaperNeurons>(), 0);
  std::memcpy(blob.data(), control::kWeightBlobMagic.data(), 4);
  codec::write_u16(blob.data() + control::kWeightBlobVersionOffset, control::kWeightBlobFormatVersion);
  codec::write_u16(blob.data() + control::kWeightBlobScalarOffset, control::kWeightBlobScalarFloat64);
  codec::write_u16(blob.data() + control::kWeightBlobJointsOffset, kPaperJoints);
  codec::write_u16(blob.data() + control::kWeightBlobFeaturesOffset, kPaperFeatures);
  codec::write_u16(blob.data() + control::kWeightBlobNeuronsOffset, kPaperNeurons);
  codec::write_u32(blob.data() + control::kWeightBlobRegressorOffset,
                   static_cast<std::uint32_t>(control::dynamics_regressor_size(kPaperJoints, kPaperNeurons)));
  codec::write_u32(blob.data() + control::kWeightBlobCountOffset, static_cast<std::uint32_t>(kCount));
  fix_crc(blob);
  return blob;
}

// Every value of a and b, bit for bit.
void expect_identical(const TaskConfig& a, const TaskConfig& b) {
  visit_task_config_fields(a, b, [](const char* group, const char* key, const auto& x, const auto& y) {
    using Field = std::remove_cvref_t<decltype(x)>;
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<Field>, Field>) {
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        EXPECT_EQ(std::bit_cast<std::uint64_t>(x(i)), std::bit_cast<std::uint64_t>(y(i))) << group << "." << key;
      }
    } else if constexpr (std::is_floating_point_v<Field>) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(x), std::bit_cast<std::uint64_t>(y)) << group << "." << key;
    } else {
      EXPECT_TRUE(x == y) << group << "." << key;
    }
  });
  ASSERT_EQ(a.path_points, b.path_points);
  for (std::uint32_t i = 0; i < a.path_points; ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.path_px[i](0)), std::bit_cast<std::uint64_t>(b.path_px[i](0)));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.path_px[i](1)), std::bit_cast<std::uint64_t>(b.path_px[i](1)));
  }
}

TEST(TaskConfigFile, EveryValueSurvivesBitForBit) {
  const auto config = sample_config();
  const std::vector<std::uint8_t> bytes = encode(*config);
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes.size(), task_file_size(task_file_detail::layout_of(*config).values, 12));
  auto decoded = std::make_unique<TaskConfig>();
  const TaskFileCheck check = decode_task_file(bytes.data(), bytes.size(), *decoded);
  ASSERT_TRUE(check.ok()) << to_string(check.status);
  expect_identical(*config, *decoded);
}

TEST(TaskConfigFile, TheHeaderIsAsDocumented) {
  const std::vector<std::uint8_t> bytes = encode(*sample_config());
  EXPECT_EQ(std::memcmp(bytes.data(), "VFTC", 4), 0);
  EXPECT_EQ(codec::read_u16(bytes.data() + 4), 1);
  EXPECT_EQ(codec::read_u16(bytes.data() + 6), 2);
  EXPECT_EQ(codec::read_u16(bytes.data() + 8), 2);
  EXPECT_EQ(codec::read_u32(bytes.data() + 18), 12u);
  // The first value is controller.alpha as binary64; the last 16 bytes before the CRC the last point.
  EXPECT_EQ(std::bit_cast<double>(codec::read_u64(bytes.data() + kTaskFileHeaderSize)), 0.1 + 0.2);
  EXPECT_EQ(std::bit_cast<double>(codec::read_u64(bytes.data() + bytes.size() - 20)), sample_config()->path_px[11](0));
  EXPECT_EQ(std::bit_cast<double>(codec::read_u64(bytes.data() + bytes.size() - 12)), sample_config()->path_px[11](1));
  EXPECT_EQ(codec::read_u32(bytes.data() + bytes.size() - 4), control::crc32_ieee(bytes.data(), bytes.size() - 4));
}

TEST(TaskConfigFile, EachBadFileHasItsStatusAndLeavesTheConfigurationAlone) {
  const auto config = sample_config();
  const std::vector<std::uint8_t> good = encode(*config);
  const auto bad = [&](auto&& change) {
    std::vector<std::uint8_t> bytes = good;
    change(bytes);
    auto out = sample_config(3);
    const TaskFileCheck check = decode_task_file(bytes.data(), bytes.size(), *out);
    EXPECT_EQ(out->path_points, 3u) << "written on error";
    return check;
  };
  EXPECT_EQ(decode_task_file(nullptr, 0, *sample_config()).status, TaskFileStatus::kTooShort);
  EXPECT_EQ(bad([](auto& b) { b.resize(10); }).status, TaskFileStatus::kTooShort);
  EXPECT_EQ(bad([](auto& b) { b.pop_back(); }).status, TaskFileStatus::kTooShort);
  EXPECT_EQ(bad([](auto& b) { b.push_back(0); }).status, TaskFileStatus::kSizeMismatch);
  EXPECT_EQ(bad([](auto& b) { b[0] = 'X'; }).status, TaskFileStatus::kBadMagic);
  EXPECT_EQ(bad([](auto& b) { b[4] = 2; }).status, TaskFileStatus::kUnsupportedVersion);
  EXPECT_EQ(bad([](auto& b) { b[6] = 3; }).status, TaskFileStatus::kLayoutMismatch);
  EXPECT_EQ(bad([](auto& b) { b[10] ^= 1; }).status, TaskFileStatus::kLayoutMismatch);  // another field list
  EXPECT_EQ(bad([](auto& b) { b[14] ^= 1; }).status, TaskFileStatus::kLayoutMismatch);
  EXPECT_EQ(bad([](auto& b) { codec::write_u32(b.data() + 18, 1); }).status, TaskFileStatus::kBadPathPoints);
  EXPECT_EQ(bad([](auto& b) { codec::write_u32(b.data() + 18, 1025); }).status, TaskFileStatus::kBadPathPoints);
  EXPECT_EQ(bad([](auto& b) { b[b.size() / 2] ^= 0x80; }).status, TaskFileStatus::kBadChecksum);

  const TaskFileCheck nan = bad([](auto& b) {
    codec::write_u64(b.data() + kTaskFileHeaderSize, std::bit_cast<std::uint64_t>(std::numeric_limits<double>::quiet_NaN()));
    fix_crc(b);
  });
  EXPECT_EQ(nan.status, TaskFileStatus::kNonFinite);
  EXPECT_STREQ(nan.group, "controller");
  EXPECT_STREQ(nan.key, "alpha");
  const TaskFileCheck inf_path = bad([](auto& b) {
    codec::write_u64(b.data() + b.size() - 12, std::bit_cast<std::uint64_t>(std::numeric_limits<double>::infinity()));
    fix_crc(b);
  });
  EXPECT_EQ(inf_path.status, TaskFileStatus::kNonFinite);
  EXPECT_STREQ(inf_path.group, "path");
}

// The byte offset of a field's first value, by walking the field list as the format does.
std::size_t offset_of(const char* wanted) {
  const auto config = sample_config();
  std::size_t offset = kTaskFileHeaderSize;
  std::size_t found = 0;
  visit_task_config_fields(*config, *config, [&](const char*, const char* key, const auto& field, const auto&) {
    if (found == 0 && std::strcmp(key, wanted) == 0) found = offset;
    offset += 8 * task_file_detail::count_of<std::remove_cvref_t<decltype(field)>>();
  });
  return found;
}

TEST(TaskConfigFile, IntegersOutsideTheirFieldAndUnknownScalarCodesAreNamed) {
  const std::vector<std::uint8_t> good = encode(*sample_config());
  const auto with_value = [&](const char* key, std::int64_t value) {
    std::vector<std::uint8_t> bytes = good;
    codec::write_u64(bytes.data() + offset_of(key), static_cast<std::uint64_t>(value));
    fix_crc(bytes);
    auto out = sample_config();
    return decode_task_file(bytes.data(), bytes.size(), *out);
  };
  for (const auto& [key, value] : {std::pair{"rotation", std::int64_t{256}}, std::pair{"rotation", std::int64_t{-1}},
                                   std::pair{"rbf_grid", std::int64_t{1} << 32}, std::pair{"scalar", std::int64_t{4}},
                                   std::pair{"scalar", std::int64_t{0}}}) {
    const TaskFileCheck check = with_value(key, value);
    EXPECT_EQ(check.status, TaskFileStatus::kOutOfRange) << key << " = " << value;
    EXPECT_STREQ(check.key, key);
  }
  EXPECT_TRUE(with_value("scalar", 1).ok());
  EXPECT_TRUE(with_value("scalar", 3).ok());  // fixed point
}

TEST(ConfiguredTask, SetsTheTaskUpFromTheDecodedFileAndTheWeightBlob) {
  const std::vector<std::uint8_t> file = encode(*sample_config());
  auto decoded = std::make_unique<TaskConfig>();
  ASSERT_TRUE(decode_task_file(file.data(), file.size(), *decoded).ok());
  const std::vector<std::uint8_t> blob = zero_weight_blob();
  auto task = std::make_unique<ConfiguredTask<float>>();
  const ConfiguredTaskStatus status = task->init(*decoded, blob.data(), blob.size());
  EXPECT_TRUE(status.ok()) << static_cast<int>(status.setup) << " " << control::weight_blob_status_name(status.weights);
  // Rounded to the task's scalar as configured.
  EXPECT_EQ(task->task().controller().config().alpha, static_cast<float>(0.1 + 0.2));
}

TEST(ConfiguredTask, RefusesWhatTheFileCannotJudgeNamingIt) {
  const std::vector<std::uint8_t> blob = zero_weight_blob();
  const auto init = [&](auto&& change) {
    auto config = sample_config();
    change(*config);
    auto task = std::make_unique<ConfiguredTask<double>>();
    const ConfiguredTaskStatus status = task->init(*config, blob.data(), blob.size());
    return std::pair{status, std::string(status.setup == SetupStatus::kInvalidConfig ? task->task().controller().config_check().key : "")};
  };
  EXPECT_EQ(init([](TaskConfig& c) { c.controller.alpha = -1.0; }).second, "alpha");
  EXPECT_EQ(init([](TaskConfig& c) { c.controller.leakage_target = static_cast<control::LeakageTarget>(7); }).second,
            "leakage_target");
  EXPECT_EQ(init([](TaskConfig& c) { c.controller.rotation = static_cast<control::RotationMode>(9); }).second, "rotation");
  EXPECT_EQ(init([](TaskConfig& c) { c.path_points = kImagePathCapacity + 1; }).first.setup, SetupStatus::kBadPath);
  EXPECT_EQ(init([](TaskConfig& c) { c.path_px[5](0) = c.path_px[4](0); }).first.setup, SetupStatus::kBadPath);
  EXPECT_EQ(init([](TaskConfig& c) { c.task.lambda_d_amplitude_n = 9.0; }).first.setup, SetupStatus::kBadForceProfile);
  EXPECT_EQ(init([](TaskConfig& c) { c.task.control_period_s = 0.0; }).first.setup, SetupStatus::kBadPeriod);

  std::vector<std::uint8_t> corrupted = blob;
  corrupted[40] ^= 1;
  auto task = std::make_unique<ConfiguredTask<double>>();
  const ConfiguredTaskStatus status = task->init(*sample_config(), corrupted.data(), corrupted.size());
  EXPECT_EQ(status.weights, control::WeightBlobStatus::kBadChecksum);
  EXPECT_FALSE(status.ok());
}

}  // namespace
}  // namespace vforce::app
