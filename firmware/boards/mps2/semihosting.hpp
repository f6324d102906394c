// Output and exit status by Arm semihosting: the only I/O the board has under QEMU (the image runs
// with -serial none). A semihosting call is `bkpt 0xAB` with the operation in r0 and its argument
// in r1; QEMU (-semihosting-config enable=on,target=native) traps the breakpoint, does the call on
// the host and resumes after it. On real hardware without a debugger attached the breakpoint would
// fault instead: these calls are for the QEMU board only.
#pragma once

#include <cstdint>

namespace vforce::board::mps2::semihosting {

// Operation numbers (Arm "Semihosting for AArch32 and AArch64", version 2).
inline constexpr std::uint32_t kSysWrite0 = 0x04;        // r1 -> NUL-terminated string
inline constexpr std::uint32_t kSysExit = 0x18;          // r1 = reason (AArch32: by value)
inline constexpr std::uint32_t kSysExitExtended = 0x20;  // r1 -> {reason, subcode}

// Reasons for SYS_EXIT / SYS_EXIT_EXTENDED.
inline constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;
inline constexpr std::uint32_t kAdpStoppedRunTimeErrorUnknown = 0x20023;

// One semihosting call; returns r0. `memory` clobber: the host reads (and for some operations
// writes) the memory r1 points to, so every store before the call must have happened.
inline std::uint32_t call(std::uint32_t operation, const void* argument) {
  std::uint32_t result = 0;
  asm volatile(
      "mov r0, %[op]\n\t"
      "mov r1, %[arg]\n\t"
      "bkpt 0xAB\n\t"
      "mov %[result], r0"
      : [result] "=r"(result)
      : [op] "r"(operation), [arg] "r"(argument)
      : "r0", "r1", "memory");
  return result;
}

// Writes a NUL-terminated string to the host. QEMU 7.2 with no semihosting chardev writes it to
// its own stderr (not stdout: redirect 2>, or give -semihosting-config ...,chardev=<id>); ctest
// shows both.
inline void write0(const char* text) { call(kSysWrite0, text); }

// Ends the program; QEMU exits with `status` as its own exit status (semihosting.cpp).
[[noreturn]] void exit(int status);

}  // namespace vforce::board::mps2::semihosting
