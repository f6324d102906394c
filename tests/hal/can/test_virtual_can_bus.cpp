// The virtual CAN bus beyond the conformance suite: its fault injection (drop, duplicate, corrupt,
// delay, reorder, per-ID rules, bus-off), its determinism, queue overruns, injected time, and that
// it allocates nothing after construction.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#include "support/counting_heap.hpp"
#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/replay/fnv1a.hpp"


namespace vforce::hal {
namespace {

using Bus = VirtualCanBus<3, 256, 8, 64>;
using BigBus = VirtualCanBus<2, 16'384, 4, 64>;

CanFrame frame_with(std::uint32_t id, std::uint32_t sequence, std::uint8_t length = 8) {
  CanFrame f;
  f.id = id;
  f.length = length;
  for (std::size_t i = 0; i < length; ++i)
    f.data[i] = static_cast<std::uint8_t>((sequence >> (8 * (i % 4))) + 31 * i);
  return f;
}

std::uint32_t sequence_of(const CanFrame& f) {  // the first four bytes of frame_with(), i < 4
  std::uint32_t s = 0;
  for (std::size_t i = 0; i < 4; ++i)
    s |= std::uint32_t{static_cast<std::uint8_t>(f.data[i] - 31 * i)} << (8 * i);
  return s;
}

template <typename B>
std::vector<CanFrame> drain(B& bus, std::size_t endpoint) {
  std::vector<CanFrame> frames;
  CanFrame f;
  while (bus.endpoint(endpoint).receive(f) == CanStatus::kOk) frames.push_back(f);
  return frames;
}

template <typename B>
void open_all(B& bus, bool fd = false) {
  for (std::size_t i = 0; i < B::kEndpoints; ++i) ASSERT_EQ(bus.open(i, fd), CanStatus::kOk);
}

std::unique_ptr<Bus> make_bus(std::uint64_t seed = 1) {
  auto bus = std::make_unique<Bus>(seed);
  open_all(*bus);
  return bus;
}

// ---- the generator
// ---------------------------------------------------------------------------------

TEST(SplitMix64, MatchesTheReferenceSequence) {
  // The published output of splitmix64.c for the seed 1234567.
  SplitMix64 rng(1234567);
  EXPECT_EQ(rng.next(), 6457827717110365317u);
  EXPECT_EQ(rng.next(), 3203168211198807973u);
  EXPECT_EQ(rng.next(), 9817491932198370423u);
  EXPECT_EQ(rng.next(), 4593380528125082431u);
  EXPECT_EQ(rng.next(), 16408922859458223821u);
}

TEST(SplitMix64, UnitNumbersLieInZeroToOne) {
  SplitMix64 rng(7);
  double sum = 0.0;
  for (int i = 0; i < 100'000; ++i) {
    const double u = rng.next_unit();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 100'000.0, 0.5, 0.005);  // σ of the mean: 0.0009
}

// ---- plain delivery
// ---------------------------------------------------------------------------------

TEST(VirtualCanBus, DeliversToEveryOtherEndpointStampedWithTheBusTime) {
  auto bus = make_bus();
  ASSERT_EQ(bus->set_time_ns(42'000), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(1).send(frame_with(0x10, 1)), CanStatus::kOk);
  for (const std::size_t receiver : {0u, 2u}) {
    const auto frames = drain(*bus, receiver);
    ASSERT_EQ(frames.size(), 1u) << "endpoint " << receiver;
    EXPECT_EQ(frames[0].id, 0x10u);
    EXPECT_EQ(frames[0].timestamp_ns, 42'000);
  }
  EXPECT_TRUE(drain(*bus, 1).empty());
}

TEST(VirtualCanBus, DataPastTheLengthIsNotCarried) {
  auto bus = make_bus();
  CanFrame f = frame_with(0x10, 1, 8);
  f.length = 3;
  CanFrame remote = frame_with(0x11, 1, 8);
  remote.remote = true;
  ASSERT_EQ(bus->endpoint(0).send(f), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(remote), CanStatus::kOk);
  const auto frames = drain(*bus, 1);
  ASSERT_EQ(frames.size(), 2u);
  for (std::size_t i = 3; i < kCanFdMaxDataBytes; ++i) EXPECT_EQ(frames[0].data[i], 0) << i;
  for (std::size_t i = 0; i < kCanFdMaxDataBytes; ++i) EXPECT_EQ(frames[1].data[i], 0) << i;
}

TEST(VirtualCanBus, TimeNeverGoesBackwards) {
  auto bus = make_bus();
  ASSERT_EQ(bus->set_time_ns(1'000), CanStatus::kOk);
  EXPECT_EQ(bus->set_time_ns(999), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->time_ns(), 1'000);
  EXPECT_EQ(bus->set_time_ns(1'000), CanStatus::kOk);
}

TEST(VirtualCanBus, OpenCloseAndBadIndices) {
  Bus bus(1);
  EXPECT_EQ(bus.endpoint(0).send(frame_with(1, 1)), CanStatus::kNotOpen);
  ASSERT_EQ(bus.open(0, false), CanStatus::kOk);
  EXPECT_EQ(bus.open(0, false), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus.open(3, false), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus.close(3), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus.close(1), CanStatus::kNotOpen);
  ASSERT_EQ(bus.open(1, false), CanStatus::kOk);
  // An out-of-range index is a stand-in that is never open.
  CanFrame f;
  EXPECT_EQ(bus.endpoint(99).send(frame_with(1, 1)), CanStatus::kNotOpen);
  EXPECT_EQ(bus.endpoint(99).receive(f), CanStatus::kNotOpen);
  EXPECT_EQ(bus.endpoint(99).set_filters(nullptr, 0), CanStatus::kNotOpen);
  // A closed endpoint receives nothing, and loses what it had queued.
  ASSERT_EQ(bus.endpoint(0).send(frame_with(1, 1)), CanStatus::kOk);
  EXPECT_EQ(bus.endpoint(1).pending_frames(), 1u);
  ASSERT_EQ(bus.close(1), CanStatus::kOk);
  ASSERT_EQ(bus.endpoint(0).send(frame_with(1, 2)), CanStatus::kOk);
  ASSERT_EQ(bus.open(1, false), CanStatus::kOk);
  EXPECT_EQ(bus.endpoint(1).receive(f), CanStatus::kWouldBlock);
}

TEST(VirtualCanBus, FdFramesReachOnlyFdEndpoints) {
  Bus bus(1);
  ASSERT_EQ(bus.open(0, true), CanStatus::kOk);
  ASSERT_EQ(bus.open(1, true), CanStatus::kOk);
  ASSERT_EQ(bus.open(2, false), CanStatus::kOk);
  CanFrame fd = frame_with(0x20, 1, 64);
  fd.fd = true;
  fd.bit_rate_switch = true;
  ASSERT_EQ(bus.endpoint(0).send(fd), CanStatus::kOk);
  ASSERT_EQ(bus.endpoint(0).send(frame_with(0x21, 2)), CanStatus::kOk);
  const auto fd_side = drain(bus, 1);
  ASSERT_EQ(fd_side.size(), 2u);
  EXPECT_TRUE(fd_side[0].fd);
  EXPECT_TRUE(fd_side[0].bit_rate_switch);
  EXPECT_EQ(fd_side[0].length, 64);
  const auto classic_side = drain(bus, 2);
  ASSERT_EQ(classic_side.size(), 1u);
  EXPECT_EQ(classic_side[0].id, 0x21u);
  EXPECT_EQ(bus.endpoint(2).error_frames(), 0u);
  EXPECT_EQ(bus.endpoint(2).rx_overruns(), 0u);
  EXPECT_EQ(bus.endpoint(2).send(fd), CanStatus::kInvalidFrame);
}

TEST(VirtualCanBus, AFullReceiveQueueDropsAndCountsOverruns) {
  VirtualCanBus<3, 8> bus(1);
  open_all(bus);
  const CanFilter only_0x7ff{0x7FF, 0x7FF, false};
  ASSERT_EQ(bus.endpoint(2).set_filters(&only_0x7ff, 1), CanStatus::kOk);
  for (std::uint32_t i = 0; i < 20; ++i)
    ASSERT_EQ(bus.endpoint(0).send(frame_with(0x30, i)), CanStatus::kOk);
  EXPECT_EQ(bus.endpoint(1).pending_frames(), 8u);
  EXPECT_EQ(bus.endpoint(1).rx_overruns(), 12u);
  EXPECT_EQ(bus.endpoint(1).error_frames(), 0u);
  EXPECT_EQ(bus.endpoint(2).rx_overruns(), 0u);  // filtered out: not an overrun
  const auto kept = drain(bus, 1);
  ASSERT_EQ(kept.size(), 8u);
  for (std::uint32_t i = 0; i < 8; ++i) EXPECT_EQ(sequence_of(kept[i]), i);  // the oldest stay
  ASSERT_EQ(bus.endpoint(0).send(frame_with(0x30, 99)), CanStatus::kOk);
  const auto after = drain(bus, 1);
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(sequence_of(after[0]), 99u);
  EXPECT_EQ(bus.endpoint(1).rx_overruns(), 12u);
}

// ---- bus-off
// ----------------------------------------------------------------------------------------

TEST(VirtualCanBus, BusOffStopsSendingAndReceivingUntilRecovery) {
  auto bus = make_bus();
  ASSERT_EQ(bus->set_bus_off(1, true), CanStatus::kOk);
  EXPECT_EQ(bus->endpoint(1).bus_state(), CanBusState::kBusOff);
  EXPECT_EQ(bus->endpoint(1).error_frames(), 1u);
  EXPECT_EQ(bus->endpoint(1).send(frame_with(0x40, 1)), CanStatus::kBusOff);
  EXPECT_EQ(bus->endpoint(1).send(CanFrame{.id = 0x800}),
            CanStatus::kInvalidFrame);  // validity first
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x41, 2)), CanStatus::kOk);
  EXPECT_TRUE(drain(*bus, 1).empty());   // off the bus: sees nothing
  EXPECT_EQ(drain(*bus, 2).size(), 1u);  // the others are unaffected
  EXPECT_EQ(bus->endpoint(0).bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(bus->endpoint(0).error_frames(), 0u);
  ASSERT_EQ(bus->set_bus_off(1, true), CanStatus::kOk);  // no change: no new error frame
  EXPECT_EQ(bus->endpoint(1).error_frames(), 1u);

  ASSERT_EQ(bus->set_bus_off(1, false), CanStatus::kOk);  // recovery (a restart)
  EXPECT_EQ(bus->endpoint(1).bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(bus->endpoint(1).error_frames(), 2u);
  ASSERT_EQ(bus->endpoint(1).send(frame_with(0x42, 3)), CanStatus::kOk);
  const auto got = drain(*bus, 0);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x42u);
}

TEST(VirtualCanBus, OtherBusStatesAreReportedAndCounted) {
  auto bus = make_bus();
  ASSERT_EQ(bus->set_bus_state(2, CanBusState::kErrorWarning), CanStatus::kOk);
  ASSERT_EQ(bus->set_bus_state(2, CanBusState::kErrorPassive), CanStatus::kOk);
  EXPECT_EQ(bus->endpoint(2).bus_state(), CanBusState::kErrorPassive);
  EXPECT_EQ(bus->endpoint(2).error_frames(), 2u);
  ASSERT_EQ(bus->endpoint(2).send(frame_with(0x43, 1)),
            CanStatus::kOk);  // error-passive still sends
  EXPECT_EQ(drain(*bus, 0).size(), 1u);
  EXPECT_EQ(bus->set_bus_state(3, CanBusState::kBusOff), CanStatus::kInvalidArgument);
}

// ---- fault rules
// --------------------------------------------------------------------------------------

TEST(VirtualCanBusFaults, InvalidRulesAreRefused) {
  auto bus = make_bus();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(bus->add_fault_rule({.drop_probability = 1.5}), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->add_fault_rule({.corrupt_probability = -0.1}), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->add_fault_rule({.duplicate_probability = nan}), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->add_fault_rule({.delay_probability = 0.5, .delay_ns = -1}),
            CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->add_fault_rule({.reorder_probability = 2.0}), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->fault_rule_count(), 0u);
  for (std::size_t i = 0; i < Bus::kMaxFaultRules; ++i) {
    std::size_t index = 99;
    ASSERT_EQ(bus->add_fault_rule({.id = static_cast<std::uint32_t>(i), .mask = 0x7FF}, &index),
              CanStatus::kOk);
    EXPECT_EQ(index, i);
  }
  EXPECT_EQ(bus->add_fault_rule({}), CanStatus::kInvalidArgument);
  EXPECT_EQ(bus->fault_counters(Bus::kMaxFaultRules).matched, 0u);
}

TEST(VirtualCanBusFaults, DropRateMatchesTheProbabilityWithinABinomialBound) {
  constexpr int kFrames = 10'000;
  constexpr double kP = 0.25;
  const double sigma = std::sqrt(kFrames * kP * (1.0 - kP));  // 43.3
  for (const std::uint64_t seed : {1u, 2u, 3u, 2026u, 0xDEADBEEFu}) {
    auto bus = std::make_unique<BigBus>(seed);
    open_all(*bus);
    ASSERT_EQ(bus->add_fault_rule({.id = 0, .mask = 0, .drop_probability = kP}), CanStatus::kOk);
    for (std::uint32_t i = 0; i < kFrames; ++i)
      ASSERT_EQ(bus->endpoint(0).send(frame_with(0x50, i)), CanStatus::kOk);
    const auto got = drain(*bus, 1);
    const CanFaultCounters c = bus->fault_counters(0);
    EXPECT_EQ(c.matched, std::uint64_t{kFrames});
    EXPECT_EQ(c.dropped + got.size(), std::uint64_t{kFrames});
    // ±6σ: a false failure about once in 10^9 runs.
    EXPECT_NEAR(static_cast<double>(c.dropped), kFrames * kP, 6.0 * sigma) << "seed " << seed;
    EXPECT_TRUE(std::is_sorted(got.begin(), got.end(), [](const CanFrame& x, const CanFrame& y) {
      return sequence_of(x) < sequence_of(y);
    }));
  }
}

TEST(VirtualCanBusFaults, CertainDropLosesEveryFrameOfTheRule) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule({.id = 0x60, .mask = 0x7FF, .drop_probability = 1.0}),
            CanStatus::kOk);
  for (std::uint32_t i = 0; i < 100; ++i)
    ASSERT_EQ(bus->endpoint(0).send(frame_with(0x60, i)), CanStatus::kOk);
  EXPECT_TRUE(drain(*bus, 1).empty());
  EXPECT_TRUE(drain(*bus, 2).empty());
  EXPECT_EQ(bus->fault_counters(0).dropped, 100u);
}

TEST(VirtualCanBusFaults, RulesLeaveOtherIdsAlone) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule({.id = 0x180, .mask = 0x7F0, .drop_probability = 1.0}),
            CanStatus::kOk);
  for (std::uint32_t id = 0x170; id < 0x1A0; ++id)
    ASSERT_EQ(bus->endpoint(0).send(frame_with(id, id)), CanStatus::kOk);
  std::vector<std::uint32_t> ids;
  for (const CanFrame& f : drain(*bus, 1)) ids.push_back(f.id);
  std::vector<std::uint32_t> expected;
  for (std::uint32_t id = 0x170; id < 0x1A0; ++id) {
    if (id < 0x180 || id > 0x18F) expected.push_back(id);
  }
  EXPECT_EQ(ids, expected);
  EXPECT_EQ(bus->fault_counters(0).matched, 16u);
  EXPECT_EQ(bus->fault_counters(0).dropped, 16u);
}

TEST(VirtualCanBusFaults, TheFirstMatchingRuleDecides) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule({.id = 0x100, .mask = 0x7FF}), CanStatus::kOk);  // passes
  ASSERT_EQ(bus->add_fault_rule({.id = 0, .mask = 0, .drop_probability = 1.0}),
            CanStatus::kOk);  // drops the rest
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x100, 1)), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x101, 2)), CanStatus::kOk);
  const auto got = drain(*bus, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x100u);
  EXPECT_EQ(bus->fault_counters(0).matched, 1u);
  EXPECT_EQ(bus->fault_counters(1).matched, 1u);
  EXPECT_EQ(bus->fault_counters(1).dropped, 1u);
  bus->clear_fault_rules();
  EXPECT_EQ(bus->fault_rule_count(), 0u);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x101, 3)), CanStatus::kOk);
  EXPECT_EQ(drain(*bus, 1).size(), 1u);
}

