// The weight blob (firmware/include/vforce/control/weight_blob.hpp): its CRC-32, the host encoder
// (vforce/setup/weight_fit.hpp), the firmware loader for double and float, and every loader error.
// Corruptions of the header recompute the CRC, so each one reaches the check it is aimed at.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "vforce/control/network_weights.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/setup/weight_fit.hpp"

namespace vforce::control {
namespace {

using setup::PaperNetworkWeights;
using Status = WeightBlobStatus;
constexpr int kK = setup::kPaperNeurons;
constexpr int kP = dynamics_regressor_size(2, kK);  // 280
constexpr std::size_t kCount = 2 * 2 * kK + 2 * 2 * kK + 2 * kK + 2 * kP;  // 960
constexpr std::size_t kBlobSize = 22 + 8 * kCount + 4;                     // 7706

std::uint32_t crc_of(const std::string& text) {
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  return crc32_ieee(bytes.data(), bytes.size());
}

// Distinct values of many magnitudes and both signs, a few of them awkward (subnormal, −0).
PaperNetworkWeights sample_weights() {
  PaperNetworkWeights w;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  visit_weights_in_blob_order(w, [&](double& v) { v = std::ldexp(mantissa(rng), exponent(rng)); });
  w.w_m[0](0, 0) = -0.0;
  w.w_x[1](1, 7) = std::numeric_limits<double>::denorm_min();
  w.w_d(1, kP - 1) = 1e300;  // finite in double, beyond float
  w.w_f(0, 3) = 1.0 / 3.0;
  return w;
}

// Every weight set to value: a sentinel for "out untouched".
template <typename Scalar, int N, int M, int K>
void fill(NetworkWeights<Scalar, N, M, K>& w, Scalar value) {
  visit_weights_in_blob_order(w, [value](Scalar& v) { v = value; });
}

template <typename Scalar, int N, int M, int K>
bool all_equal(const NetworkWeights<Scalar, N, M, K>& w, Scalar value) {
  bool same = true;
  visit_weights_in_blob_order(w, [&](const Scalar& v) { same = same && v == value; });
  return same;
}

void put_u16(std::vector<std::uint8_t>& blob, std::size_t at, std::uint16_t v) {
  blob[at] = static_cast<std::uint8_t>(v & 0xFFu);
  blob[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::vector<std::uint8_t>& blob, std::size_t at, std::uint32_t v) {
  for (std::size_t b = 0; b < 4; ++b) blob[at + b] = static_cast<std::uint8_t>((v >> (8 * b)) & 0xFFu);
}
void put_f64(std::vector<std::uint8_t>& blob, std::size_t at, double v) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  for (std::size_t b = 0; b < 8; ++b) blob[at + b] = static_cast<std::uint8_t>((bits >> (8 * b)) & 0xFFu);
}
double get_f64(const std::vector<std::uint8_t>& blob, std::size_t at) {
  std::uint64_t bits = 0;
  for (std::size_t b = 0; b < 8; ++b) bits |= static_cast<std::uint64_t>(blob[at + b]) << (8 * b);
  return std::bit_cast<double>(bits);
}
std::uint32_t get_u32(const std::vector<std::uint8_t>& blob, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t b = 0; b < 4; ++b) v |= static_cast<std::uint32_t>(blob[at + b]) << (8 * b);
  return v;
}
// Rewrites the trailing CRC over everything before it.
void reseal(std::vector<std::uint8_t>& blob) {
  put_u32(blob, blob.size() - 4, crc32_ieee(blob.data(), blob.size() - 4));
}

// Loads into a sentinel-filled double network; checks that an error leaves it untouched.
template <int N = 2, int M = 2, int K = kK>
Status load_expecting_untouched_on_error(const std::vector<std::uint8_t>& blob) {
  static NetworkWeights<double, N, M, K> out;  // static: 7.7 kB, off the test's stack
  fill(out, 12345.0);
  const Status status = load_weight_blob(blob.data(), blob.size(), out);
  if (status != Status::kOk) {
    EXPECT_TRUE(all_equal(out, 12345.0)) << "out was written on error " << weight_blob_status_name(status);
  }
  return status;
}

TEST(WeightBlobCrc, MatchesTheIeeeCheckValue) {
  EXPECT_EQ(crc_of("123456789"), 0xCBF43926u);
  EXPECT_EQ(crc_of(""), 0x00000000u);
  EXPECT_EQ(crc_of("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  const std::string text = "123456789";
  const std::vector<std::uint8_t> bytes(text.begin(), text.end());
  EXPECT_EQ(crc32_update(crc32_ieee(bytes.data(), 4), bytes.data() + 4, 5), 0xCBF43926u);
}

TEST(WeightBlobEncode, HeaderAndValueOrderAreAsDocumented) {
  const PaperNetworkWeights w = sample_weights();
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(w);
  ASSERT_EQ(blob.size(), kBlobSize);
  ASSERT_EQ((weight_blob_size<2, 2, kK>()), kBlobSize);
  EXPECT_EQ(blob[0], 'V');
  EXPECT_EQ(blob[1], 'F');
  EXPECT_EQ(blob[2], 'W');
  EXPECT_EQ(blob[3], 'T');
  const std::vector<std::uint8_t> header_ints(blob.begin() + 4, blob.begin() + 22);
  const std::vector<std::uint8_t> expected_ints{1, 0,  1, 0,  2, 0,  2, 0,  40, 0,
                                                24, 1, 0, 0,  0xC0, 3, 0, 0};  // P 280, count 960
  EXPECT_EQ(header_ints, expected_ints);
  // One value per matrix at its documented position: w_m[j] n×K row-major, then w_x[j] m×K, w_f, w_d.
  const auto at = [](std::size_t index) { return 22 + 8 * index; };
  EXPECT_EQ(get_f64(blob, at(0)), w.w_m[0](0, 0));
  EXPECT_EQ(get_f64(blob, at(1 * kK + 5)), w.w_m[0](1, 5));
  EXPECT_EQ(get_f64(blob, at(2 * kK + 0 * kK + 9)), w.w_m[1](0, 9));
  EXPECT_EQ(get_f64(blob, at(4 * kK + 2 * kK + 1 * kK + 7)), w.w_x[1](1, 7));
  EXPECT_EQ(get_f64(blob, at(8 * kK + 0 * kK + 3)), w.w_f(0, 3));
  EXPECT_EQ(get_f64(blob, at(10 * kK + 0 * kP + 17)), w.w_d(0, 17));
  EXPECT_EQ(get_f64(blob, at(10 * kK + 1 * kP + kP - 1)), w.w_d(1, kP - 1));
  EXPECT_EQ(get_u32(blob, kBlobSize - 4), crc32_ieee(blob.data(), kBlobSize - 4));
}

TEST(WeightBlobLoad, RoundTripsDoubleExactly) {
  const PaperNetworkWeights w = sample_weights();
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(w);
  PaperNetworkWeights loaded;
  fill(loaded, 0.5);
  ASSERT_EQ(load_weight_blob(blob.data(), blob.size(), loaded), Status::kOk);
  std::vector<std::uint64_t> expected_bits;
  std::vector<std::uint64_t> loaded_bits;
  visit_weights_in_blob_order(w, [&](const double& v) { expected_bits.push_back(std::bit_cast<std::uint64_t>(v)); });
  visit_weights_in_blob_order(loaded, [&](const double& v) { loaded_bits.push_back(std::bit_cast<std::uint64_t>(v)); });
  ASSERT_EQ(loaded_bits.size(), kCount);
  EXPECT_EQ(loaded_bits, expected_bits);  // bit for bit, −0 and the subnormal included
}

TEST(WeightBlobLoad, RoundTripsFloatAfterRounding) {
  PaperNetworkWeights w = sample_weights();
  w.w_d(1, kP - 1) = -2.5;  // the sample's 1e300 has no float value (see RejectsValuesBeyondFloat)
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(w);
  static NetworkWeights<float, 2, 2, kK> loaded;
  fill(loaded, 0.5f);
  ASSERT_EQ(load_weight_blob(blob.data(), blob.size(), loaded), Status::kOk);
  std::vector<float> expected;
  std::vector<float> got;
  visit_weights_in_blob_order(w, [&](const double& v) { expected.push_back(static_cast<float>(v)); });
  visit_weights_in_blob_order(loaded, [&](const float& v) { got.push_back(v); });
  EXPECT_EQ(got, expected);
  EXPECT_EQ(loaded.w_f(0, 3), 1.0f / 3.0f);
}

TEST(WeightBlobLoad, DecodesFromAnUnalignedBuffer) {
  const PaperNetworkWeights w = sample_weights();
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(w);
  std::vector<std::uint8_t> shifted(blob.size() + 3);
  std::copy(blob.begin(), blob.end(), shifted.begin() + 3);
  PaperNetworkWeights loaded;
  ASSERT_EQ(load_weight_blob(shifted.data() + 3, blob.size(), loaded), Status::kOk);
  EXPECT_EQ(loaded.w_f(0, 3), w.w_f(0, 3));
  EXPECT_EQ(loaded.w_d(1, kP - 1), 1e300);
}

TEST(WeightBlobLoad, TooShort) {
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
  PaperNetworkWeights out;
  EXPECT_EQ(load_weight_blob(nullptr, 0, out), Status::kTooShort);
  for (const std::size_t size : {std::size_t{0}, std::size_t{3}, std::size_t{25}, std::size_t{26},
                                 kBlobSize / 2, kBlobSize - 1}) {
    const std::vector<std::uint8_t> truncated(blob.begin(), blob.begin() + static_cast<std::ptrdiff_t>(size));
    EXPECT_EQ(load_expecting_untouched_on_error(truncated), Status::kTooShort) << size << " bytes";
  }
}

TEST(WeightBlobLoad, BadMagic) {
  for (std::size_t i = 0; i < 4; ++i) {
    std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
    blob[i] ^= 0x20u;  // "vFWT", "VfWT", …
    reseal(blob);
    EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kBadMagic) << "byte " << i;
  }
}

TEST(WeightBlobLoad, UnsupportedVersionOrScalarCode) {
  std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
  put_u16(blob, kWeightBlobVersionOffset, 2);
  reseal(blob);
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kUnsupportedVersion);
  put_u16(blob, kWeightBlobVersionOffset, 0);
  reseal(blob);
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kUnsupportedVersion);

