// An in-process CAN bus for the tests and the host simulator: a fixed number of endpoints, each a
// CanTransport, with injected time and seeded, deterministic fault injection.
//
// - send() on one endpoint delivers the frame at once to the receive queue of every OTHER open
//   endpoint whose filters accept it (as SocketCAN does: a socket does not see its own frames).
// - Time is injected: set_time_ns(t). A frame delivered now carries the bus time as timestamp_ns;
//   the bus never reads a clock.
// - A full receive queue drops the frame for that endpoint and counts one rx overrun there
//   (Endpoint::rx_overruns(), like SO_RXQ_OVFL on SocketCAN); it is not an error frame.
// - FD frames reach only endpoints opened with fd = true. A classic endpoint never sees them and
//   counts nothing (a CAN_RAW socket without CAN_RAW_FD_FRAMES behaves so). A classic endpoint
//   refuses to send an FD frame (kInvalidFrame).
// - A bus-off endpoint (set_bus_off) neither sends (kBusOff) nor receives (frames on the bus are
//   not delivered to it; those already queued stay readable).
//
// Fault injection acts on the wire, once per frame sent, before delivery: the FIRST rule (in the
// order added) whose (frame.id & mask) == (id & mask) matches the frame (either id format) decides.
// For each matched frame five uniform numbers are drawn from one SplitMix64 stream, always in this
// order and always all five: drop, corrupt, duplicate, delay, reorder (a number u in [0, 1) with
// 53 bits hits when u < probability: probability 0 never, 1 always). Then:
//   1. drop: nobody receives the frame;
//   2. corrupt: one more draw picks either one bit of the data to flip, or (for a frame with no
//      data bytes, a remote frame, or half of the draws otherwise) a different valid length
//      (bytes past the old length read 0). The frame stays is_valid();
//   3. duplicate: the (possibly corrupted) frame is delivered twice;
//   4. delay: the frame (both copies) is held for delay_ns of bus time and delivered by the
//      set_time_ns() call that reaches send time + delay_ns, stamped with that due time, in
//      order of due time (then send order). Frames sent meanwhile pass it: delays reorder;
//   5. reorder: the frame is held until the next frame of the same rule that is delivered at once
//      (neither dropped nor delayed), which then goes first, followed by the held one (whose
//      own reorder draw is then ignored). flush_held_frames() / clear_fault_rules() deliver a
//      frame still held.
// Same seed and same call sequence → same outcome, on every platform (integer arithmetic and
// exact IEEE-754 comparisons only).
//
// Not thread-safe: one thread drives the bus and all its endpoints (the simulator's lockstep loop).
// No heap: all storage is in the object (its size grows with Endpoints × QueueDepth; put big
// buses in static storage or a test fixture, not on a small stack). No exceptions, no clock.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "vforce/hal/can/can_frame.hpp"
#include "vforce/hal/can/can_transport.hpp"

namespace vforce::hal {

// SplitMix64 (Steele, Lea, Flood 2014): a 64-bit generator with a 64-bit state, the same numbers
// on every platform.
class SplitMix64 {
 public:
  constexpr explicit SplitMix64(std::uint64_t seed = 0) : state_(seed) {}

  [[nodiscard]] constexpr std::uint64_t next() {
    state_ += 0x9E37'79B9'7F4A'7C15u;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58'476D'1CE4'E5B9u;
    z = (z ^ (z >> 27)) * 0x94D0'49BB'1331'11EBu;
    return z ^ (z >> 31);
  }

  // Uniform in [0, 1): the top 53 bits, exactly representable as a double.
  [[nodiscard]] constexpr double next_unit() {
    return static_cast<double>(next() >> 11) * (1.0 / 9'007'199'254'740'992.0);  // 2^-53
  }

  // In [0, bound) for bound > 0 (modulo: bias below 2^-40 for the small bounds used here); 0 for
  // bound 0.
  [[nodiscard]] constexpr std::uint64_t next_below(std::uint64_t bound) {
    return bound == 0 ? 0 : next() % bound;
  }

 private:
  std::uint64_t state_;
};

// A first-in first-out queue of at most Capacity items, stored in place.
template <typename T, std::size_t Capacity>
class FixedRing {
  static_assert(Capacity > 0, "FixedRing needs a capacity of at least 1");