TEST(VirtualCanBusFaults, DuplicateDeliversEachFrameTwiceInOrder) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule({.id = 0x70, .mask = 0x7FF, .duplicate_probability = 1.0}),
            CanStatus::kOk);
  for (std::uint32_t i = 0; i < 3; ++i)
    ASSERT_EQ(bus->endpoint(0).send(frame_with(0x70, i)), CanStatus::kOk);
  const auto got = drain(*bus, 1);
  ASSERT_EQ(got.size(), 6u);
  for (std::uint32_t i = 0; i < 6; ++i) EXPECT_EQ(sequence_of(got[i]), i / 2);
  EXPECT_EQ(bus->fault_counters(0).duplicated, 3u);
}

int bit_difference(const CanFrame& a, const CanFrame& b) {
  int bits = 0;
  for (std::size_t i = 0; i < kCanFdMaxDataBytes; ++i)
    bits += std::popcount(static_cast<unsigned>(a.data[i] ^ b.data[i]));
  return bits;
}

TEST(VirtualCanBusFaults, CorruptionFlipsExactlyOneBitOrChangesTheLength) {
  Bus bus(99);
  ASSERT_EQ(bus.open(0, true), CanStatus::kOk);
  ASSERT_EQ(bus.open(1, true), CanStatus::kOk);
  ASSERT_EQ(bus.add_fault_rule({.id = 0, .mask = 0, .corrupt_probability = 1.0}), CanStatus::kOk);
  int bit_flips = 0;
  int length_changes = 0;
  SplitMix64 data_rng(5);
  for (std::uint32_t i = 0; i < 2'000; ++i) {
    CanFrame sent;
    sent.id = 0x80;
    switch (i % 4) {
      case 0:
        sent.length = 8;
        break;
      case 1:  // no data: the length must change
        sent.length = 0;
        break;
      case 2:
        sent.length = 64;
        sent.fd = true;
        break;
      default:  // remote: no data either
        sent.length = 4;
        sent.remote = true;
        break;
    }
    if (!sent.remote) {
      for (std::size_t b = 0; b < sent.length; ++b)
        sent.data[b] = static_cast<std::uint8_t>(data_rng.next());
    }
    ASSERT_EQ(bus.endpoint(0).send(sent), CanStatus::kOk);
    CanFrame got;
    ASSERT_EQ(bus.endpoint(1).receive(got), CanStatus::kOk);
    ASSERT_TRUE(is_valid(got));
    EXPECT_EQ(got.id, sent.id);
    EXPECT_EQ(got.fd, sent.fd);
    EXPECT_EQ(got.remote, sent.remote);
    if (got.length == sent.length) {
      EXPECT_EQ(bit_difference(sent, got), 1) << "frame " << i;
      EXPECT_TRUE(i % 4 == 0 || i % 4 == 2) << "frame " << i << " had no data bit to flip";
      ++bit_flips;
    } else {
      // The bytes both lengths cover are unchanged; what the new length adds reads 0.
      CanFrame expected = sent;
      if (sent.remote) expected.data = {};
      for (std::size_t b = got.length; b < kCanFdMaxDataBytes; ++b) expected.data[b] = 0;
      EXPECT_EQ(bit_difference(expected, got), 0) << "frame " << i;
      ++length_changes;
    }
  }
  EXPECT_EQ(bus.fault_counters(0).corrupted, 2'000u);
  // Half of the 1000 frames with data bytes get a bit flip (σ = 16), every other frame a new
  // length.
  EXPECT_NEAR(bit_flips, 500, 100);
  EXPECT_EQ(bit_flips + length_changes, 2'000);
}

TEST(VirtualCanBusFaults, DelayedFrameArrivesAtItsDueBusTime) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule(
                {.id = 0x100, .mask = 0x7FF, .delay_probability = 1.0, .delay_ns = 500'000}),
            CanStatus::kOk);
  ASSERT_EQ(bus->set_time_ns(1'000), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x100, 1)), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x200, 2)), CanStatus::kOk);
  auto got = drain(*bus, 1);
  ASSERT_EQ(got.size(), 1u);  // the later frame overtakes the delayed one
  EXPECT_EQ(got[0].id, 0x200u);
  EXPECT_EQ(got[0].timestamp_ns, 1'000);
  EXPECT_EQ(bus->delayed_frames(), 1u);
  ASSERT_EQ(bus->set_time_ns(500'999), CanStatus::kOk);
  EXPECT_TRUE(drain(*bus, 1).empty());
  ASSERT_EQ(bus->set_time_ns(501'000), CanStatus::kOk);
  got = drain(*bus, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x100u);
  EXPECT_EQ(got[0].timestamp_ns, 501'000);
  EXPECT_EQ(drain(*bus, 2).size(), 2u);  // every receiver gets it
  EXPECT_EQ(bus->delayed_frames(), 0u);
  EXPECT_EQ(bus->fault_counters(0).delayed, 1u);
}

TEST(VirtualCanBusFaults, DelaysReorderFramesByDueTime) {
  auto bus = make_bus();
  ASSERT_EQ(
      bus->add_fault_rule({.id = 0x100, .mask = 0x7FF, .delay_probability = 1.0, .delay_ns = 300}),
      CanStatus::kOk);
  ASSERT_EQ(
      bus->add_fault_rule({.id = 0x200, .mask = 0x7FF, .delay_probability = 1.0, .delay_ns = 100}),
      CanStatus::kOk);
  ASSERT_EQ(bus->set_time_ns(10'000), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x100, 1)), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x100, 2)), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x200, 3)), CanStatus::kOk);
  ASSERT_EQ(bus->set_time_ns(20'000), CanStatus::kOk);  // one jump past every due time
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x300, 4)), CanStatus::kOk);
  const auto got = drain(*bus, 1);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(sequence_of(got[0]), 3u);
  EXPECT_EQ(got[0].timestamp_ns, 10'100);
  EXPECT_EQ(sequence_of(got[1]), 1u);  // same due time: send order
  EXPECT_EQ(sequence_of(got[2]), 2u);
  EXPECT_EQ(got[2].timestamp_ns, 10'300);
  EXPECT_EQ(sequence_of(got[3]), 4u);
  EXPECT_EQ(got[3].timestamp_ns, 20'000);
}

TEST(VirtualCanBusFaults, DelayCapacityOverflowIsCounted) {
  VirtualCanBus<2, 16, 2, 4> bus(1);
  open_all(bus);
  ASSERT_EQ(bus.add_fault_rule({.delay_probability = 1.0, .delay_ns = 10}), CanStatus::kOk);
  for (std::uint32_t i = 0; i < 6; ++i)
    ASSERT_EQ(bus.endpoint(0).send(frame_with(0x90, i)), CanStatus::kOk);
  EXPECT_EQ(bus.delayed_frames(), 4u);
  EXPECT_EQ(bus.fault_counters(0).delayed, 6u);
  EXPECT_EQ(bus.fault_counters(0).delay_overflows, 2u);
  ASSERT_EQ(bus.set_time_ns(10), CanStatus::kOk);
  const auto got = drain(bus, 1);
  ASSERT_EQ(got.size(), 4u);
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_EQ(sequence_of(got[i]), i);
}

TEST(VirtualCanBusFaults, ReorderSwapsAFrameWithTheNextOfItsRule) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule({.id = 0x300, .mask = 0x7FF, .reorder_probability = 1.0}),
            CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x300, 1)), CanStatus::kOk);    // held
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x400, 100)), CanStatus::kOk);  // other ids pass
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x300, 2)), CanStatus::kOk);    // 2, then 1
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x300, 3)), CanStatus::kOk);    // held
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x300, 4)), CanStatus::kOk);    // 4, then 3
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x300, 5)), CanStatus::kOk);    // held
  std::vector<std::uint32_t> order;
  for (const CanFrame& f : drain(*bus, 1)) order.push_back(sequence_of(f));
  EXPECT_EQ(order, (std::vector<std::uint32_t>{100, 2, 1, 4, 3}));
  EXPECT_EQ(bus->fault_counters(0).reordered, 3u);
  bus->flush_held_frames();
  order.clear();
  for (const CanFrame& f : drain(*bus, 1)) order.push_back(sequence_of(f));
  EXPECT_EQ(order, (std::vector<std::uint32_t>{5}));
}

