// The range analysis behind the fixed-point format: a probe that records, for every named value
// of the control step (control/step_signals.hpp), its smallest and largest element and its
// smallest nonzero magnitude, over every step of the runs it watches.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "vforce/control/step_signals.hpp"

namespace vforce::sim {

struct SignalRange {
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  double smallest_magnitude = std::numeric_limits<double>::infinity();  // of the nonzero values
  std::uint64_t values = 0;

  void add(double v) {
    min = v < min ? v : min;
    max = v > max ? v : max;
    const double magnitude = std::fabs(v);
    if (magnitude > 0.0 && magnitude < smallest_magnitude) smallest_magnitude = magnitude;
    ++values;
  }
  void merge(const SignalRange& other) {
    min = other.min < min ? other.min : min;
    max = other.max > max ? other.max : max;
    smallest_magnitude = other.smallest_magnitude < smallest_magnitude ? other.smallest_magnitude : smallest_magnitude;
    values += other.values;
  }
  [[nodiscard]] double largest_magnitude() const { return values == 0 ? 0.0 : std::fmax(std::fabs(min), std::fabs(max)); }
};

class RangeProbe {
 public:
  template <typename Value>
  void operator()(control::StepSignal signal, const Value& value) {
    SignalRange& range = ranges_[static_cast<std::size_t>(signal)];
    if constexpr (std::is_base_of_v<Eigen::DenseBase<Value>, Value>) {
      for (Eigen::Index i = 0; i < value.size(); ++i) range.add(static_cast<double>(value.data()[i]));
    } else {
      range.add(static_cast<double>(value));
    }
  }
  void merge(const RangeProbe& other) {
    for (std::size_t i = 0; i < ranges_.size(); ++i) ranges_[i].merge(other.ranges_[i]);
  }
  [[nodiscard]] const SignalRange& range(control::StepSignal signal) const {
    return ranges_[static_cast<std::size_t>(signal)];
  }

 private:
  std::array<SignalRange, control::kStepSignalCount> ranges_{};
};

}  // namespace vforce::sim