 public:
  // Appends a copy; false (and nothing changes) when full.
  [[nodiscard]] bool push(const T& item) {
    if (size_ == Capacity) return false;
    items_[(head_ + size_) % Capacity] = item;
    ++size_;
    return true;
  }
  // Removes the oldest into out; false (out untouched) when empty.
  [[nodiscard]] bool pop(T& out) {
    if (size_ == 0) return false;
    out = items_[head_];
    head_ = (head_ + 1) % Capacity;
    --size_;
    return true;
  }
  void clear() {
    head_ = 0;
    size_ = 0;
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] bool full() const { return size_ == Capacity; }
  [[nodiscard]] static constexpr std::size_t capacity() { return Capacity; }

 private:
  std::array<T, Capacity> items_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

// The CanFilter rule of can_transport.hpp: the formats match and (frame.id & mask) == (id & mask),
// the mask limited to the identifier bits of the format (as the SocketCAN backend programs it).
[[nodiscard]] constexpr bool can_filter_accepts(const CanFilter& filter, const CanFrame& frame) {
  if (filter.extended != frame.extended) return false;
  const std::uint32_t mask =
      filter.mask & (frame.extended ? kCanExtendedIdMask : kCanStandardIdMask);
  return (frame.id & mask) == (filter.id & mask);
}

// A fault injection rule. Probabilities are in [0, 1]; see the file comment for the order.
struct CanFaultRule {
  std::uint32_t id = 0;    // matches when (frame.id & mask) == (id & mask), either id format
  std::uint32_t mask = 0;  // 0: every frame
  double drop_probability = 0.0;
  double corrupt_probability = 0.0;
  double duplicate_probability = 0.0;
  double delay_probability = 0.0;
  std::int64_t delay_ns = 0;  // bus time a delayed frame is held, >= 0
  double reorder_probability = 0.0;
};

// What one rule has done so far.
struct CanFaultCounters {
  std::uint64_t matched = 0;     // frames the rule decided for
  std::uint64_t dropped = 0;     // frames nobody received
  std::uint64_t corrupted = 0;   // frames altered (one bit or the length)
  std::uint64_t duplicated = 0;  // frames delivered twice
  std::uint64_t delayed = 0;     // frames held for delay_ns (counted once even when duplicated)
  std::uint64_t reordered = 0;   // frames held back to be swapped with the rule's next frame
  std::uint64_t delay_overflows = 0;  // copies lost because all DelayCapacity slots were in use
};

// Endpoints: how many transports share the bus. QueueDepth: each endpoint's receive queue, in
// frames. MaxFaultRules: rules at once. DelayCapacity: delayed frames (copies) held bus-wide.
template <std::size_t Endpoints, std::size_t QueueDepth, std::size_t MaxFaultRules = 8,
          std::size_t DelayCapacity = 64>
class VirtualCanBus {
  static_assert(Endpoints >= 1, "a bus needs at least one endpoint");
  static_assert(QueueDepth >= 1, "each receive queue needs room for at least one frame");
  static_assert(MaxFaultRules >= 1, "room for at least one fault rule");
  static_assert(DelayCapacity >= 1, "room for at least one delayed frame");

 public:
  static constexpr std::size_t kEndpoints = Endpoints;
  static constexpr std::size_t kQueueDepth = QueueDepth;
  static constexpr std::size_t kMaxFaultRules = MaxFaultRules;
  static constexpr std::size_t kDelayCapacity = DelayCapacity;

  // One node on the bus. Obtained from VirtualCanBus::endpoint(); opened by VirtualCanBus::open().
  class Endpoint final : public CanTransport {
   public:
    Endpoint() = default;
    Endpoint(const Endpoint&) = delete;
    Endpoint& operator=(const Endpoint&) = delete;

