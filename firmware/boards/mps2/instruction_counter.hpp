// SysTick as a deterministic instruction counter under QEMU's -icount shift=0.
//
// With `-icount shift=0,align=off,sleep=off` QEMU's virtual clock advances exactly 1 ns per
// executed guest instruction and never with host time. SysTick, clocked from the processor clock
// (CLKSOURCE = 1; 25 MHz on the mps2 boards), then decrements once every 40 ns = every 40
// instructions, the same in every run. A difference of two readings is an instruction count with
// a quantum of kInstructionsPerTick. (DWT->CYCCNT would be finer but reads 0 in QEMU.) Without
// -icount the virtual clock follows host time and the counts mean nothing.
//
// The counter is 24 bits wide and counts down; elapsed_ticks() is exact for intervals shorter
// than one period (2^24 ticks, about 671 million instructions). No interrupt is enabled: the
// counter only runs. Everything is inline so that a measurement costs two loads.
#pragma once

#include <cstdint>

namespace vforce::board::mps2::instruction_counter {

// 25 MHz SysTick clock, 1 ns of virtual time per instruction: 1e9 / 25e6 = 40.
inline constexpr std::uint32_t kInstructionsPerTick = 40;

inline constexpr std::uint32_t kCounterMask = 0x00FFFFFFu;  // SYST_CVR is 24 bits

// SysTick registers (Armv7-M ARM, B3.3).
inline constexpr std::uintptr_t kSystCsrAddress = 0xE000E010u;  // control and status
inline constexpr std::uintptr_t kSystRvrAddress = 0xE000E014u;  // reload value
inline constexpr std::uintptr_t kSystCvrAddress = 0xE000E018u;  // current value
inline constexpr std::uint32_t kCsrEnable = 1u << 0;
inline constexpr std::uint32_t kCsrClockSourceProcessor = 1u << 2;

inline volatile std::uint32_t& register_at(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// Starts the free-running counter: reload 0xFFFFFF (full 24-bit period), processor clock, no
// interrupt (TICKINT = 0). Writing CVR clears it, so the first tick reloads it.
inline void start() {
  register_at(kSystCsrAddress) = 0;
  register_at(kSystRvrAddress) = kCounterMask;
  register_at(kSystCvrAddress) = 0;
  register_at(kSystCsrAddress) = kCsrEnable | kCsrClockSourceProcessor;
}

// The current count. A volatile load: the compiler keeps it in order with other volatile accesses
// and with asm volatile blocks that clobber memory, so the code measured stays between two reads.
[[nodiscard]] inline std::uint32_t now_ticks() { return register_at(kSystCvrAddress) & kCounterMask; }

// Ticks from `start_ticks` to `end_ticks`, two now_ticks() readings in that order. The counter
// counts down and wraps from 0 to 0xFFFFFF, so the difference is start - end modulo 2^24.
[[nodiscard]] constexpr std::uint32_t elapsed_ticks(std::uint32_t start_ticks, std::uint32_t end_ticks) {
  return (start_ticks - end_ticks) & kCounterMask;
}

[[nodiscard]] constexpr std::uint64_t ticks_to_instructions(std::uint64_t ticks) {
  return ticks * kInstructionsPerTick;
}

}  // namespace vforce::board::mps2::instruction_counter
