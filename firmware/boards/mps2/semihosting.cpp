// Ending the program by semihosting so that main's return value becomes QEMU's exit status, which
// is what ctest looks at.
#include "semihosting.hpp"

namespace vforce::board::mps2::semihosting {

void exit(int status) {
  // SYS_EXIT_EXTENDED carries a subcode: QEMU exits with it as its status. On AArch32 its
  // argument is a pointer to the two-word block (plain SYS_EXIT takes the reason by value and
  // has no room for a status). static: the block must stay valid while the host reads it, and
  // nothing here should depend on how deep the stack is when a fault handler calls this.
  static std::uint32_t block[2];
  block[0] = kAdpStoppedApplicationExit;
  block[1] = static_cast<std::uint32_t>(status);
  call(kSysExitExtended, block);

  // Only reached if the host does not implement SYS_EXIT_EXTENDED. Plain SYS_EXIT still keeps
  // pass and fail apart: QEMU exits 0 for ApplicationExit and 1 for any other reason.
  call(kSysExit, reinterpret_cast<const void*>(static_cast<std::uintptr_t>(
                     status == 0 ? kAdpStoppedApplicationExit : kAdpStoppedRunTimeErrorUnknown)));

  // No semihosting at all: stop here; the test's timeout reports it.
  for (;;) {
    asm volatile("wfi");
  }
}

}  // namespace vforce::board::mps2::semihosting