    // Delivers the frame to the other endpoints (through the fault rules). Returns kOk, kNotOpen,
    // kInvalidFrame (fails is_valid(), or FD on a classic endpoint; nothing is sent) or kBusOff
    // (this endpoint's controller is bus-off; nothing is sent). Never kWouldBlock (delivery is
    // instant; a full receiver counts an overrun instead) nor kIoError.
    [[nodiscard]] CanStatus send(const CanFrame& frame) override {
      if (!open_) return CanStatus::kNotOpen;
      if (!is_valid(frame) || (frame.fd && !fd_)) return CanStatus::kInvalidFrame;
      if (state_ == CanBusState::kBusOff) return CanStatus::kBusOff;
      bus_->transmit(index_, frame);
      return CanStatus::kOk;
    }

    // Takes the oldest queued frame. Returns kOk, kWouldBlock (queue empty) or kNotOpen.
    [[nodiscard]] CanStatus receive(CanFrame& out) override {
      if (!open_) return CanStatus::kNotOpen;
      return queue_.pop(out) ? CanStatus::kOk : CanStatus::kWouldBlock;
    }

    // Replaces the filters (count 0: accept all); frames already queued stay. Returns kOk,
    // kNotOpen or kInvalidArgument (count > kCanMaxFilters, or filters null with count > 0;
    // the filters in force are kept).
    [[nodiscard]] CanStatus set_filters(const CanFilter* filters, std::size_t count) override {
      if (!open_) return CanStatus::kNotOpen;
      if (count > kCanMaxFilters || (filters == nullptr && count > 0))
        return CanStatus::kInvalidArgument;
      for (std::size_t i = 0; i < count; ++i) filters_[i] = filters[i];
      filter_count_ = count;
      return CanStatus::kOk;
    }

    // The simulated controller's state (set_bus_off / set_bus_state), open or not.
    [[nodiscard]] CanBusState bus_state() const override { return state_; }
    // State changes seen while open (each one an error frame), since open().
    [[nodiscard]] std::uint64_t error_frames() const override { return error_frames_; }

    // Frames dropped because the receive queue was full, since open().
    [[nodiscard]] std::uint64_t rx_overruns() const { return rx_overruns_; }
    // Frames waiting in the receive queue.
    [[nodiscard]] std::size_t pending_frames() const { return queue_.size(); }
    [[nodiscard]] bool is_open() const { return open_; }
    [[nodiscard]] bool fd_enabled() const { return fd_; }
    [[nodiscard]] std::size_t index() const { return index_; }

   private:
    friend class VirtualCanBus;

    [[nodiscard]] bool accepts(const CanFrame& frame) const {
      if (!open_ || state_ == CanBusState::kBusOff) return false;
      if (frame.fd && !fd_) return false;
      if (filter_count_ == 0) return true;
      for (std::size_t i = 0; i < filter_count_; ++i) {
        if (can_filter_accepts(filters_[i], frame)) return true;
      }
      return false;
    }

    VirtualCanBus* bus_ = nullptr;
    std::size_t index_ = 0;
    bool open_ = false;
    bool fd_ = false;
    CanBusState state_ = CanBusState::kErrorActive;
    std::uint64_t error_frames_ = 0;
    std::uint64_t rx_overruns_ = 0;
    std::array<CanFilter, kCanMaxFilters> filters_{};
    std::size_t filter_count_ = 0;
    FixedRing<CanFrame, QueueDepth> queue_;
  };

  explicit VirtualCanBus(std::uint64_t seed = 0) : rng_(seed) {
    for (std::size_t i = 0; i <= Endpoints; ++i) {
      endpoints_[i].bus_ = this;
      endpoints_[i].index_ = i;
    }
  }
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;

