// The few C and C++ run-time hooks a bare-metal image needs, so that none of them pulls in
// newlib's stdio or malloc or ends in a hang:
// - _exit: newlib's abort() ends in _exit; nosys's version spins forever. Here it ends the
//   program by semihosting with the status.
// - __cxa_pure_virtual: called if a pure virtual function is called (HAL interfaces are pure
//   virtual). libstdc++'s version calls std::terminate, whose verbose handler prints with stdio.
// - __cxa_atexit / __aeabi_atexit and __dso_handle: a static object with a destructor registers
//   it at construction. The program never returns from main (semihosting ends it), so there is
//   nothing to run at exit and nothing to store; newlib's atexit list could otherwise allocate.
//   __dso_handle normally comes from crtbegin.o, which -nostartfiles leaves out.
#include "semihosting.hpp"

namespace {
constexpr int kPureVirtualCallExitStatus = 99;
}

extern "C" {

[[noreturn]] void _exit(int status) { vforce::board::mps2::semihosting::exit(status); }

[[noreturn]] void __cxa_pure_virtual() {
  vforce::board::mps2::semihosting::write0("vforce: pure virtual function called\n");
  vforce::board::mps2::semihosting::exit(kPureVirtualCallExitStatus);
}

int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }
int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }

void* __dso_handle = nullptr;

}  // extern "C"
