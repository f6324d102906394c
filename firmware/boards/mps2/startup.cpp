// Vector table, reset handler and exception reporting for QEMU's MPS2 boards: the mps2-an500
// (Cortex-M7, FPv5-D16) and the mps2-an385 (Cortex-M3, no FPU).
//
// Written in C++ with two small naked functions instead of an assembly file, so that a project
// whose only language is CXX can build the image (no ASM or C language to enable).
//
// Reset: the core loads SP from word 0 of the vector table and jumps to word 1. Where the image is
// built for an FPU (__ARM_FP defined: the M7's FPv5), the reset handler enables it before anything
// else (code compiled for FPv5 may use VFP registers anywhere, and the first floating-point
// instruction with CP10/CP11 disabled is a UsageFault); a soft-float image (the M3 has no FPU to
// enable) leaves CPACR alone. Then it copies .data, zeroes .bss, paints the stack, runs the static
// constructors, calls main and ends the program by semihosting with main's return value as QEMU's
// exit status.
//
// Every other exception (NMI, the faults, SVC, PendSV, SysTick, any interrupt) goes to one
// reporter unless the application defines the CMSIS-named handler itself (they are weak aliases):
// it prints which exception it was, the fault status registers and the stacked PC, and exits
// with status 100 + exception number. Never a hang: a test that faults fails at once.
#include <array>
#include <cstddef>
#include <cstdint>

#include "semihosting.hpp"
#include "stack_watermark.hpp"
#include "text_buffer.hpp"

