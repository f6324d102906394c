// The task file: the binary form in which vforce-fw receives its TaskConfig (written on the host
// by vforce-config from a scenario), with a format version, a layout fingerprint and a CRC-32.
//
// Layout (all integers little-endian, no padding; offsets in bytes):
//    0  char[4]  magic "VFTC"
//    4  u16      format version, 1
//    6  u16      joints n, 2
//    8  u16      image features m, 2
//   10  u32      layout fingerprint: CRC-32 of one line "<group>.<key>:<kind><count>\n" per field
//                of visit_task_config_fields, in its order (kind r = real, i = integer or enum;
//                count = its values). A file written for another field list is refused.
//   14  u32      value count V (the counts summed)
//   18  u32      image path points N, 2 … 1024
//   22  8·V      the values in field order: a real as IEEE-754 binary64, an integer or an
//                enumeration as a two's-complement int64
//   22 + 8·V  f64[2·N]  the path (u_px, v_px) of each point, in path order
//   end − 4   u32      CRC-32 (IEEE 802.3, blob_codec.hpp) of every byte before it
//
// The decoder checks the shape and the bytes (length, magic, version, fingerprint, CRC, every
// real finite, every integer within its field's type, a known scalar code); what the values mean
// (gains > 0, a monotonic path, a force profile that pushes) the task's init() checks, naming the
// field. Allocation- and exception-free; `out` is written only when the whole file is good.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "vforce/app/task_config.hpp"
#include "vforce/control/blob_codec.hpp"

