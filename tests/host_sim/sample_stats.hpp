// For the sensor models' tests: the mean and sample standard deviation of a set of draws, and the
// nanoseconds of a millisecond (the models take integer times in ns).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace vforce::sim::testing {

inline constexpr std::int64_t kNsPerMs = 1'000'000;

struct SampleStats {
  double mean = 0.0;
  double std_dev = 0.0;
};

inline SampleStats stats_of(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  double sum_sq = 0.0;
  for (const double v : values) sum_sq += (v - mean) * (v - mean);
  return {mean, std::sqrt(sum_sq / static_cast<double>(values.size() - 1))};
}

}  // namespace vforce::sim::testing