  // Endpoint `index`. An index >= Endpoints gives a stand-in that is never open (every call
  // returns kNotOpen), so a bad index cannot reach outside the bus.
  [[nodiscard]] Endpoint& endpoint(std::size_t index) {
    return endpoints_[index < Endpoints ? index : Endpoints];
  }
  [[nodiscard]] const Endpoint& endpoint(std::size_t index) const {
    return endpoints_[index < Endpoints ? index : Endpoints];
  }

  // Connects endpoint `index` (fd: it may send and receive FD frames), with an empty queue, no
  // filters and zeroed counters; its controller state is kept. Returns kOk or kInvalidArgument
  // (index >= Endpoints, or already open).
  [[nodiscard]] CanStatus open(std::size_t index, bool fd) {
    if (index >= Endpoints || endpoints_[index].open_) return CanStatus::kInvalidArgument;
    Endpoint& e = endpoints_[index];
    e.queue_.clear();
    e.filter_count_ = 0;
    e.error_frames_ = 0;
    e.rx_overruns_ = 0;
    e.fd_ = fd;
    e.open_ = true;
    return CanStatus::kOk;
  }

  // Disconnects endpoint `index` and discards its queue. Returns kOk, kNotOpen or
  // kInvalidArgument (index >= Endpoints).
  [[nodiscard]] CanStatus close(std::size_t index) {
    if (index >= Endpoints) return CanStatus::kInvalidArgument;
    if (!endpoints_[index].open_) return CanStatus::kNotOpen;
    endpoints_[index].open_ = false;
    endpoints_[index].queue_.clear();
    return CanStatus::kOk;
  }

  // Advances the bus time and delivers every delayed frame due at or before t_ns. Returns kOk or
  // kInvalidArgument (t_ns earlier than the current bus time; nothing changes).
  [[nodiscard]] CanStatus set_time_ns(std::int64_t t_ns) {
    if (t_ns < now_ns_) return CanStatus::kInvalidArgument;
    now_ns_ = t_ns;
    for (;;) {
      std::size_t best = DelayCapacity;
      for (std::size_t i = 0; i < DelayCapacity; ++i) {
        const Delayed& d = delayed_[i];
        if (!d.used || d.due_ns > t_ns) continue;
        if (best == DelayCapacity || d.due_ns < delayed_[best].due_ns ||
            (d.due_ns == delayed_[best].due_ns && d.sequence < delayed_[best].sequence)) {
          best = i;
        }
      }
      if (best == DelayCapacity) break;
      delayed_[best].used = false;
      --delayed_count_;
      deliver(delayed_[best].sender, delayed_[best].frame, delayed_[best].due_ns);
    }
    return CanStatus::kOk;
  }
  [[nodiscard]] std::int64_t time_ns() const { return now_ns_; }

  // Appends a fault rule; its index (for fault_counters) goes to *index_out when not null.
  // Returns kOk or kInvalidArgument (all MaxFaultRules in use, a probability outside [0, 1] or
  // NaN, or delay_ns < 0; nothing is added).
  [[nodiscard]] CanStatus add_fault_rule(const CanFaultRule& rule,
                                         std::size_t* index_out = nullptr) {
    if (rule_count_ == MaxFaultRules) return CanStatus::kInvalidArgument;
    if (!is_probability(rule.drop_probability) || !is_probability(rule.corrupt_probability) ||
        !is_probability(rule.duplicate_probability) || !is_probability(rule.delay_probability) ||
        !is_probability(rule.reorder_probability) || rule.delay_ns < 0) {
      return CanStatus::kInvalidArgument;
    }
    rules_[rule_count_] = RuleSlot{};
    rules_[rule_count_].rule = rule;
    if (index_out != nullptr) *index_out = rule_count_;
    ++rule_count_;
    return CanStatus::kOk;
  }

  // Delivers any frame held for reordering, then removes every rule (and its counters). Frames
  // already delayed stay delayed.
  void clear_fault_rules() {
    flush_held_frames();
    rule_count_ = 0;
  }

