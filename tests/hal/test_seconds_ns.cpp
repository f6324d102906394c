// The checked seconds → nanoseconds conversion: exact where it converts, refused beyond int64.
#include <gtest/gtest.h>

#include <limits>

#include "vforce/hal/seconds_ns.hpp"

namespace vforce::hal {
namespace {

TEST(SecondsToNs, ConvertsWithinTheRangeOfInt64Nanoseconds) {
  EXPECT_EQ(seconds_to_ns(0.0), 0);
  EXPECT_EQ(seconds_to_ns(1.5), 1'500'000'000);
  EXPECT_EQ(seconds_to_ns(-0.001), -1'000'000);
  EXPECT_EQ(seconds_to_ns(1e-9), 1);
  EXPECT_EQ(seconds_to_ns(9.2e9), std::int64_t{9'200'000'000'000'000'000});
  EXPECT_EQ(seconds_to_ns(-9.2e9), -std::int64_t{9'200'000'000'000'000'000});
}

TEST(SecondsToNs, RefusesWhatInt64NanosecondsCannotHold) {
  for (const double s : {9.3e9, 1e10, -1e10, 1e308, std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_FALSE(seconds_to_ns(s).has_value()) << s;
  }
}

}  // namespace
}  // namespace vforce::hal
