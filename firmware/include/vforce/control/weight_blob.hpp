// The weight blob: the binary form in which the firmware receives its initial network weights
// (fitted offline on the host by vforce-fit), with a format version and a CRC-32.
//
// Layout (all integers little-endian, no padding; offsets in bytes):
//    0  char[4]  magic "VFWT"
//    4  u16      format version, 1
//    6  u16      scalar code of the stored values: 1 = IEEE-754 binary64 (float64), little-endian.
//                The values are stored as float64 whatever the firmware's Scalar; the loader
//                rounds them to Scalar.
//    8  u16      joints n
//   10  u16      image features m
//   12  u16      neurons K
//   14  u32      dynamics regressor size P = K·(n + n² + 1)
//   18  u32      value count = m·n·K + n·m·K + n·K + n·P
//   22  f64[count] the values, in this order (see visit_weights_in_blob_order):
//                  w_m[0], …, w_m[m−1]   each n×K, row-major (row i of w_m[j] is Ŵ_mij)
//                  w_x[0], …, w_x[n−1]   each m×K, row-major (row i of w_x[j] is Ŵ_xij)
//                  w_f                   n×K, row-major
//                  w_d                   n×P, row-major (column order of θ_d: dynamics_regressor.hpp)
//   22 + 8·count  u32 CRC-32 of bytes [0, 22 + 8·count)
// The CRC is the IEEE 802.3 one (reflected, polynomial 0xEDB88320, init and final xor
// 0xFFFFFFFF; the check value of the ASCII string "123456789" is 0xCBF43926).
//
// The loader is allocation- and exception-free and decodes byte by byte (shifts, then
// std::bit_cast), so it works on any host endianness and on unaligned buffers.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "vforce/control/blob_codec.hpp"
#include "vforce/control/network_weights.hpp"
#include "vforce/control/scalar_math.hpp"

