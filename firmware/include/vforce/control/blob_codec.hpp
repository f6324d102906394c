// The byte level of the firmware's binary files (the weight blob, the task file): little-endian
// integers read and written byte by byte (any host endianness, unaligned buffers), float64 by its
// bits, and the CRC-32 that closes each file. Allocation- and exception-free.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace vforce::control {

namespace blob_codec {

constexpr std::uint16_t read_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(static_cast<std::uint32_t>(p[0]) |
                                    (static_cast<std::uint32_t>(p[1]) << 8));
}

constexpr std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

constexpr std::uint64_t read_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int b = 7; b >= 0; --b) v = (v << 8) | static_cast<std::uint64_t>(p[b]);
  return v;
}

constexpr void write_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFu);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}

constexpr void write_u32(std::uint8_t* p, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) p[b] = static_cast<std::uint8_t>((v >> (8 * b)) & 0xFFu);
}

constexpr void write_u64(std::uint8_t* p, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) p[b] = static_cast<std::uint8_t>((v >> (8 * b)) & 0xFFu);
}

// Exponent field all ones: ±∞ or NaN. On the bits, so -ffast-math cannot fold the test away.
constexpr bool float64_bits_finite(std::uint64_t bits) {
  return ((bits >> 52) & 0x7FFu) != 0x7FFu;
}

constexpr std::array<std::uint32_t, 256> make_crc32_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int bit = 0; bit < 8; ++bit) {
      c = (c & 1u) != 0u ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    }
    table[n] = c;
  }
  return table;
}

inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();

}  // namespace blob_codec

// CRC-32 (IEEE 802.3: reflected, polynomial 0xEDB88320, init and final xor 0xFFFFFFFF; the check
// value of the ASCII string "123456789" is 0xCBF43926).
// Continues a CRC-32: crc32_update(0, a) then crc32_update(that, b) equals crc32 of a‖b.
constexpr std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* data, std::size_t size) {
  std::uint32_t c = ~crc;
  for (std::size_t i = 0; i < size; ++i) {
    c = blob_codec::kCrc32Table[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  }
  return ~c;
}

constexpr std::uint32_t crc32_ieee(const std::uint8_t* data, std::size_t size) {
  return crc32_update(0u, data, size);
}

}  // namespace vforce::control
