// The board's self-test under QEMU (vforce-mps2-selftest on the M7, vforce-mps2-an385-selftest on
// the M3): semihosting output, floating point (float and double sqrt and division, correctly
// rounded: in hardware where the image is built for an FPU, whose access the start-up code must
// have granted; else libgcc's and newlib's soft-float), the text formatting, the SysTick
// instruction counter and the stack watermark. Exits 0 when everything holds, else 1 after saying
// what failed.
//
// The instruction counter. measure_nop_block_ticks<N>() reads SYST_CVR, runs exactly N `nop`s,
// reads it again. What it measures is D = the instructions from the first load to the second:
// N nops plus the first load itself plus anything the compiler scheduled between the loads
// (nothing, in the code GCC 12 emits at -O2/-O3: `ldr r3,[r2]; nop x N; ldr r0,[r2]`), so the
// expected overhead is 1 instruction. One reading is D quantised to 40 (a tick every 40
// instructions, at a phase that depends on everything run before): ticks * 40 is D rounded down
// or up to a multiple of 40. calibrate() pins D exactly: it calls the measurement 400 times in a
// loop of constant length P; when P and 40 are coprime the starting phase runs through all 40
// residues ten times, and the mean of ticks * 40 over the runs is then exactly D. P itself comes
// from the loop's total time (400 P instructions, known to +-0.1 per iteration). A few loop
// variants with 0..3 padding nops guarantee one with gcd(P, 40) = 1.
//
// Without -icount (run by hand three times, QEMU 7.2 TCG): the counter follows host time and the
// counts are meaningless and differ from run to run. The first 4000-nop reading was 172120 to
// 610520 "instructions" (QEMU translating the block), later ones 120 to 400 (TCG runs 4000 nops
// in a few 40 ns ticks of host time); this test then fails, as it should.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "instruction_counter.hpp"
#include "semihosting.hpp"
#include "stack_watermark.hpp"
#include "text_buffer.hpp"

#ifndef VFORCE_MPS2_MACHINE
#error "VFORCE_MPS2_MACHINE (the QEMU machine, a string literal) must be defined (boards/mps2/)"
#endif