  blob = setup::encode_weight_blob(sample_weights());
  put_u16(blob, kWeightBlobScalarOffset, 2);  // e.g. float32 values: not in version 1
  reseal(blob);
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kUnsupportedVersion);
}

TEST(WeightBlobLoad, ShapeMismatchAgainstTheTemplate) {
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
  EXPECT_EQ((load_expecting_untouched_on_error<2, 2, 39>(blob)), Status::kShapeMismatch);
  EXPECT_EQ((load_expecting_untouched_on_error<3, 2, 40>(blob)), Status::kShapeMismatch);
  EXPECT_EQ((load_expecting_untouched_on_error<2, 3, 40>(blob)), Status::kShapeMismatch);
  EXPECT_EQ((load_expecting_untouched_on_error<2, 2, 40>(blob)), Status::kOk);
}

TEST(WeightBlobLoad, ShapeMismatchInTheHeader) {
  const std::vector<std::uint8_t> good = setup::encode_weight_blob(sample_weights());
  const struct {
    std::size_t offset;
    bool wide;
    std::uint32_t value;
  } edits[] = {{kWeightBlobJointsOffset, false, 3},    {kWeightBlobFeaturesOffset, false, 1},
               {kWeightBlobNeuronsOffset, false, 41},  {kWeightBlobRegressorOffset, true, 281},
               {kWeightBlobCountOffset, true, 959}};
  for (const auto& edit : edits) {
    std::vector<std::uint8_t> blob = good;
    if (edit.wide) {
      put_u32(blob, edit.offset, edit.value);
    } else {
      put_u16(blob, edit.offset, static_cast<std::uint16_t>(edit.value));
    }
    reseal(blob);
    EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kShapeMismatch) << "offset " << edit.offset;
  }
}

