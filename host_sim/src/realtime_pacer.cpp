#include "vforce/sim/realtime_pacer.hpp"

namespace vforce::sim {

RealtimePacer::Due RealtimePacer::due() {
  Due d;
  if (!started_) return d;
  d.periods = (now_ns_ - start_ns_) / period_ns_ - periods_;
  if (d.periods > kMaxCatchUp) {
    // Catching up would only make the next call later still: skip, and say so.
    d.skipped = static_cast<std::uint64_t>(d.periods - kMaxCatchUp);
    periods_ += d.periods - kMaxCatchUp;
    d.periods = kMaxCatchUp;
  }
  if (d.periods > 0) {
    periods_ += d.periods;
    periods_since_sync_ += static_cast<std::uint32_t>(d.periods);
  }
  return d;
}

std::uint32_t RealtimePacer::take_periods_since_sync() {
  const std::uint32_t periods = periods_since_sync_;
  periods_since_sync_ = 0;
  return periods;
}

std::optional<std::int64_t> RealtimePacer::next_advance_ns() const {
  if (!started_) return std::nullopt;
  return start_ns_ + (periods_ + 1) * period_ns_;
}

}  // namespace vforce::sim
