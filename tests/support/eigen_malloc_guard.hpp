// Eigen's own no-malloc guard for a test, its reports counted in release builds too (NDEBUG would
// compile eigen_assert out): include before any Eigen header, then call
// Eigen::internal::set_is_malloc_allowed(false) around what must not allocate.
#pragma once

#include <atomic>
#include <cstddef>

namespace vforce::testing {
inline std::atomic<std::size_t> eigen_violations{0};
}  // namespace vforce::testing

#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x) \
  do {                  \
    if (!(x)) vforce::testing::eigen_violations.fetch_add(1, std::memory_order_relaxed); \
  } while (false)
