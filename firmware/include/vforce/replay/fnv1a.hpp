// FNV-1a (64 bit): the fingerprint of a sequence of values: the replay's torque checksum (equal
// checksums on two targets mean bit-identical torques), a time series file's hash, a test's
// outcome. Multi-byte values enter in little-endian order whatever the target's.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace vforce::replay {

class Fnv1a64 {
 public:
  void add_byte(std::uint8_t byte) {
    hash_ ^= byte;
    hash_ *= kPrime;
  }
  void add_bytes(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const std::uint8_t*>(data);
    for (std::size_t i = 0; i < size; ++i) add_byte(bytes[i]);
  }
  void add_u64(std::uint64_t value) {
    for (int b = 0; b < 8; ++b) add_byte(static_cast<std::uint8_t>(value >> (8 * b)));
  }
  // A float's or double's bit pattern (its 4 or 8 bytes), or a fixed-point number's raw integer.
  template <typename Scalar>
  void add_bits(Scalar value) {
    if constexpr (!std::is_floating_point_v<Scalar>) {
      add_u64(static_cast<std::uint64_t>(value.raw()));
      return;
    } else {
      add_float_bits(value);
    }
  }
  [[nodiscard]] std::uint64_t value() const { return hash_; }

 private:
  template <typename Scalar>
  void add_float_bits(Scalar value) {
    static_assert(sizeof(Scalar) == 4 || sizeof(Scalar) == 8);
    using Bits = std::conditional_t<sizeof(Scalar) == 4, std::uint32_t, std::uint64_t>;
    const auto bits = std::bit_cast<Bits>(value);
    for (std::size_t b = 0; b < sizeof(Bits); ++b) add_byte(static_cast<std::uint8_t>(bits >> (8 * b)));
  }

  static constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace vforce::replay