namespace {

namespace board = vforce::board::mps2;
namespace counter = vforce::board::mps2::instruction_counter;

board::TextBuffer<240> g_line;
int g_failures = 0;

// `what` may be g_line's own text, so it is written as it is, not copied into g_line.
void fail(const char* what) {
  ++g_failures;
  board::semihosting::write0("FAIL ");
  board::semihosting::write0(what);
  board::semihosting::write0("\n");
}

bool same_text(const char* a, const char* b) {
  for (; *a != '\0' && *a == *b; ++a, ++b) {
  }
  return *a == *b;
}

// --- floating point --------------------------------------------------------------------------

// __ARM_FP: the compiler's FPU (the M7's FPv5); undefined for soft-float (the M3 has no FPU, and
// its image reads no FPU register).
#if defined(__ARM_FP)
constexpr bool kHasFpu = true;
#else
constexpr bool kHasFpu = false;
#endif

constexpr std::uintptr_t kCpacrAddress = 0xE000ED88u;
constexpr std::uint32_t kCpacrCp10Cp11FullAccess = 0xFu << 20;

void check_floating_point() {
  std::uint32_t cpacr = 0;
  if constexpr (kHasFpu) {
    cpacr = *reinterpret_cast<volatile std::uint32_t*>(kCpacrAddress);
  }
  // volatile inputs: the compiler must not fold the arithmetic at compile time.
  volatile double two = 2.0;
  volatile double three = 3.0;
  volatile float two_f = 2.0f;
  volatile float three_f = 3.0f;
  const double root_two = std::sqrt(two);
  const double one_third = 1.0 / three;
  const float root_two_f = std::sqrt(two_f);
  const float one_third_f = 1.0f / three_f;

  g_line.clear();
  if constexpr (kHasFpu) {
    g_line.append("fpu cpacr ").append_hex(cpacr);
  } else {
    g_line.append("soft-float (no FPU)");
  }
  g_line.append(" sqrt(2) ").append_fixed(root_two, 15);
  g_line.append(" 1/3 ").append_fixed(one_third, 15);
  g_line.append(" sqrtf(2) ").append_fixed(static_cast<double>(root_two_f), 8);
  g_line.append(" 1/3f ").append_fixed(static_cast<double>(one_third_f), 8).append_char('\n');
  g_line.flush();

  if (kHasFpu && (cpacr & kCpacrCp10Cp11FullAccess) != kCpacrCp10Cp11FullAccess) {
    fail("CPACR does not grant CP10/CP11 full access");
  }
  // IEEE sqrt and division are correctly rounded: the results equal the nearest double / float
  // to the true values, which is what these literals denote.
  if (root_two != 1.4142135623730951) {
    fail("double sqrt(2)");
  }
  if (one_third != 0.3333333333333333) {
    fail("double 1/3");
  }
  if (root_two_f != 1.41421354f) {
    fail("float sqrt(2)");
  }
  if (one_third_f != 0.333333343f) {
    fail("float 1/3");
  }
}

// --- text formatting -------------------------------------------------------------------------

void check_text_buffer() {
  struct FixedCase {
    double value;
    int decimals;
    const char* expected;
  };
  const FixedCase fixed_cases[] = {
      {0.0, 2, "0.00"},         {-2.5, 2, "-2.50"},  {0.999, 2, "1.00"},
      {3.14159, 0, "3"},        {1e-5, 3, "0.000"},  {12.0625, 4, "12.0625"},
      {std::nan(""), 2, "nan"}, {HUGE_VAL, 1, "inf"}, {-HUGE_VAL, 1, "-inf"},
      {2.5e20, 2, "2.50e+20"},
  };
  board::TextBuffer<64> text;
  for (const auto& test_case : fixed_cases) {
    text.clear();
    text.append_fixed(test_case.value, test_case.decimals);
    if (!same_text(text.c_str(), test_case.expected)) {
      g_line.clear();
      g_line.append("append_fixed gave ").append(text.c_str()).append(", expected ");
      g_line.append(test_case.expected);
      fail(g_line.c_str());
    }
  }
  text.clear();
  text.append_int(INT64_MIN).append_char(' ').append_uint(UINT64_MAX).append_char(' ');
  text.append_hex(0xCAFE01u);
  if (!same_text(text.c_str(), "-9223372036854775808 18446744073709551615 0x00cafe01")) {
    g_line.clear();
    g_line.append("append_int / append_uint / append_hex gave ").append(text.c_str());
    fail(g_line.c_str());
  }
  board::TextBuffer<4> small;
  small.append("abcdef");
  if (!small.truncated() || !same_text(small.c_str(), "abcd")) {
    fail("TextBuffer truncation");
  }
}

// --- instruction counter ---------------------------------------------------------------------

// Expected instructions between the two SYST_CVR loads besides the nops in an optimised build: the
// first load itself (see the top of this file); calibrate() confirms it on every run. At -O0
// now_ticks() is a call and the measurement carries its code: calibrate() measured 21 there, so
// at -O0 only the properties that hold for any constant overhead are checked.
constexpr std::uint32_t kMeasurementOverheadInstructions = 1;
#if defined(__OPTIMIZE__)
constexpr bool kOverheadKnown = true;
#else
constexpr bool kOverheadKnown = false;
#endif

template <int Nops>
[[gnu::noinline]] std::uint32_t measure_nop_block_ticks() {
  const std::uint32_t start_ticks = counter::now_ticks();
  asm volatile(".rept %c0\n\tnop\n\t.endr" : : "i"(Nops) : "memory");
  const std::uint32_t end_ticks = counter::now_ticks();
  return counter::elapsed_ticks(start_ticks, end_ticks);
}

struct Calibration {
  std::uint32_t first_ticks = 0;  // the first measurement on its own
  std::uint32_t min_ticks = 0;
  std::uint32_t max_ticks = 0;
  std::uint64_t sum_ticks = 0;
  std::uint32_t loop_ticks = 0;  // the whole loop
};

constexpr std::uint32_t kCalibrationRuns = 400;  // ten times the 40 phases

template <int Nops, int PadNops>
[[gnu::noinline]] Calibration calibrate() {
  Calibration result;
  result.min_ticks = counter::kCounterMask;
  const std::uint32_t loop_start_ticks = counter::now_ticks();
#pragma GCC unroll 1  // every iteration the same code, so the same length P
  for (std::uint32_t run = 0; run < kCalibrationRuns; ++run) {
    const std::uint32_t ticks = measure_nop_block_ticks<Nops>();
    if (run == 0) {
      result.first_ticks = ticks;
    }
    result.min_ticks = ticks < result.min_ticks ? ticks : result.min_ticks;
    result.max_ticks = ticks > result.max_ticks ? ticks : result.max_ticks;
    result.sum_ticks += ticks;
    asm volatile(".rept %c0\n\tnop\n\t.endr" : : "i"(PadNops) : "memory");
  }
  result.loop_ticks = counter::elapsed_ticks(loop_start_ticks, counter::now_ticks());
  return result;
}

constexpr std::uint64_t greatest_common_divisor(std::uint64_t a, std::uint64_t b) {
  while (b != 0) {
    const std::uint64_t remainder = a % b;
    a = b;
    b = remainder;
  }
  return a;
}

struct BlockResult {
  bool exact = false;                  // a loop variant with gcd(P, 40) = 1 was found
  std::uint64_t mean_instructions = 0;  // D
  std::uint64_t first_instructions = 0;
};

// Period P of a calibration loop, in instructions: its total time, 400 P plus a few entry
// instructions, to within one tick.
std::uint64_t loop_period_instructions(const Calibration& calibration) {
  const std::uint64_t total = counter::ticks_to_instructions(calibration.loop_ticks);
  return (total + kCalibrationRuns / 2) / kCalibrationRuns;
}

template <int Nops, int PadNops>
bool try_calibration(BlockResult& block, const char* name) {
  const Calibration calibration = calibrate<Nops, PadNops>();
  const std::uint64_t period = loop_period_instructions(calibration);
  const bool coprime = greatest_common_divisor(period, counter::kInstructionsPerTick) == 1;
  block.first_instructions = counter::ticks_to_instructions(calibration.first_ticks);
  // Mean of ticks * 40 over the runs (exact when coprime: sum * 40 / 400, an integer).
  block.mean_instructions =
      (counter::ticks_to_instructions(calibration.sum_ticks) + kCalibrationRuns / 2) /
      kCalibrationRuns;
  block.exact = coprime;

  g_line.clear();
  g_line.append(name).append(" first ").append_uint(block.first_instructions);
  g_line.append(" min ").append_uint(counter::ticks_to_instructions(calibration.min_ticks));
  g_line.append(" max ").append_uint(counter::ticks_to_instructions(calibration.max_ticks));
  g_line.append(" mean ").append_uint(block.mean_instructions);
  if (coprime) {
    g_line.append(" overhead ");
    g_line.append_int(static_cast<std::int64_t>(block.mean_instructions) - Nops);
  }
  g_line.append(" (loop pad ").append_uint(PadNops).append(" period ").append_uint(period);
  g_line.append(coprime ? " insns, coprime with 40: mean exact)\n"
                        : " insns, not coprime with 40: mean inexact, next pad)\n");
  g_line.flush();
  return coprime;
}

template <int Nops>
BlockResult measure_block(const char* name) {
  BlockResult block;
  if (try_calibration<Nops, 0>(block, name) || try_calibration<Nops, 1>(block, name) ||
      try_calibration<Nops, 2>(block, name) || try_calibration<Nops, 3>(block, name)) {
    return block;
  }
  return block;  // cannot happen: of P..P+3 one is odd and not a multiple of 5
}

std::uint64_t distance(std::uint64_t a, std::uint64_t b) { return a > b ? a - b : b - a; }

void check_instruction_counter() {
  counter::start();
  const BlockResult block_4000 = measure_block<4000>("nop4000_insns");
  const BlockResult block_8000 = measure_block<8000>("nop8000_insns");
  if (!block_4000.exact || !block_8000.exact) {
    fail("no calibration loop with a period coprime with 40");
    return;
  }

  // The overhead as calibrated (exact) for the 4000-nop block; the 8000-nop block must show the
  // same one, i.e. the calibrated difference is exactly 4000.
  const std::uint64_t overhead = block_4000.mean_instructions - 4000u;
  const std::uint64_t expected_4000 = 4000u + overhead;
  const std::uint64_t expected_8000 = 8000u + overhead;
  const std::uint64_t difference =
      distance(block_8000.first_instructions, block_4000.first_instructions);
  g_line.clear();
  g_line.append("nop_block_insns overhead ").append_uint(overhead);
  g_line.append(" (expected ").append_uint(kMeasurementOverheadInstructions);
  g_line.append(kOverheadKnown ? ")" : " when optimised; this build is -O0)");
  g_line.append(" quantum ").append_uint(counter::kInstructionsPerTick);
  g_line.append(" first readings 4000-nop ").append_uint(block_4000.first_instructions);
  g_line.append(" 8000-nop ").append_uint(block_8000.first_instructions);
  g_line.append(" difference ").append_uint(difference).append_char('\n');
  g_line.flush();

  if (kOverheadKnown && overhead != kMeasurementOverheadInstructions) {
    fail("calibrated overhead is not the expected one instruction");
  }
  if (block_8000.mean_instructions != expected_8000) {
    fail("calibrated 8000-nop block is not 8000 + the 4000-nop block's overhead");
  }
  if (distance(block_4000.first_instructions, expected_4000) > counter::kInstructionsPerTick) {
    fail("4000-nop reading not within one quantum of 4000 + overhead");
  }
  if (distance(block_8000.first_instructions, expected_8000) > counter::kInstructionsPerTick) {
    fail("8000-nop reading not within one quantum of 8000 + overhead");
  }
  if (distance(difference, 4000u) > counter::kInstructionsPerTick) {
    fail("8000-nop minus 4000-nop reading not 4000 +- 40");
  }
}

void report_stack() {
  const std::size_t used_bytes = board::stack_used_bytes();
  g_line.clear();
  g_line.append("stack_used_bytes ").append_uint(used_bytes);
  g_line.append(" of ").append_uint(board::stack_size_bytes()).append_char('\n');
  g_line.flush();
  if (used_bytes >= board::stack_size_bytes()) {
    fail("stack exhausted");
  }
}

}  // namespace

int main() {
  board::semihosting::write0("vforce " VFORCE_MPS2_MACHINE " selftest: semihosting write0 ok\n");
  check_floating_point();
  check_text_buffer();
  check_instruction_counter();
  report_stack();
  if (g_failures != 0) {
    g_line.clear();
    g_line.append("selftest: ").append_int(g_failures).append(" failure(s)\n");
    g_line.flush();
    return 1;
  }
  board::semihosting::write0("selftest: pass\n");
  return 0;
}