namespace {

using Handler = void (*)();

constexpr std::size_t kSystemExceptionCount = 16;  // entry 0 is the initial SP, 1..15 handlers
constexpr std::size_t kExternalInterruptCount = 32;  // QEMU's mps2-an385/an500 NVIC (num-irq 32)

// System Control Block registers (Armv7-M ARM, B3.2).
constexpr std::uintptr_t kScbVtorAddress = 0xE000ED08u;
constexpr std::uintptr_t kScbShcsrAddress = 0xE000ED24u;
constexpr std::uintptr_t kScbCfsrAddress = 0xE000ED28u;
constexpr std::uintptr_t kScbHfsrAddress = 0xE000ED2Cu;
constexpr std::uintptr_t kScbMmfarAddress = 0xE000ED34u;
constexpr std::uintptr_t kScbBfarAddress = 0xE000ED38u;
// SHCSR: let MemManage, BusFault and UsageFault be taken as themselves instead of escalating to
// HardFault, so the report names the actual fault.
constexpr std::uint32_t kShcsrFaultEnables = (1u << 16) | (1u << 17) | (1u << 18);

constexpr std::uintptr_t kRamStartAddress = 0x20000000u;
constexpr std::uintptr_t kRamEndAddress = 0x20400000u;

// Exit status of a program ended by an exception: 100 + exception number (HardFault 103,
// UsageFault 106, IRQ n 116 + n), distinct from main's own small failure codes and below 128
// (which a shell reserves for "killed by signal").
constexpr int kExceptionExitStatusBase = 100;

volatile std::uint32_t& register_at(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

const char* exception_name(std::uint32_t exception_number) {
  switch (exception_number) {
    case 2: return "NMI";
    case 3: return "HardFault";
    case 4: return "MemManage";
    case 5: return "BusFault";
    case 6: return "UsageFault";
    case 11: return "SVCall";
    case 12: return "DebugMonitor";
    case 14: return "PendSV";
    case 15: return "SysTick";
    default: return exception_number >= kSystemExceptionCount ? "IRQ" : "reserved exception";
  }
}

// Static: a fault may come while the stack is nearly exhausted.
vforce::board::mps2::TextBuffer<200> g_fault_line;

}  // namespace

// Placed by mps2.ld.
extern "C" std::uint32_t __vforce_data_load[];
extern "C" std::uint32_t __vforce_data_start[];
extern "C" std::uint32_t __vforce_data_end[];
extern "C" std::uint32_t __vforce_bss_start[];
extern "C" std::uint32_t __vforce_bss_end[];
extern "C" Handler __preinit_array_start[];
extern "C" Handler __preinit_array_end[];
extern "C" Handler __init_array_start[];
extern "C" Handler __init_array_end[];

// The application's `int main()`. C++ forbids calling ::main from the program; binding another
// name to the symbol `main` (a GNU asm label) calls the same function without naming it.
extern "C" int vforce_application_main() __asm__("main");

extern "C" {

// Reset, part 1, before any compiled code: CPACR (0xE000ED88) |= full access to CP10 and CP11
// (bits 20..23), then DSB so the write has completed and ISB so the following instructions are
// fetched with the FPU enabled. Naked, in asm: the compiler may not emit a single VFP instruction
// before this has run (in a C++ function it could, e.g. to move 64-bit values). Without an FPU
// only the branch remains.
[[gnu::naked]] void vforce_reset_handler() {
  asm volatile(
#if defined(__ARM_FP)
      "movw r0, #0xED88\n\t"
      "movt r0, #0xE000\n\t"
      "ldr r1, [r0]\n\t"
      "orr r1, r1, #0x00F00000\n\t"
      "str r1, [r0]\n\t"
      "dsb\n\t"
      "isb\n\t"
#endif
      "b vforce_reset_continue");
}

// Reset, part 2: the C++ run-time environment, then main. used: only the asm above calls it.
[[gnu::used, noreturn]] void vforce_reset_continue() {
  register_at(kScbVtorAddress) = 0;  // the table is at 0x0 (mps2.ld); also after a warm start
  register_at(kScbShcsrAddress) = register_at(kScbShcsrAddress) | kShcsrFaultEnables;

  // Integer addresses: the linker symbols are distinct objects to the compiler, and comparing
  // pointers into different objects is not something to let the optimiser reason about.
  const auto data_end = reinterpret_cast<std::uintptr_t>(__vforce_data_end);
  const std::uint32_t* source = __vforce_data_load;
  for (auto destination = reinterpret_cast<std::uintptr_t>(__vforce_data_start);
       destination < data_end; destination += sizeof(std::uint32_t)) {
    *reinterpret_cast<std::uint32_t*>(destination) = *source;
    ++source;
  }
  const auto bss_end = reinterpret_cast<std::uintptr_t>(__vforce_bss_end);
  for (auto destination = reinterpret_cast<std::uintptr_t>(__vforce_bss_start);
       destination < bss_end; destination += sizeof(std::uint32_t)) {
    *reinterpret_cast<std::uint32_t*>(destination) = 0;
  }

  // Paint the stack from its bottom up to a margin below the SP this function runs on (its own
  // frame and anything above must not be overwritten). Volatile stores: a plain loop could be
  // turned into a library call whose frame would sit right in the painted range.
  std::uintptr_t stack_pointer = 0;
  asm volatile("mov %0, sp" : "=r"(stack_pointer));
  const std::uintptr_t paint_end = stack_pointer - vforce::board::mps2::kStackPaintMarginBytes;
  for (auto word = reinterpret_cast<std::uintptr_t>(__vforce_stack_bottom); word < paint_end;
       word += sizeof(std::uint32_t)) {
    *reinterpret_cast<volatile std::uint32_t*>(word) = vforce::board::mps2::kStackPaintWord;
  }

  for (Handler* entry = __preinit_array_start; entry != __preinit_array_end; ++entry) {
    (*entry)();
  }
  for (Handler* entry = __init_array_start; entry != __init_array_end; ++entry) {
    (*entry)();
  }

  vforce::board::mps2::semihosting::exit(vforce_application_main());
}

// Every exception but reset, part 1: hand the reporter the exception frame (on MSP or PSP, as
// EXC_RETURN bit 2 in LR says) and EXC_RETURN itself. Naked: nothing may be pushed first, so r0
// points at the frame the hardware stacked (r0-r3, r12, lr, pc, xpsr).
[[gnu::naked]] void vforce_exception_entry() noexcept {
  asm volatile(
      "tst lr, #4\n\t"
      "ite eq\n\t"
      "mrseq r0, msp\n\t"
      "mrsne r0, psp\n\t"
      "mov r1, lr\n\t"
      "b vforce_exception_report");
}

// Part 2: which exception (IPSR), the fault status and address registers, the stacked PC, LR and
// xPSR when the frame lies in RAM (a wild SP would fault again here), then exit.
[[gnu::used, noreturn]] void vforce_exception_report(const std::uint32_t* frame,
                                                      std::uint32_t exc_return) {
  std::uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  const std::uint32_t exception_number = ipsr & 0x1FFu;

  auto& line = g_fault_line;
  line.clear();
  line.append("vforce: exception ").append(exception_name(exception_number));
  if (exception_number >= kSystemExceptionCount) {
    line.append_char(' ').append_uint(exception_number - kSystemExceptionCount);
  }
  line.append(" (").append_uint(exception_number).append(")");
  line.append(" CFSR ").append_hex(register_at(kScbCfsrAddress));
  line.append(" HFSR ").append_hex(register_at(kScbHfsrAddress));
  line.append(" MMFAR ").append_hex(register_at(kScbMmfarAddress));
  line.append(" BFAR ").append_hex(register_at(kScbBfarAddress));
  line.append(" EXC_RETURN ").append_hex(exc_return);
  const auto frame_address = reinterpret_cast<std::uintptr_t>(frame);
  if (frame_address >= kRamStartAddress && frame_address + 32u <= kRamEndAddress &&
      frame_address % 4u == 0) {
    line.append(" PC ").append_hex(frame[6]).append(" LR ").append_hex(frame[5]);
    line.append(" xPSR ").append_hex(frame[7]);
  } else {
    line.append(" SP ").append_hex(static_cast<std::uint32_t>(frame_address)).append(" (bad)");
  }
  line.append_char('\n');
  line.flush();
  vforce::board::mps2::semihosting::exit(kExceptionExitStatusBase +
                                         static_cast<int>(exception_number));
}

// CMSIS names, weak: an application that defines, say, SysTick_Handler gets it in the table.
void NMI_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void HardFault_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void MemManage_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void BusFault_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void UsageFault_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void SVC_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void DebugMon_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void PendSV_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void SysTick_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));
void Default_Handler() noexcept __attribute__((weak, alias("vforce_exception_entry")));

}  // extern "C"

