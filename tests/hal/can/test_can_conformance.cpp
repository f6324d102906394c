// One conformance suite for every CanTransport: the same cases run against the in-process
// VirtualCanBus (always) and against SocketCAN on the interface named by VFORCE_VCAN (e.g. vcan0;
// skipped, with the reason, when the variable is unset or the interface cannot be opened).
//
// Each case talks through a "bus fixture" (the BusFixture concept below; the two fixtures are in
// can_bus_fixtures.hpp) with two ends, a and b, on one bus: what a sends, b receives. SocketCAN
// opens two sockets on the same interface (vcan hands a frame written on one socket to the
// others); the virtual bus opens two endpoints.
// FD cases need an interface with the FD MTU (`ip link set vcan0 mtu 72`).
//
// SocketCanTransport's own cases (open's errors, error frames) are in test_socketcan_transport.cpp,
// the virtual bus's in test_virtual_can_bus.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <thread>
#include <vector>

#include "can_bus_fixtures.hpp"
#include "support/counting_heap.hpp"
#include "vforce/hal/can/can_frame.hpp"
#include "vforce/hal/can/can_transport.hpp"

namespace vforce::hal {
namespace {

using testing::data_frame;  // can_bus_fixtures.hpp

// What every bus fixture offers the cases.
template <typename F>
concept BusFixture = requires(F f, const F cf, bool fd, CanFrame& frame) {
  // Opens both ends; "" on success, else why the case is skipped.
  { f.open(fd, fd) } -> std::same_as<std::string>;
  { f.a() } -> std::convertible_to<CanTransport&>;
  { f.b() } -> std::convertible_to<CanTransport&>;
  { f.unopened() } -> std::convertible_to<CanTransport&>;
  // Receives on an end, waiting (SocketCAN: up to 1 s) for a frame to arrive.
  { f.receive(f.b(), frame) } -> std::same_as<CanStatus>;
  // Lets anything in flight arrive (SocketCAN: 20 ms) before checking that nothing did.
  f.settle();
  // Moves the bus time forward (virtual: 1 µs; SocketCAN: the kernel's clock runs by itself).
  f.advance_time();
  { cf.b_rx_overruns() } -> std::same_as<std::uint64_t>;
};

static_assert(BusFixture<VirtualBus>);
static_assert(BusFixture<SocketCanBus>);

template <BusFixture F>
class CanConformance : public ::testing::Test {
 protected:
  F bus_;
};

using Fixtures = ::testing::Types<VirtualBus, SocketCanBus>;
TYPED_TEST_SUITE(CanConformance, Fixtures);

#define VFORCE_OPEN_OR_SKIP(a_fd, b_fd)                                      \
  do {                                                                       \
    if (const std::string why = this->bus_.open(a_fd, b_fd); !why.empty()) { \
      GTEST_SKIP() << why;                                                   \
    }                                                                        \
  } while (false)

CanFrame fd_frame(std::uint32_t id, std::uint8_t length, bool brs, bool extended = false) {
  CanFrame f = data_frame(id, length, extended, 0x40);
  f.fd = true;
  f.bit_rate_switch = brs;
  return f;
}

CanFrame remote_frame(std::uint32_t id, std::uint8_t length, bool extended = false) {
  CanFrame f;
  f.id = id;
  f.length = length;
  f.extended = extended;
  f.remote = true;
  return f;
}

// id, format, type, length and (for data frames) the data bytes; not the timestamp.
::testing::AssertionResult same_frame(const CanFrame& sent, const CanFrame& got) {
  if (sent.id != got.id || sent.extended != got.extended || sent.fd != got.fd ||
      sent.remote != got.remote || sent.length != got.length ||
      sent.bit_rate_switch != got.bit_rate_switch) {
    return ::testing::AssertionFailure()
           << "sent id 0x" << std::hex << sent.id << std::dec << " ext " << sent.extended << " fd "
           << sent.fd << " brs " << sent.bit_rate_switch << " rtr " << sent.remote << " len "
           << int{sent.length} << ", got id 0x" << std::hex << got.id << std::dec << " ext "
           << got.extended << " fd " << got.fd << " brs " << got.bit_rate_switch << " rtr "
           << got.remote << " len " << int{got.length};
  }
  if (!sent.remote) {
    for (std::size_t i = 0; i < sent.length; ++i) {
      if (sent.data[i] != got.data[i]) {
        return ::testing::AssertionFailure()
               << "id 0x" << std::hex << sent.id << std::dec << ": data[" << i << "] sent "
               << int{sent.data[i]} << ", got " << int{got.data[i]};
      }
    }
  }
  return ::testing::AssertionSuccess();
}

// Sends every frame from a and expects b to receive exactly them, in order, and then nothing.
template <typename F>
void expect_round_trip(F& bus, const std::vector<CanFrame>& frames) {
  for (const CanFrame& f : frames)
    ASSERT_EQ(bus.a().send(f), CanStatus::kOk) << "id 0x" << std::hex << f.id;
  for (const CanFrame& f : frames) {
    CanFrame got;
    ASSERT_EQ(bus.receive(bus.b(), got), CanStatus::kOk) << "id 0x" << std::hex << f.id;
    EXPECT_TRUE(same_frame(f, got));
  }
  bus.settle();
  CanFrame extra;
  EXPECT_EQ(bus.b().receive(extra), CanStatus::kWouldBlock);
}

// Sends `sent` from a and returns the ids b receives (after letting them arrive).
template <typename F>
std::vector<std::uint32_t> ids_through(F& bus, const std::vector<CanFrame>& sent) {
  for (const CanFrame& f : sent) EXPECT_EQ(bus.a().send(f), CanStatus::kOk);
  bus.settle();
  std::vector<std::uint32_t> ids;
  CanFrame got;
  while (bus.b().receive(got) == CanStatus::kOk)
    ids.push_back(got.id | (got.extended ? 0x8000'0000u : 0u));
  return ids;
}

constexpr std::uint32_t kExt = 0x8000'0000u;  // marks an extended id in ids_through()'s result

// ---- the cases
// -----------------------------------------------------------------------------------

TYPED_TEST(CanConformance, FreshEndsAreErrorActiveWithNoErrorFrames) {
  VFORCE_OPEN_OR_SKIP(false, false);
  EXPECT_EQ(this->bus_.a().bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(this->bus_.b().bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(this->bus_.a().error_frames(), 0u);
  EXPECT_EQ(this->bus_.b().error_frames(), 0u);
}

TYPED_TEST(CanConformance, UnopenedTransportReturnsNotOpen) {
  VFORCE_OPEN_OR_SKIP(false, false);
  auto& closed = this->bus_.unopened();
  CanFrame f = data_frame(0x123, 2);
  EXPECT_EQ(closed.send(f), CanStatus::kNotOpen);
  EXPECT_EQ(closed.receive(f), CanStatus::kNotOpen);
  const CanFilter filter{0x123, 0x7FF, false};
  EXPECT_EQ(closed.set_filters(&filter, 1), CanStatus::kNotOpen);
}

TYPED_TEST(CanConformance, ReceiveOnEmptyBusWouldBlock) {
  VFORCE_OPEN_OR_SKIP(false, false);
  CanFrame f;
  EXPECT_EQ(this->bus_.b().receive(f), CanStatus::kWouldBlock);
  EXPECT_EQ(this->bus_.a().receive(f), CanStatus::kWouldBlock);
}

TYPED_TEST(CanConformance, ClassicFramesRoundTrip) {
  VFORCE_OPEN_OR_SKIP(false, false);
  std::vector<CanFrame> frames;
  for (std::uint8_t length = 0; length <= 8; ++length)
    frames.push_back(data_frame(0x100u + length, length));
  frames.push_back(data_frame(0x000, 8));
  frames.push_back(data_frame(0x7FF, 8));
  frames.push_back(data_frame(0x123, 5, true));
  frames.push_back(data_frame(0x1FFF'FFFF, 8, true));
  frames.push_back(data_frame(0x0, 0, true));
  frames.push_back(remote_frame(0x321, 0));
  frames.push_back(remote_frame(0x322, 8));
  frames.push_back(remote_frame(0x1ABC'DEF0, 4, true));
  expect_round_trip(this->bus_, frames);
}

TYPED_TEST(CanConformance, SenderDoesNotReceiveItsOwnFrames) {
  VFORCE_OPEN_OR_SKIP(false, false);
  ASSERT_EQ(this->bus_.a().send(data_frame(0x55, 1)), CanStatus::kOk);
  CanFrame got;
  ASSERT_EQ(this->bus_.receive(this->bus_.b(), got), CanStatus::kOk);
  this->bus_.settle();
  EXPECT_EQ(this->bus_.a().receive(got), CanStatus::kWouldBlock);
}

TYPED_TEST(CanConformance, FdFramesRoundTripBetweenFdEnds) {
  VFORCE_OPEN_OR_SKIP(true, true);
  std::vector<CanFrame> frames;
  for (const std::uint8_t length :
       std::initializer_list<std::uint8_t>{0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64}) {
    frames.push_back(fd_frame(0x200u + length, length, length % 2 == 0));
  }
  frames.push_back(fd_frame(0x7FF, 64, true));
  frames.push_back(fd_frame(0x1234'5678, 64, true, true));
  frames.push_back(fd_frame(0x1234'5679, 64, false, true));
  frames.push_back(data_frame(0x300, 8));  // a classic frame between FD ends stays classic
  frames.push_back(remote_frame(0x301, 2));
  expect_round_trip(this->bus_, frames);
}

TYPED_TEST(CanConformance, FdFrameIsNotSeenByAClassicReceiver) {
  VFORCE_OPEN_OR_SKIP(true, false);
  ASSERT_EQ(this->bus_.a().send(fd_frame(0x400, 64, true)), CanStatus::kOk);
  ASSERT_EQ(this->bus_.a().send(fd_frame(0x401, 8, false)), CanStatus::kOk);
  const CanFrame marker = data_frame(0x402, 3);
  ASSERT_EQ(this->bus_.a().send(marker), CanStatus::kOk);
  CanFrame got;
  ASSERT_EQ(this->bus_.receive(this->bus_.b(), got), CanStatus::kOk);
  EXPECT_TRUE(same_frame(marker, got));  // the FD frames went before it and were not delivered
  this->bus_.settle();
  EXPECT_EQ(this->bus_.b().receive(got), CanStatus::kWouldBlock);
  EXPECT_EQ(this->bus_.b().error_frames(), 0u);
}

TYPED_TEST(CanConformance, ClassicTransportRefusesFdFrames) {
  VFORCE_OPEN_OR_SKIP(false, false);
  EXPECT_EQ(this->bus_.a().send(fd_frame(0x410, 8, false)), CanStatus::kInvalidFrame);
  EXPECT_EQ(this->bus_.a().send(fd_frame(0x411, 64, true)), CanStatus::kInvalidFrame);
  this->bus_.settle();
  CanFrame got;
  EXPECT_EQ(this->bus_.b().receive(got), CanStatus::kWouldBlock);
}

TYPED_TEST(CanConformance, InvalidFramesAreRejectedAndNeverSent) {
  VFORCE_OPEN_OR_SKIP(true, true);
  CanFrame standard_id_too_big = data_frame(0x800, 1);
  CanFrame extended_id_too_big = data_frame(0x2000'0000, 1, true);
  CanFrame classic_length_9 = data_frame(0x123, 8);
  classic_length_9.length = 9;
  CanFrame fd_length_13 = fd_frame(0x124, 12, false);
  fd_length_13.length = 13;
  CanFrame fd_length_65 = fd_frame(0x125, 64, false);
  fd_length_65.length = 65;
  CanFrame fd_remote = fd_frame(0x126, 0, false);
  fd_remote.remote = true;
  CanFrame classic_brs = data_frame(0x127, 1);
  classic_brs.bit_rate_switch = true;
  for (const CanFrame& bad : {standard_id_too_big, extended_id_too_big, classic_length_9,
                              fd_length_13, fd_length_65, fd_remote, classic_brs}) {
    EXPECT_EQ(this->bus_.a().send(bad), CanStatus::kInvalidFrame) << "id 0x" << std::hex << bad.id;
  }
  const CanFrame marker = data_frame(0x128, 1);
  ASSERT_EQ(this->bus_.a().send(marker), CanStatus::kOk);
  CanFrame got;
  ASSERT_EQ(this->bus_.receive(this->bus_.b(), got), CanStatus::kOk);
  EXPECT_TRUE(same_frame(marker, got));
  this->bus_.settle();
  EXPECT_EQ(this->bus_.b().receive(got), CanStatus::kWouldBlock);
}

TYPED_TEST(CanConformance, FilterOnAnExactStandardId) {
  VFORCE_OPEN_OR_SKIP(false, false);
  const CanFilter exact{0x123, kCanStandardIdMask, false};
  ASSERT_EQ(this->bus_.b().set_filters(&exact, 1), CanStatus::kOk);
  const auto ids = ids_through(
      this->bus_, {data_frame(0x122, 1), data_frame(0x123, 1), data_frame(0x124, 1),
                   data_frame(0x123, 1, true), remote_frame(0x123, 1), data_frame(0x523, 1)});
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x123, 0x123}));  // the data and the remote frame
}

TYPED_TEST(CanConformance, FilterWithAMask) {
  VFORCE_OPEN_OR_SKIP(false, false);
  const CanFilter range{0x180, 0x7F0, false};  // 0x180…0x18F
  ASSERT_EQ(this->bus_.b().set_filters(&range, 1), CanStatus::kOk);
  const auto ids =
      ids_through(this->bus_, {data_frame(0x17F, 0), data_frame(0x180, 0), data_frame(0x185, 0),
                               data_frame(0x18F, 0), data_frame(0x190, 0), data_frame(0x580, 0)});
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x180, 0x185, 0x18F}));
}

TYPED_TEST(CanConformance, FiltersTellExtendedFromStandard) {
  VFORCE_OPEN_OR_SKIP(false, false);
  const std::array<CanFilter, 2> filters{CanFilter{0x123, kCanExtendedIdMask, true},
                                         CanFilter{0x456, kCanStandardIdMask, false}};
  ASSERT_EQ(this->bus_.b().set_filters(filters.data(), filters.size()), CanStatus::kOk);
  const auto ids = ids_through(this->bus_, {data_frame(0x123, 1, false), data_frame(0x123, 1, true),
                                            data_frame(0x456, 1, true), data_frame(0x456, 1, false),
                                            data_frame(0x1000'0123, 1, true)});
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x123 | kExt, 0x456}));
}

TYPED_TEST(CanConformance, EmptyFilterSetAcceptsEverything) {
  VFORCE_OPEN_OR_SKIP(false, false);
  const CanFilter exact{0x123, kCanStandardIdMask, false};
  ASSERT_EQ(this->bus_.b().set_filters(&exact, 1), CanStatus::kOk);
  EXPECT_EQ(ids_through(this->bus_, {data_frame(0x124, 0), data_frame(0x123, 0)}),
            (std::vector<std::uint32_t>{0x123}));
  ASSERT_EQ(this->bus_.b().set_filters(nullptr, 0), CanStatus::kOk);
  EXPECT_EQ(ids_through(this->bus_,
                        {data_frame(0x124, 0), data_frame(0x77, 0, true), remote_frame(0x7FF, 0)}),
            (std::vector<std::uint32_t>{0x124, 0x77 | kExt, 0x7FF}));
}

TYPED_TEST(CanConformance, TooManyFiltersAreRefusedAndTheOldOnesStay) {
  VFORCE_OPEN_OR_SKIP(false, false);
  std::array<CanFilter, kCanMaxFilters + 1> many{};
  for (std::size_t i = 0; i < many.size(); ++i)
    many[i] = CanFilter{static_cast<std::uint32_t>(0x200 + i), 0x7FF, false};
  ASSERT_EQ(this->bus_.b().set_filters(many.data(), kCanMaxFilters),
            CanStatus::kOk);  // 16: the most allowed
  EXPECT_EQ(this->bus_.b().set_filters(many.data(), kCanMaxFilters + 1),
            CanStatus::kInvalidArgument);
  EXPECT_EQ(this->bus_.b().set_filters(nullptr, 1), CanStatus::kInvalidArgument);
  const auto ids = ids_through(this->bus_, {data_frame(0x200, 0), data_frame(0x20F, 0),
                                            data_frame(0x210, 0), data_frame(0x1FF, 0)});
  EXPECT_EQ(ids,
            (std::vector<std::uint32_t>{0x200, 0x20F}));  // still the 16 filters of 0x200…0x20F
}

TYPED_TEST(CanConformance, BurstOf100FramesKeepsItsOrder) {
  VFORCE_OPEN_OR_SKIP(false, false);
  std::vector<CanFrame> burst;
  for (std::uint32_t i = 0; i < 100; ++i) {
    burst.push_back(data_frame(0x100 + (i * 37) % 0x600, static_cast<std::uint8_t>(i % 9),
                               i % 3 == 0, static_cast<std::uint8_t>(i)));
  }
  expect_round_trip(this->bus_, burst);
}

TYPED_TEST(CanConformance, ReceiveTimestampsAreNonZeroAndNonDecreasing) {
  VFORCE_OPEN_OR_SKIP(false, false);
  constexpr int kFrames = 50;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_EQ(this->bus_.a().send(data_frame(0x10, 1, false, static_cast<std::uint8_t>(i))),
              CanStatus::kOk);
    if (i % 5 == 4) this->bus_.advance_time();
  }
  std::int64_t previous_ns = 0;
  for (int i = 0; i < kFrames; ++i) {
    CanFrame got;
    ASSERT_EQ(this->bus_.receive(this->bus_.b(), got), CanStatus::kOk);
    EXPECT_GT(got.timestamp_ns, 0);
    EXPECT_GE(got.timestamp_ns, previous_ns) << "frame " << i;
    previous_ns = got.timestamp_ns;
  }
}

// What both transports can honour when a receiver is not read: the sender eventually gets
// kWouldBlock, or the receiver counts the frames it had to drop (SocketCAN: SO_RXQ_OVFL; the
// virtual bus: its queue depth). Either way the frames that do arrive are in order, and the bus
// works again once the receiver has caught up.
TYPED_TEST(CanConformance, FloodingAReceiverEndsInWouldBlockOrCountedOverruns) {
  VFORCE_OPEN_OR_SKIP(false, false);
  constexpr std::uint32_t kAttempts = 20'000;
  std::uint32_t sent = 0;
  bool would_block = false;
  for (std::uint32_t i = 0; i < kAttempts; ++i) {
    CanFrame f = data_frame(0x100, 4);
    std::memcpy(f.data.data(), &i, sizeof(i));
    const CanStatus status = this->bus_.a().send(f);
    if (status == CanStatus::kWouldBlock) {
      would_block = true;
      break;
    }
    ASSERT_EQ(status, CanStatus::kOk);
    ++sent;
  }
  this->bus_.settle();
  std::uint32_t received = 0;
  std::int64_t last_counter = -1;
  CanFrame got;
  while (this->bus_.b().receive(got) == CanStatus::kOk) {
    std::uint32_t counter = 0;
    std::memcpy(&counter, got.data.data(), sizeof(counter));
    EXPECT_GT(std::int64_t{counter}, last_counter);
    last_counter = counter;
    ++received;
  }
  EXPECT_GT(received, 0u);
  EXPECT_LE(received, sent);

  // The bus works again once the receiver has caught up. (SocketCAN reports its drop count with
  // the next frame queued after the drops, so the count is read after this one.)
  const CanFrame after = data_frame(0x101, 1);
  ASSERT_EQ(this->bus_.a().send(after), CanStatus::kOk);
  ASSERT_EQ(this->bus_.receive(this->bus_.b(), got), CanStatus::kOk);
  EXPECT_TRUE(same_frame(after, got));
  const std::uint64_t overruns = this->bus_.b_rx_overruns();
  EXPECT_TRUE(would_block || overruns > 0) << "sent " << sent << ", received " << received
                                           << ", no kWouldBlock, " << overruns << " overruns";
  EXPECT_LE(received + overruns, sent);
}

TYPED_TEST(CanConformance, SendReceiveAndFiltersDoNotAllocate) {
  VFORCE_OPEN_OR_SKIP(false, false);
  const std::array<CanFilter, 2> filters{CanFilter{0x100, 0x700, false}, CanFilter{0x0, 0x0, true}};
  std::array<CanStatus, 3 * 64 + 2> statuses{};
  std::size_t n = 0;
  vforce::testing::start_counting_heap_calls();
  statuses[n++] = this->bus_.b().set_filters(filters.data(), filters.size());
  for (std::uint32_t i = 0; i < 64; ++i) {
    statuses[n++] = this->bus_.a().send(data_frame(0x100 + i, 8));
    CanFrame got;
    statuses[n++] = this->bus_.receive(this->bus_.b(), got);
    statuses[n++] = this->bus_.b().receive(got) == CanStatus::kWouldBlock ? CanStatus::kOk
                                                                          : CanStatus::kIoError;
  }
  statuses[n++] = this->bus_.b().set_filters(nullptr, 0);
  EXPECT_EQ(vforce::testing::stop_counting_heap_calls(), 0u);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(statuses[i], CanStatus::kOk) << "call " << i;
}

}  // namespace
}  // namespace vforce::hal
