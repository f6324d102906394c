// Whether this test build runs under AddressSanitizer (the debug preset): the tests that simulate
// minutes skip themselves there, since the release build runs the same code.
#pragma once

namespace vforce::testing {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

}  // namespace vforce::testing