  // Delivers now, in rule order, every frame a rule holds back for reordering.
  void flush_held_frames() {
    for (std::size_t r = 0; r < rule_count_; ++r) {
      RuleSlot& slot = rules_[r];
      if (!slot.holding) continue;
      slot.holding = false;
      for (std::uint8_t c = 0; c < slot.held_copies; ++c)
        deliver(slot.held_sender, slot.held, now_ns_);
    }
  }

  [[nodiscard]] std::size_t fault_rule_count() const { return rule_count_; }
  // The counters of rule `index`; all zero for an index that is not in use.
  [[nodiscard]] CanFaultCounters fault_counters(std::size_t index) const {
    return index < rule_count_ ? rules_[index].counters : CanFaultCounters{};
  }
  // Delayed copies waiting for their due time.
  [[nodiscard]] std::size_t delayed_frames() const { return delayed_count_; }

  // Puts endpoint `index`'s controller into `state` (each change is one error frame on that
  // endpoint while it is open). Returns kOk or kInvalidArgument (index >= Endpoints).
  [[nodiscard]] CanStatus set_bus_state(std::size_t index, CanBusState state) {
    if (index >= Endpoints) return CanStatus::kInvalidArgument;
    Endpoint& e = endpoints_[index];
    if (e.state_ != state && e.open_) ++e.error_frames_;
    e.state_ = state;
    return CanStatus::kOk;
  }
  // Bus-off (off = true) or recovery to error-active (off = false): set_bus_state's returns.
  [[nodiscard]] CanStatus set_bus_off(std::size_t index, bool off) {
    return set_bus_state(index, off ? CanBusState::kBusOff : CanBusState::kErrorActive);
  }

  // Restarts the fault injection's random stream.
  void reseed(std::uint64_t seed) { rng_ = SplitMix64(seed); }

 private:
  struct Delayed {
    CanFrame frame{};
    std::int64_t due_ns = 0;
    std::uint64_t sequence = 0;
    std::size_t sender = 0;
    bool used = false;
  };
  struct RuleSlot {
    CanFaultRule rule{};
    CanFaultCounters counters{};
    CanFrame held{};
    std::size_t held_sender = 0;
    std::uint8_t held_copies = 0;
    bool holding = false;
  };

  [[nodiscard]] static constexpr bool is_probability(double p) {
    return p >= 0.0 && p <= 1.0;
  }  // NaN: false

  [[nodiscard]] bool hit(double probability) { return rng_.next_unit() < probability; }

  // The frame as the wire carries it: only `length` data bytes (none for a remote frame).
  [[nodiscard]] static CanFrame normalised(const CanFrame& frame) {
    CanFrame wire{};
    wire.id = frame.id;
    wire.length = frame.length;
    wire.extended = frame.extended;
    wire.fd = frame.fd;
    wire.bit_rate_switch = frame.bit_rate_switch;
    wire.remote = frame.remote;
    if (!frame.remote) {
      for (std::size_t i = 0; i < frame.length; ++i) wire.data[i] = frame.data[i];
    }
    return wire;
  }

  static constexpr std::array<std::uint8_t, 16> kFdLengths{0, 1,  2,  3,  4,  5,  6,  7,
                                                           8, 12, 16, 20, 24, 32, 48, 64};

  void corrupt(CanFrame& frame) {
    const bool has_data = !frame.remote && frame.length > 0;
    const std::uint64_t choice = rng_.next();
    if (has_data && (choice & 1u) == 0) {
      const std::uint64_t bit = (choice >> 1) % (std::uint64_t{frame.length} * 8u);
      frame.data[static_cast<std::size_t>(bit / 8u)] ^= static_cast<std::uint8_t>(1u << (bit % 8u));
      return;
    }
    // Another valid length: classic 0…8 (9 values), FD the 16 valid lengths; never the same.
    const std::size_t options = frame.fd ? kFdLengths.size() : kCanMaxDataBytes + 1;
    std::size_t current = 0;
    while (current < options && (frame.fd ? kFdLengths[current] : current) != frame.length)
      ++current;
    std::size_t pick = static_cast<std::size_t>((choice >> 1) % (options - 1));
    if (pick >= current) ++pick;
    const std::uint8_t new_length = frame.fd ? kFdLengths[pick] : static_cast<std::uint8_t>(pick);
    if (!frame.remote) {
      for (std::size_t i = new_length; i < frame.length; ++i) frame.data[i] = 0;
    }
    frame.length = new_length;
  }

