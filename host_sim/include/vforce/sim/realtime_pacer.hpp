// The CAN devices' plant on the caller's clock (real-time mode, for a master that runs on the wall
// clock): it stands still until the first SYNC, then advances one period per period of the clock.
// Device time is the caller's clock, never running backwards. A host that falls more than
// kMaxCatchUp periods behind skips the rest (counted as overruns) rather than fall further behind.
#pragma once

#include <cstdint>
#include <optional>

namespace vforce::sim {

class RealtimePacer {
 public:
  static constexpr std::int64_t kMaxCatchUp = 100;  // periods per call of due()

  explicit RealtimePacer(std::int64_t period_ns) : period_ns_(period_ns) {}

  // The caller's clock (ns, monotonic); an earlier time than the last is ignored.
  void set_now(std::int64_t now_ns) {
    if (now_ns > now_ns_) now_ns_ = now_ns;
  }
  [[nodiscard]] std::int64_t now_ns() const { return now_ns_; }
  // The first SYNC: the plant's clock starts now.
  void start() {
    started_ = true;
    start_ns_ = now_ns_;
  }
  [[nodiscard]] bool started() const { return started_; }

  struct Due {
    std::int64_t periods = 0;   // to advance now (at most kMaxCatchUp)
    std::uint64_t skipped = 0;  // periods the plant skips (the host fell behind)
  };
  // The periods that came due by now; they count as done (the caller advances them).
  [[nodiscard]] Due due();
  // The periods due() gave since the last call (the SYNC's), then 0.
  [[nodiscard]] std::uint32_t take_periods_since_sync();
  // When the plant next advances (for a poll timeout); empty before start().
  [[nodiscard]] std::optional<std::int64_t> next_advance_ns() const;
  // Device time of a plant time (since the first SYNC).
  [[nodiscard]] std::int64_t device_time_of(std::int64_t sim_ns) const { return start_ns_ + sim_ns; }

 private:
  std::int64_t period_ns_;
  bool started_ = false;
  std::int64_t now_ns_ = 0;
  std::int64_t start_ns_ = 0;             // device time of the first SYNC
  std::int64_t periods_ = 0;              // accounted for since the first SYNC
  std::uint32_t periods_since_sync_ = 0;  // advanced since the last SYNC
};

}  // namespace vforce::sim