TEST(WeightBlobLoad, BadChecksum) {
  const std::vector<std::uint8_t> good = setup::encode_weight_blob(sample_weights());
  for (const std::size_t at : {std::size_t{22}, std::size_t{22 + 8 * 500 + 3}, kBlobSize - 5}) {
    std::vector<std::uint8_t> blob = good;
    blob[at] ^= 0x01u;  // one payload bit
    EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kBadChecksum) << "byte " << at;
  }
  std::vector<std::uint8_t> blob = good;
  blob[kBlobSize - 1] ^= 0x80u;  // the CRC itself
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kBadChecksum);
}

TEST(WeightBlobLoad, NonFinite) {
  const std::vector<std::uint8_t> good = setup::encode_weight_blob(sample_weights());
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    for (const std::size_t index : {std::size_t{0}, std::size_t{477}, kCount - 1}) {
      std::vector<std::uint8_t> blob = good;
      put_f64(blob, 22 + 8 * index, bad);
      reseal(blob);
      EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kNonFinite) << bad << " at " << index;
    }
  }
}

TEST(WeightBlobLoad, RejectsValuesBeyondFloatOnlyForFloat) {
  // sample_weights() has w_d(1, P−1) = 1e300: a double, but no float.
  const std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
  static NetworkWeights<float, 2, 2, kK> out_f;
  fill(out_f, 7.0f);
  EXPECT_EQ(load_weight_blob(blob.data(), blob.size(), out_f), Status::kNonFinite);
  EXPECT_TRUE(all_equal(out_f, 7.0f));
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kOk);
}