  void deliver(std::size_t sender, const CanFrame& frame, std::int64_t timestamp_ns) {
    for (std::size_t i = 0; i < Endpoints; ++i) {
      if (i == sender) continue;
      Endpoint& e = endpoints_[i];
      if (!e.accepts(frame)) continue;
      CanFrame copy = frame;
      copy.timestamp_ns = timestamp_ns;
      if (!e.queue_.push(copy)) ++e.rx_overruns_;
    }
  }

  void transmit(std::size_t sender, const CanFrame& frame) {
    CanFrame wire = normalised(frame);
    std::size_t r = 0;
    while (r < rule_count_ &&
           (wire.id & rules_[r].rule.mask) != (rules_[r].rule.id & rules_[r].rule.mask))
      ++r;
    if (r == rule_count_) {
      deliver(sender, wire, now_ns_);
      return;
    }
    RuleSlot& slot = rules_[r];
    const CanFaultRule& rule = slot.rule;
    ++slot.counters.matched;
    const bool drop = hit(rule.drop_probability);
    const bool corrupt_it = hit(rule.corrupt_probability);
    const bool duplicate = hit(rule.duplicate_probability);
    const bool delay = hit(rule.delay_probability);
    const bool reorder = hit(rule.reorder_probability);
    if (drop) {
      ++slot.counters.dropped;
      return;
    }
    if (corrupt_it) {
      corrupt(wire);
      ++slot.counters.corrupted;
    }
    const std::uint8_t copies = duplicate ? 2 : 1;
    if (duplicate) ++slot.counters.duplicated;
    if (delay) {
      ++slot.counters.delayed;
      const std::int64_t due_ns = rule.delay_ns > std::numeric_limits<std::int64_t>::max() - now_ns_
                                      ? std::numeric_limits<std::int64_t>::max()
                                      : now_ns_ + rule.delay_ns;
      for (std::uint8_t c = 0; c < copies; ++c) {
        std::size_t free_slot = 0;
        while (free_slot < DelayCapacity && delayed_[free_slot].used) ++free_slot;
        if (free_slot == DelayCapacity) {
          ++slot.counters.delay_overflows;
          continue;
        }
        delayed_[free_slot] = Delayed{wire, due_ns, sequence_++, sender, true};
        ++delayed_count_;
      }
      return;
    }
    if (slot.holding) {
      for (std::uint8_t c = 0; c < copies; ++c) deliver(sender, wire, now_ns_);
      slot.holding = false;
      for (std::uint8_t c = 0; c < slot.held_copies; ++c)
        deliver(slot.held_sender, slot.held, now_ns_);
      return;
    }
    if (reorder) {
      ++slot.counters.reordered;
      slot.holding = true;
      slot.held = wire;
      slot.held_sender = sender;
      slot.held_copies = copies;
      return;
    }
    for (std::uint8_t c = 0; c < copies; ++c) deliver(sender, wire, now_ns_);
  }

  std::array<Endpoint, Endpoints + 1> endpoints_{};  // the last: the never-open stand-in
  std::array<RuleSlot, MaxFaultRules> rules_{};
  std::size_t rule_count_ = 0;
  std::array<Delayed, DelayCapacity> delayed_{};
  std::size_t delayed_count_ = 0;
  std::uint64_t sequence_ = 0;
  std::int64_t now_ns_ = 0;
  SplitMix64 rng_;
};

}  // namespace vforce::hal