namespace {

struct VectorTable {
  const void* initial_stack_pointer;
  std::array<Handler, kSystemExceptionCount - 1> system_handlers;
  std::array<Handler, kExternalInterruptCount> interrupt_handlers;
};

constexpr std::array<Handler, kExternalInterruptCount> all_default_interrupts() {
  std::array<Handler, kExternalInterruptCount> handlers{};
  for (auto& handler : handlers) {
    handler = Default_Handler;
  }
  return handlers;
}

// In section .vectors, which mps2.ld places first in flash (KEEP). used: nothing refers
// to it by name.
[[gnu::section(".vectors"), gnu::used]] const VectorTable g_vector_table = {
    __vforce_stack_top,
    {
        vforce_reset_handler,  // 1 Reset
        NMI_Handler,           // 2
        HardFault_Handler,     // 3
        MemManage_Handler,     // 4
        BusFault_Handler,      // 5
        UsageFault_Handler,    // 6
        nullptr,               // 7..10 reserved
        nullptr,
        nullptr,
        nullptr,
        SVC_Handler,       // 11
        DebugMon_Handler,  // 12
        nullptr,           // 13 reserved
        PendSV_Handler,    // 14
        SysTick_Handler,   // 15
    },
    all_default_interrupts(),
};

static_assert(sizeof(VectorTable) == (kSystemExceptionCount + kExternalInterruptCount) * 4,
              "the vector table is one word per entry, no padding");

}  // namespace