TEST(WeightBlobLoad, TrailingBytes) {
  std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
  blob.push_back(0);
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kSizeMismatch);
  reseal(blob);  // a CRC over a longer blob does not make it valid
  EXPECT_EQ(load_expecting_untouched_on_error(blob), Status::kSizeMismatch);
}

TEST(WeightBlobStatusName, NamesEveryStatus) {
  for (const Status s : {Status::kOk, Status::kTooShort, Status::kBadMagic, Status::kUnsupportedVersion,
                         Status::kShapeMismatch, Status::kBadChecksum, Status::kNonFinite, Status::kSizeMismatch}) {
    EXPECT_STRNE(weight_blob_status_name(s), "unknown");
  }
}

class WeightBlobFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = (std::filesystem::temp_directory_path() /
             (std::string("vforce_weight_blob_") + info->name() + ".bin"))
                .string();
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::string path_;
};

TEST_F(WeightBlobFile, WritesAndReadsBack) {
  const PaperNetworkWeights w = sample_weights();
  std::string error;
  ASSERT_TRUE(setup::write_weight_blob_file(path_, w, error)) << error;
  EXPECT_EQ(std::filesystem::file_size(path_), kBlobSize);
  const setup::WeightBlobFileRead read = setup::read_weight_blob_file(path_);
  ASSERT_TRUE(read.weights) << read.error;
  EXPECT_EQ(read.status, Status::kOk);
  EXPECT_EQ(setup::encode_weight_blob(*read.weights), setup::encode_weight_blob(w));
}

TEST_F(WeightBlobFile, ReportsACorruptedFile) {
  std::vector<std::uint8_t> blob = setup::encode_weight_blob(sample_weights());
  blob[1000] ^= 0x10u;
  {
    std::ofstream file(path_, std::ios::binary);
    file.write(reinterpret_cast<const char*>(blob.data()), static_cast<std::streamsize>(blob.size()));
  }
  const setup::WeightBlobFileRead read = setup::read_weight_blob_file(path_);
  EXPECT_FALSE(read.weights);
  EXPECT_EQ(read.status, Status::kBadChecksum);
  EXPECT_NE(read.error.find("CRC"), std::string::npos) << read.error;
}

TEST_F(WeightBlobFile, ReportsAMissingFileAndAnUnwritablePath) {
  const setup::WeightBlobFileRead read = setup::read_weight_blob_file(path_ + ".missing");
  EXPECT_FALSE(read.weights);
  EXPECT_FALSE(read.error.empty());
  std::string error;
  EXPECT_FALSE(setup::write_weight_blob_file("/nonexistent-dir/x.bin", sample_weights(), error));
  EXPECT_NE(error.find("/nonexistent-dir/x.bin"), std::string::npos) << error;
}

}  // namespace
}  // namespace vforce::control