TEST(VirtualCanBusFaults, ClearingTheRulesDeliversAHeldFrame) {
  auto bus = make_bus();
  ASSERT_EQ(bus->add_fault_rule({.reorder_probability = 1.0}), CanStatus::kOk);
  ASSERT_EQ(bus->endpoint(0).send(frame_with(0x310, 1)), CanStatus::kOk);
  EXPECT_TRUE(drain(*bus, 1).empty());
  bus->clear_fault_rules();
  EXPECT_EQ(drain(*bus, 1).size(), 1u);
}

// A mixed scenario: every kind of fault on some ids, time moving, two senders. Its fingerprint:
// FNV-1a over what endpoint 2 received (id, length, data, timestamp) and the rules' counters.
struct ScenarioOutcome {
  std::uint64_t fingerprint = 0;
  std::size_t frames = 0;
  CanFaultCounters faults{};
};

ScenarioOutcome run_mixed_scenario(std::uint64_t seed) {
  auto bus = std::make_unique<VirtualCanBus<3, 4'096, 4, 256>>(seed);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(bus->open(i, false), CanStatus::kOk);
  EXPECT_EQ(bus->add_fault_rule({.id = 0x180,
                                 .mask = 0x780,
                                 .drop_probability = 0.1,
                                 .corrupt_probability = 0.1,
                                 .duplicate_probability = 0.1,
                                 .delay_probability = 0.2,
                                 .delay_ns = 3'500,
                                 .reorder_probability = 0.2}),
            CanStatus::kOk);
  EXPECT_EQ(bus->add_fault_rule({.id = 0x700, .mask = 0x700, .drop_probability = 0.5}),
            CanStatus::kOk);
  for (std::uint32_t i = 0; i < 2'000; ++i) {
    EXPECT_EQ(bus->set_time_ns(std::int64_t{i} * 1'000), CanStatus::kOk);
    EXPECT_EQ(bus->endpoint(i % 2).send(
                  frame_with(0x100 + (i * 7) % 0x700, i, static_cast<std::uint8_t>(i % 9))),
              CanStatus::kOk);
  }
  EXPECT_EQ(bus->set_time_ns(10'000'000), CanStatus::kOk);
  bus->flush_held_frames();
  ScenarioOutcome outcome;
  vforce::replay::Fnv1a64 hash;
  const auto mix = [&hash](std::uint64_t v) { hash.add_u64(v); };
  CanFrame f;
  while (bus->endpoint(2).receive(f) == CanStatus::kOk) {
    mix(f.id);
    mix(f.length);
    for (std::size_t b = 0; b < f.length; ++b) mix(f.data[b]);
    mix(static_cast<std::uint64_t>(f.timestamp_ns));
    ++outcome.frames;
  }
  for (std::size_t r = 0; r < 2; ++r) {
    const CanFaultCounters c = bus->fault_counters(r);
    for (const std::uint64_t v :
         {c.matched, c.dropped, c.corrupted, c.duplicated, c.delayed, c.reordered})
      mix(v);
  }
  outcome.faults = bus->fault_counters(0);
  outcome.fingerprint = hash.value();
  return outcome;
}

TEST(VirtualCanBusFaults, SameSeedSameOutcome) {
  const ScenarioOutcome first = run_mixed_scenario(2026);
  const ScenarioOutcome second = run_mixed_scenario(2026);
  EXPECT_EQ(first.fingerprint, second.fingerprint);
  EXPECT_EQ(first.frames, second.frames);
  EXPECT_NE(run_mixed_scenario(2027).fingerprint, first.fingerprint);
  // Every kind of fault happened.
  EXPECT_GT(first.faults.dropped, 0u);
  EXPECT_GT(first.faults.corrupted, 0u);
  EXPECT_GT(first.faults.duplicated, 0u);
  EXPECT_GT(first.faults.delayed, 0u);
  EXPECT_GT(first.faults.reordered, 0u);
}

TEST(VirtualCanBusFaults, OutcomeIsTheSameOnEveryPlatform) {
  // Pinned on x86-64 (GCC 12, Debian 12). SplitMix64 and the probability test use integer
  // arithmetic and exact double comparisons only, so every conforming platform gives this value.
  const ScenarioOutcome outcome = run_mixed_scenario(2026);
  EXPECT_EQ(outcome.fingerprint, 0x5E29'91B9'8894'78C2u) << std::hex << outcome.fingerprint;
}

TEST(VirtualCanBusFaults, FaultInjectionAndDeliveryDoNotAllocate) {
  auto bus = std::make_unique<Bus>(11);
  open_all(*bus);
  ASSERT_EQ(bus->add_fault_rule({.drop_probability = 0.2,
                                 .corrupt_probability = 0.2,
                                 .duplicate_probability = 0.2,
                                 .delay_probability = 0.2,
                                 .delay_ns = 2'000,
                                 .reorder_probability = 0.2}),
            CanStatus::kOk);
  std::size_t failures = 0;
  vforce::testing::start_counting_heap_calls();
  for (std::uint32_t i = 0; i < 5'000; ++i) {
    if (bus->set_time_ns(std::int64_t{i} * 1'000) != CanStatus::kOk) ++failures;
    if (bus->endpoint(0).send(frame_with(0x123, i)) != CanStatus::kOk) ++failures;
    CanFrame f;
    while (bus->endpoint(1).receive(f) == CanStatus::kOk) {
    }
    while (bus->endpoint(2).receive(f) == CanStatus::kOk) {
    }
    if (i == 2'500 && bus->endpoint(1).set_filters(nullptr, 0) != CanStatus::kOk) ++failures;
  }
  bus->flush_held_frames();
  EXPECT_EQ(vforce::testing::stop_counting_heap_calls(), 0u);
  EXPECT_EQ(failures, 0u);
}

}  // namespace
}  // namespace vforce::hal