namespace vforce::app {

inline constexpr std::array<std::uint8_t, 4> kTaskFileMagic{'V', 'F', 'T', 'C'};
inline constexpr std::uint16_t kTaskFileFormatVersion = 1;
inline constexpr std::size_t kTaskFileHeaderSize = 22;
inline constexpr std::size_t kTaskFileMinPathPoints = 2;

enum class TaskFileStatus : std::uint8_t {
  kOk,
  kTooShort,            // null data, or fewer bytes than the header, or than its counts need
  kBadMagic,            // not "VFTC": not a task file
  kUnsupportedVersion,  // a format version other than 1
  kLayoutMismatch,      // joints, features, fingerprint or value count differ: written for another firmware
  kBadPathPoints,       // fewer than 2 or more than kImagePathCapacity path points
  kSizeMismatch,        // more bytes than the header's counts need (trailing bytes)
  kBadChecksum,         // the stored CRC-32 does not match (corrupted)
  kNonFinite,           // a real is NaN or ±∞ (TaskFileCheck names the field)
  kOutOfRange,          // an integer does not fit its field, or an unknown scalar code (named)
};

[[nodiscard]] constexpr const char* to_string(TaskFileStatus status) {
  switch (status) {
    case TaskFileStatus::kOk: return "ok";
    case TaskFileStatus::kTooShort: return "too short (truncated?)";
    case TaskFileStatus::kBadMagic: return "bad magic (not a VFTC task file)";
    case TaskFileStatus::kUnsupportedVersion: return "unsupported format version";
    case TaskFileStatus::kLayoutMismatch: return "written for another firmware (joints, features or field list differ)";
    case TaskFileStatus::kBadPathPoints: return "the image path must have 2 to 1024 points";
    case TaskFileStatus::kSizeMismatch: return "trailing bytes after the CRC";
    case TaskFileStatus::kBadChecksum: return "CRC-32 mismatch (corrupted)";
    case TaskFileStatus::kNonFinite: return "a value is not finite";
    case TaskFileStatus::kOutOfRange: return "a value is out of its field's range";
  }
  return "unknown";
}

// The status, and for kNonFinite / kOutOfRange the field ("controller" "kp", "task" "scalar",
// "path" "u_px,v_px").
struct TaskFileCheck {
  TaskFileStatus status = TaskFileStatus::kOk;
  const char* group = nullptr;
  const char* key = nullptr;
  [[nodiscard]] bool ok() const { return status == TaskFileStatus::kOk; }
};

namespace task_file_detail {

template <typename T>
struct FieldKind {
  using Element = T;
  static constexpr std::size_t kCount = 1;
};
template <typename T, int R>
struct FieldKind<Eigen::Matrix<T, R, 1>> {
  using Element = T;
  static constexpr std::size_t kCount = static_cast<std::size_t>(R);
};
template <typename T, std::size_t N>
struct FieldKind<std::array<T, N>> {
  using Element = T;
  static constexpr std::size_t kCount = N;
};

template <typename Field>
using ElementOf = typename FieldKind<std::remove_cv_t<Field>>::Element;

template <typename Field>
constexpr std::size_t count_of() {
  return FieldKind<std::remove_cv_t<Field>>::kCount;
}

template <typename Field>
auto& element(Field& field, std::size_t i) {
  if constexpr (count_of<Field>() == 1) {
    (void)i;
    return field;
  } else {
    return field[static_cast<decltype(field.size())>(i)];
  }
}

// The element's integer type (an enumeration's underlying one).
template <typename E>
struct IntegerOf {
  using Type = E;
};
template <typename E>
  requires std::is_enum_v<E>
struct IntegerOf<E> {
  using Type = std::underlying_type_t<E>;
};

template <typename E>
constexpr bool fits(std::int64_t v) {
  using I = typename IntegerOf<E>::Type;
  return v >= static_cast<std::int64_t>(std::numeric_limits<I>::min()) &&
         (v < 0 || static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(std::numeric_limits<I>::max()));
}

inline std::uint32_t crc_text(std::uint32_t crc, const char* text) {
  std::size_t n = 0;
  while (text[n] != '\0') ++n;
  return control::crc32_update(crc, reinterpret_cast<const std::uint8_t*>(text), n);
}

// Fingerprint and value count of the field list, from any TaskConfig (only the types are read).
struct Layout {
  std::uint32_t fingerprint = 0;
  std::uint32_t values = 0;
};

inline Layout layout_of(const TaskConfig& config) {
  Layout layout;
  visit_task_config_fields(config, config, [&layout](const char* group, const char* key, const auto& field, const auto&) {
    using Field = std::remove_cvref_t<decltype(field)>;
    constexpr bool kReal = std::is_floating_point_v<ElementOf<Field>>;
    const std::uint8_t kind_and_count[4] = {':', static_cast<std::uint8_t>(kReal ? 'r' : 'i'),
                                            static_cast<std::uint8_t>('0' + count_of<Field>()), '\n'};
    static_assert(count_of<Field>() < 10, "one digit of count");
    layout.fingerprint = crc_text(layout.fingerprint, group);
    layout.fingerprint = crc_text(layout.fingerprint, ".");
    layout.fingerprint = crc_text(layout.fingerprint, key);
    layout.fingerprint = control::crc32_update(layout.fingerprint, kind_and_count, sizeof kind_and_count);
    layout.values += static_cast<std::uint32_t>(count_of<Field>());
  });
  return layout;
}

}  // namespace task_file_detail

// Bytes of a task file with `path_points` points.
constexpr std::size_t task_file_size(std::size_t values, std::size_t path_points) {
  return kTaskFileHeaderSize + 8 * values + 16 * path_points + 4;
}

// The largest task file this firmware reads (a path of kImagePathCapacity points).
inline std::size_t task_file_max_size(const TaskConfig& any) {
  return task_file_size(task_file_detail::layout_of(any).values, kImagePathCapacity);
}

// Writes `config` as a task file into out[0, capacity). Returns the bytes written, or 0 when the
// path has fewer than 2 or more than kImagePathCapacity points or capacity is too small.
[[nodiscard]] inline std::size_t encode_task_file(const TaskConfig& config, std::uint8_t* out, std::size_t capacity) {
  namespace codec = control::blob_codec;
  namespace detail = task_file_detail;
  const detail::Layout layout = detail::layout_of(config);
  const std::size_t points = config.path_points;
  if (points < kTaskFileMinPathPoints || points > kImagePathCapacity) return 0;
  const std::size_t size = task_file_size(layout.values, points);
  if (out == nullptr || capacity < size) return 0;
  for (std::size_t i = 0; i < kTaskFileMagic.size(); ++i) out[i] = kTaskFileMagic[i];
  codec::write_u16(out + 4, kTaskFileFormatVersion);
  codec::write_u16(out + 6, static_cast<std::uint16_t>(kPaperJoints));
  codec::write_u16(out + 8, static_cast<std::uint16_t>(kPaperFeatures));
  codec::write_u32(out + 10, layout.fingerprint);
  codec::write_u32(out + 14, layout.values);
  codec::write_u32(out + 18, static_cast<std::uint32_t>(points));
  std::uint8_t* cursor = out + kTaskFileHeaderSize;
  visit_task_config_fields(config, config, [&cursor](const char*, const char*, const auto& field, const auto&) {
    using Field = std::remove_cvref_t<decltype(field)>;
    using Element = detail::ElementOf<Field>;
    for (std::size_t i = 0; i < detail::count_of<Field>(); ++i) {
      const Element value = detail::element(field, i);
      if constexpr (std::is_floating_point_v<Element>) {
        codec::write_u64(cursor, std::bit_cast<std::uint64_t>(static_cast<double>(value)));
      } else {
        const auto integer = static_cast<std::int64_t>(static_cast<typename detail::IntegerOf<Element>::Type>(value));
        codec::write_u64(cursor, static_cast<std::uint64_t>(integer));
      }
      cursor += 8;
    }
  });
  for (std::size_t p = 0; p < points; ++p) {
    codec::write_u64(cursor, std::bit_cast<std::uint64_t>(config.path_px[p](0)));
    codec::write_u64(cursor + 8, std::bit_cast<std::uint64_t>(config.path_px[p](1)));
    cursor += 16;
  }
  codec::write_u32(cursor, control::crc32_ieee(out, size - 4));
  return size;
}

// Decodes a task file into `out` (see the layout above for what is checked, in that order).
// `out` is written only when every check passes.
[[nodiscard]] inline TaskFileCheck decode_task_file(const std::uint8_t* data, std::size_t size, TaskConfig& out) {
  static_assert(std::numeric_limits<double>::is_iec559 && sizeof(double) == 8, "needs IEEE-754 binary64");
  namespace codec = control::blob_codec;
  namespace detail = task_file_detail;
  if (data == nullptr || size < kTaskFileHeaderSize + 4) return {TaskFileStatus::kTooShort};
  for (std::size_t i = 0; i < kTaskFileMagic.size(); ++i) {
    if (data[i] != kTaskFileMagic[i]) return {TaskFileStatus::kBadMagic};
  }
  if (codec::read_u16(data + 4) != kTaskFileFormatVersion) return {TaskFileStatus::kUnsupportedVersion};
  const detail::Layout layout = detail::layout_of(out);
  if (codec::read_u16(data + 6) != kPaperJoints || codec::read_u16(data + 8) != kPaperFeatures ||
      codec::read_u32(data + 10) != layout.fingerprint || codec::read_u32(data + 14) != layout.values) {
    return {TaskFileStatus::kLayoutMismatch};
  }
  const std::uint32_t points = codec::read_u32(data + 18);
  if (points < kTaskFileMinPathPoints || points > kImagePathCapacity) return {TaskFileStatus::kBadPathPoints};
  const std::size_t expected = task_file_size(layout.values, points);
  if (size < expected) return {TaskFileStatus::kTooShort};
  if (size > expected) return {TaskFileStatus::kSizeMismatch};
  if (control::crc32_ieee(data, expected - 4) != codec::read_u32(data + expected - 4)) {
    return {TaskFileStatus::kBadChecksum};
  }

  // First pass: every value fits its field.
  TaskFileCheck check;
  const std::uint8_t* cursor = data + kTaskFileHeaderSize;
  visit_task_config_fields(out, out, [&](const char* group, const char* key, const auto& field, const auto&) {
    using Field = std::remove_cvref_t<decltype(field)>;
    using Element = detail::ElementOf<Field>;
    for (std::size_t i = 0; i < detail::count_of<Field>(); ++i, cursor += 8) {
      if (!check.ok()) continue;
      const std::uint64_t bits = codec::read_u64(cursor);
      bool good = true;
      if constexpr (std::is_floating_point_v<Element>) {
        good = codec::float64_bits_finite(bits);
        if (!good) check = {TaskFileStatus::kNonFinite, group, key};
      } else {
        good = detail::fits<Element>(static_cast<std::int64_t>(bits));
        if constexpr (std::is_same_v<Element, ControllerScalar>) {
          good = bits == static_cast<std::uint64_t>(ControllerScalar::kDouble) ||
                 bits == static_cast<std::uint64_t>(ControllerScalar::kFloat) ||
                 bits == static_cast<std::uint64_t>(ControllerScalar::kFixed);
        }
        if (!good) check = {TaskFileStatus::kOutOfRange, group, key};
      }
    }
  });
  if (!check.ok()) return check;
  for (std::size_t v = 0; v < 2 * std::size_t{points}; ++v) {
    if (!codec::float64_bits_finite(codec::read_u64(cursor + 8 * v))) {
      return {TaskFileStatus::kNonFinite, "path", "u_px,v_px"};
    }
  }

  // Second pass: write.
  cursor = data + kTaskFileHeaderSize;
  visit_task_config_fields(out, out, [&cursor](const char*, const char*, auto& field, auto&) {
    using Field = std::remove_cvref_t<decltype(field)>;
    using Element = detail::ElementOf<Field>;
    for (std::size_t i = 0; i < detail::count_of<Field>(); ++i, cursor += 8) {
      const std::uint64_t bits = codec::read_u64(cursor);
      if constexpr (std::is_floating_point_v<Element>) {
        detail::element(field, i) = static_cast<Element>(std::bit_cast<double>(bits));
      } else {
        using Integer = typename detail::IntegerOf<Element>::Type;
        detail::element(field, i) = static_cast<Element>(static_cast<Integer>(static_cast<std::int64_t>(bits)));
      }
    }
  });
  out.path_points = points;
  for (std::size_t p = 0; p < points; ++p, cursor += 16) {
    out.path_px[p] = Eigen::Vector2d(std::bit_cast<double>(codec::read_u64(cursor)),
                                     std::bit_cast<double>(codec::read_u64(cursor + 8)));
  }
  return {};
}

}  // namespace vforce::app
