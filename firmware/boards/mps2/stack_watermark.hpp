// How deep the stack ever went. The reset handler paints the stack, from its bottom up to a
// margin below the SP it runs on, with kStackPaintWord (startup.cpp); a word the program has used
// no longer holds the pattern (unless it happened to store exactly that value, which makes the
// estimate low by at most that run of words). Scanning up from the bottom for the first
// non-pattern word gives the high-water mark. Cheap enough to call at the end of a test; not meant
// for the control loop.
#pragma once

#include <cstddef>
#include <cstdint>

// Placed by mps2.ld.
extern "C" std::uint32_t __vforce_stack_bottom[];
extern "C" std::uint32_t __vforce_stack_top[];

namespace vforce::board::mps2 {

// Not a plausible pointer, float or small integer, so real data rarely matches it.
inline constexpr std::uint32_t kStackPaintWord = 0xDEADBEEFu;

// Words just below the reset handler's SP that are not painted: the reset handler's own frame
// and the painting loop's. They count as used, so the watermark never reads less than this.
inline constexpr std::size_t kStackPaintMarginBytes = 128;

[[nodiscard]] inline std::size_t stack_size_bytes() {
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(__vforce_stack_top) -
                                  reinterpret_cast<std::uintptr_t>(__vforce_stack_bottom));
}

// Bytes of the stack that were ever written (from the top down to the deepest point reached).
// Equal to stack_size_bytes() means the stack was exhausted and probably overflowed into .bss.
[[nodiscard]] inline std::size_t stack_used_bytes() {
  // Addresses as integers: the two symbols are different objects to the compiler.
  const std::uintptr_t bottom_address = reinterpret_cast<std::uintptr_t>(__vforce_stack_bottom);
  const std::uintptr_t top_address = reinterpret_cast<std::uintptr_t>(__vforce_stack_top);
  std::uintptr_t address = bottom_address;
  while (address < top_address &&
         *reinterpret_cast<const volatile std::uint32_t*>(address) == kStackPaintWord) {
    address += sizeof(std::uint32_t);
  }
  return static_cast<std::size_t>(top_address - address);
}

// Paints the stack again from its bottom up to a little below the current stack pointer, and
// returns that stack pointer: after a stretch of code, depth_below(sp) is the most that stretch
// (and what it called) used below sp, however deep earlier code went.
[[nodiscard]] inline std::uintptr_t repaint_below_current_sp() {
  std::uintptr_t sp = 0;
  asm volatile("mov %0, sp" : "=r"(sp));
  const std::uintptr_t end = sp - kStackPaintMarginBytes;
  for (std::uintptr_t address = reinterpret_cast<std::uintptr_t>(__vforce_stack_bottom); address < end;
       address += sizeof(std::uint32_t)) {
    *reinterpret_cast<volatile std::uint32_t*>(address) = kStackPaintWord;
  }
  return sp;
}
[[nodiscard]] inline std::size_t depth_below(std::uintptr_t sp) {
  const std::size_t used = stack_used_bytes();
  const auto above = static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(__vforce_stack_top) - sp);
  return used > above ? used - above : 0;
}

}  // namespace vforce::board::mps2
