// A checksum of the torques a replay commanded (FNV-1a, 64 bit, over each torque's bytes in
// order): equal checksums on two targets mean bit-identical outputs.
#pragma once

#include <cstdint>
#include <cstring>

namespace vforce::replay {

class TorqueChecksum {
 public:
  template <typename Scalar>
  void add(Scalar tau_nm) {
    unsigned char bytes[sizeof(Scalar)];
    std::memcpy(bytes, &tau_nm, sizeof(Scalar));
    for (const unsigned char byte : bytes) {
      hash_ ^= byte;
      hash_ *= kPrime;
    }
  }
  [[nodiscard]] std::uint64_t value() const { return hash_; }

 private:
  static constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace vforce::replay