namespace vforce::control {

inline constexpr std::array<std::uint8_t, 4> kWeightBlobMagic{'V', 'F', 'W', 'T'};
inline constexpr std::uint16_t kWeightBlobFormatVersion = 1;
inline constexpr std::uint16_t kWeightBlobScalarFloat64 = 1;  // the only scalar code of version 1

// Byte offsets of the header fields.
inline constexpr std::size_t kWeightBlobVersionOffset = 4;
inline constexpr std::size_t kWeightBlobScalarOffset = 6;
inline constexpr std::size_t kWeightBlobJointsOffset = 8;
inline constexpr std::size_t kWeightBlobFeaturesOffset = 10;
inline constexpr std::size_t kWeightBlobNeuronsOffset = 12;
inline constexpr std::size_t kWeightBlobRegressorOffset = 14;
inline constexpr std::size_t kWeightBlobCountOffset = 18;
inline constexpr std::size_t kWeightBlobHeaderSize = 22;  // the first value starts here
inline constexpr std::size_t kWeightBlobValueSize = 8;    // float64
inline constexpr std::size_t kWeightBlobCrcSize = 4;

enum class WeightBlobStatus : std::uint8_t {
  kOk,                  // loaded; every weight of `out` was written
  kTooShort,            // null data, fewer bytes than header + CRC, or than the value count needs
  kBadMagic,            // the first four bytes are not "VFWT": not a weight blob
  kUnsupportedVersion,  // a format version other than 1, or a scalar code other than float64
  kShapeMismatch,       // joints, features, neurons, P or value count differ from the template's
  kBadChecksum,         // the stored CRC-32 does not match the bytes before it (corrupted)
  kNonFinite,           // a value is NaN or ±∞, or is finite but overflows Scalar (e.g. > FLT_MAX)
  kSizeMismatch,        // more bytes than the header's value count needs (trailing bytes)
};

// A stable name for logs and host-side messages ("" never; "unknown" for a value out of range).
constexpr const char* weight_blob_status_name(WeightBlobStatus status) {
  switch (status) {
    case WeightBlobStatus::kOk: return "ok";
    case WeightBlobStatus::kTooShort: return "too short";
    case WeightBlobStatus::kBadMagic: return "bad magic (not a VFWT weight blob)";
    case WeightBlobStatus::kUnsupportedVersion: return "unsupported format version or scalar code";
    case WeightBlobStatus::kShapeMismatch: return "network shape differs from the firmware's";
    case WeightBlobStatus::kBadChecksum: return "CRC-32 mismatch (corrupted)";
    case WeightBlobStatus::kNonFinite: return "non-finite value (or out of the scalar's range)";
    case WeightBlobStatus::kSizeMismatch: return "trailing bytes after the CRC";
  }
  return "unknown";
}

// ---- Shape ------------------------------------------------------------------------------------

template <int N, int M, int K>
constexpr std::size_t weight_blob_value_count() {
  const auto n = static_cast<std::size_t>(N);
  const auto m = static_cast<std::size_t>(M);
  const auto k = static_cast<std::size_t>(K);
  const auto p = static_cast<std::size_t>(dynamics_regressor_size(N, K));
  return m * n * k + n * m * k + n * k + n * p;
}

template <int N, int M, int K>
constexpr std::size_t weight_blob_size() {
  return kWeightBlobHeaderSize + kWeightBlobValueSize * weight_blob_value_count<N, M, K>() +
         kWeightBlobCrcSize;
}

// Calls visit(value) for every weight in the blob's value order. `Weights` may be const.
template <typename Weights, typename Visitor>
void visit_weights_in_blob_order(Weights& weights, Visitor&& visit) {
  for (auto& w : weights.w_m) {
    for (int i = 0; i < w.rows(); ++i) {
      for (int k = 0; k < w.cols(); ++k) visit(w(i, k));
    }
  }
  for (auto& w : weights.w_x) {
    for (int i = 0; i < w.rows(); ++i) {
      for (int k = 0; k < w.cols(); ++k) visit(w(i, k));
    }
  }
  for (int i = 0; i < weights.w_f.rows(); ++i) {
    for (int k = 0; k < weights.w_f.cols(); ++k) visit(weights.w_f(i, k));
  }
  for (int i = 0; i < weights.w_d.rows(); ++i) {
    for (int k = 0; k < weights.w_d.cols(); ++k) visit(weights.w_d(i, k));
  }
}

// ---- Loader -----------------------------------------------------------------------------------

// Checks, in this order: length of the fixed part, magic, version and scalar code, shape, total
// length, CRC, then every value (finite, and within Scalar's range). Only when all pass is `out`
// written (each weight rounded to Scalar); on any error `out` is left as it was.
template <typename Scalar, int N, int M, int K>
[[nodiscard]] WeightBlobStatus load_weight_blob(const std::uint8_t* data, std::size_t size,
                                                NetworkWeights<Scalar, N, M, K>& out) {
  static_assert(std::is_floating_point_v<Scalar> || kFixedPoint<Scalar>, "the blob's values are rounded to a real type");
  static_assert(std::numeric_limits<double>::is_iec559 && sizeof(double) == 8,
                "the decoder needs double to be IEEE-754 binary64");
  static_assert(N <= 0xFFFF && M <= 0xFFFF && K <= 0xFFFF, "the header holds u16 dimensions");
  static_assert(weight_blob_value_count<N, M, K>() <= 0xFFFFFFFFu, "the header holds a u32 count");
  namespace detail = blob_codec;

  if (data == nullptr || size < kWeightBlobHeaderSize + kWeightBlobCrcSize) {
    return WeightBlobStatus::kTooShort;
  }
  for (std::size_t i = 0; i < kWeightBlobMagic.size(); ++i) {
    if (data[i] != kWeightBlobMagic[i]) return WeightBlobStatus::kBadMagic;
  }
  if (detail::read_u16(data + kWeightBlobVersionOffset) != kWeightBlobFormatVersion ||
      detail::read_u16(data + kWeightBlobScalarOffset) != kWeightBlobScalarFloat64) {
    return WeightBlobStatus::kUnsupportedVersion;
  }
  constexpr std::size_t kCount = weight_blob_value_count<N, M, K>();
  if (detail::read_u16(data + kWeightBlobJointsOffset) != static_cast<std::uint16_t>(N) ||
      detail::read_u16(data + kWeightBlobFeaturesOffset) != static_cast<std::uint16_t>(M) ||
      detail::read_u16(data + kWeightBlobNeuronsOffset) != static_cast<std::uint16_t>(K) ||
      detail::read_u32(data + kWeightBlobRegressorOffset) !=
          static_cast<std::uint32_t>(dynamics_regressor_size(N, K)) ||
      detail::read_u32(data + kWeightBlobCountOffset) != static_cast<std::uint32_t>(kCount)) {
    return WeightBlobStatus::kShapeMismatch;
  }
  constexpr std::size_t kPayloadEnd = kWeightBlobHeaderSize + kWeightBlobValueSize * kCount;
  constexpr std::size_t kTotal = kPayloadEnd + kWeightBlobCrcSize;
  if (size < kTotal) return WeightBlobStatus::kTooShort;
  if (size > kTotal) return WeightBlobStatus::kSizeMismatch;
  if (crc32_ieee(data, kPayloadEnd) != detail::read_u32(data + kPayloadEnd)) {
    return WeightBlobStatus::kBadChecksum;
  }

  // First pass: validate every value, so that `out` is written only when all of them are good.
  for (std::size_t v = 0; v < kCount; ++v) {
    const std::uint64_t bits =
        detail::read_u64(data + kWeightBlobHeaderSize + kWeightBlobValueSize * v);
    if (!detail::float64_bits_finite(bits)) return WeightBlobStatus::kNonFinite;
    if constexpr (std::numeric_limits<Scalar>::max_exponent <
                  std::numeric_limits<double>::max_exponent) {
      // A double beyond Scalar's largest finite value would round to ±∞ (or be undefined).
      constexpr auto kScalarMax = static_cast<double>(std::numeric_limits<Scalar>::max());
      const double value = std::bit_cast<double>(bits);
      if (value > kScalarMax || value < -kScalarMax) return WeightBlobStatus::kNonFinite;
    }
  }
  // Second pass: write.
  const std::uint8_t* cursor = data + kWeightBlobHeaderSize;
  visit_weights_in_blob_order(out, [&cursor](Scalar& w) {
    w = static_cast<Scalar>(std::bit_cast<double>(detail::read_u64(cursor)));
    cursor += kWeightBlobValueSize;
  });
  return WeightBlobStatus::kOk;
}

}  // namespace vforce::control
