// The bus budget (hal/include/vforce/hal/can/bus_budget.hpp): worst-case frame lengths against hand
// counts and against an exhaustive bit-stuffing search, frame times with and without bit rate
// switching, every invalid input, the reference rig's load on classic CAN and CAN FD, and the 80 %
// limit. With VFORCE_BUSLOAD_EXE defined, also vforce-busload as a user runs it.
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <set>
#include <string>

#include "vforce/hal/can/bus_budget.hpp"

#ifdef VFORCE_BUSLOAD_EXE
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#endif

namespace vforce::hal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr BusConfig kClassicBus{1e6, 0.0};
constexpr BusConfig kFdBus{1e6, 5e6};

// Usable in constant expressions: the master may check a fixed configuration at compile time.
static_assert(classic_frame_bits(8, false) == 135);
static_assert(fd_frame_bits(12, false).total() == 187);
static_assert(reference_rig_frames(false, 1000.0).count == 16);

constexpr double rig_total_load(bool fd) {
  BudgetReport report;
  static_cast<void>(
      check_budget(reference_rig_frames(fd, 1000.0), reference_rig_bus(fd), 0.0, report));
  return report.total_load;
}
static_assert(rig_total_load(false) > 1.17 && rig_total_load(false) < 1.18);
static_assert(rig_total_load(true) > 0.45 && rig_total_load(true) < 0.46);

// ---- bit stuffing --------------------------------------------------------------------------

// The stuff bits a transmitter inserts into `length` bits of `pattern` (bit i = bit i of the
// stream): after five equal bits, one opposite bit, which starts the next run.
std::uint32_t stuff_bits_of(std::uint32_t pattern, std::uint32_t length) {
  std::uint32_t inserted = 0;
  int run = 0;
  int last = -1;
  for (std::uint32_t i = 0; i < length; ++i) {
    const int bit = static_cast<int>((pattern >> i) & 1u);
    run = bit == last ? run + 1 : 1;
    last = bit;
    if (run == 5) {
      ++inserted;
      last = 1 - bit;  // the stuff bit
      run = 1;
    }
  }
  return inserted;
}

TEST(BitStuffing, WorstCaseFormulaIsTheMaximumOverEveryPattern) {
  for (std::uint32_t length = 1; length <= 18; ++length) {
    std::uint32_t worst = 0;
    for (std::uint32_t pattern = 0; pattern < (1u << length); ++pattern) {
      const std::uint32_t n = stuff_bits_of(pattern, length);
      if (n > worst) worst = n;
    }
    EXPECT_EQ(worst_case_stuff_bits(length), worst) << "region of " << length << " bits";
  }
  EXPECT_EQ(worst_case_stuff_bits(0), 0u);
}

// ---- classic CAN ---------------------------------------------------------------------------

// Hand counts with C = g + 8n + 13 + floor((g + 8n − 1) / 4), g = 34 standard, 54 extended.
TEST(ClassicFrameBits, MatchesHandCounts) {
  EXPECT_EQ(classic_frame_bits(0, false), 55u);   // 34 + 13 + floor(33 / 4) = 47 + 8
  EXPECT_EQ(classic_frame_bits(1, false), 65u);   // 42 + 13 + floor(41 / 4) = 55 + 10
  EXPECT_EQ(classic_frame_bits(2, false), 75u);   // 50 + 13 + floor(49 / 4) = 63 + 12
  EXPECT_EQ(classic_frame_bits(4, false), 95u);   // 66 + 13 + floor(65 / 4) = 79 + 16
  EXPECT_EQ(classic_frame_bits(6, false), 115u);  // 82 + 13 + floor(81 / 4) = 95 + 20
  EXPECT_EQ(classic_frame_bits(8, false), 135u);  // 98 + 13 + floor(97 / 4) = 111 + 24
  EXPECT_EQ(classic_frame_bits(0, true), 80u);    // 54 + 13 + floor(53 / 4) = 67 + 13
  EXPECT_EQ(classic_frame_bits(8, true), 160u);   // 118 + 13 + floor(117 / 4) = 131 + 29
}

TEST(ClassicFrameBits, RejectsMoreThanEightBytes) {
  EXPECT_EQ(classic_frame_bits(9, false), 0u);
  EXPECT_EQ(classic_frame_bits(64, true), 0u);
}

TEST(ClassicFrameBits, GrowsWithDataLengthAndIdentifierLength) {
  for (std::size_t n = 1; n <= 8; ++n) {
    EXPECT_GT(classic_frame_bits(n, false), classic_frame_bits(n - 1, false)) << n;
    EXPECT_GT(classic_frame_bits(n, true), classic_frame_bits(n - 1, true)) << n;
  }
  for (std::size_t n = 0; n <= 8; ++n) {
    EXPECT_GT(classic_frame_bits(n, true), classic_frame_bits(n, false)) << n;
    // At least the unstuffed frame, at most 25 % more stuffed bits.
    const std::uint32_t plain = 47u + 8u * static_cast<std::uint32_t>(n);
    EXPECT_GE(classic_frame_bits(n, false), plain);
    EXPECT_LE(classic_frame_bits(n, false),
              plain + (34u + 8u * static_cast<std::uint32_t>(n)) / 4u);
  }
}

// ---- CAN FD --------------------------------------------------------------------------------

TEST(FdFrameBits, MatchesHandCounts) {
  // Standard: A = 17, L = 22 + 8n, S = floor((L − 1) / 4), min(S, 4) at nominal.
  // n = 0: L = 22, S = 5: nominal 17 + 4 + 13 = 34, data 5 + 0 + 1 + 27 = 33.
  EXPECT_EQ(fd_frame_bits(0, false).nominal_bits, 34u);
  EXPECT_EQ(fd_frame_bits(0, false).data_bits, 33u);
  // n = 8: L = 86, S = 21: data 5 + 64 + 17 + 27 = 113.
  EXPECT_EQ(fd_frame_bits(8, false).total(), 147u);
  // n = 12: L = 118, S = 29: data 5 + 96 + 25 + 27 = 153.
  EXPECT_EQ(fd_frame_bits(12, false).nominal_bits, 34u);
  EXPECT_EQ(fd_frame_bits(12, false).data_bits, 153u);
  // n = 16: L = 150, S = 37: data 5 + 128 + 33 + 27 = 193.
  EXPECT_EQ(fd_frame_bits(16, false).total(), 227u);
  // n = 20 (CRC-21): L = 182, S = 45: data 5 + 160 + 41 + 32 = 238.
  EXPECT_EQ(fd_frame_bits(20, false).total(), 272u);
  // n = 64: L = 534, S = 133: data 5 + 512 + 129 + 32 = 678.
  EXPECT_EQ(fd_frame_bits(64, false).total(), 712u);
  // Extended, n = 0: A = 36, L = 41, S = 10, min(10, 8) at nominal: 36 + 8 + 13 = 57; data
  // 5 + 0 + 2 + 27 = 34.
  EXPECT_EQ(fd_frame_bits(0, true).nominal_bits, 57u);
  EXPECT_EQ(fd_frame_bits(0, true).data_bits, 34u);
}

// The Linux kernel's worst case (include/linux/can/length.h, can_frame_bits with bit stuffing and
// intermission): stuffed(header + 8n) + CRC field (stuff count, CRC, delimiter, fixed stuff bits:
// 28 or 33) + ACK slot, ACK delimiter, EOF (9) + intermission (3), header 22 or 41.
TEST(FdFrameBits, TotalsMatchTheLinuxKernelWorstCase) {
  constexpr std::array<std::size_t, 15> kLengths{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48};
  for (const bool extended : {false, true}) {
    for (const std::size_t n : kLengths) {
      const std::uint32_t destuffed = (extended ? 41u : 22u) + 8u * static_cast<std::uint32_t>(n);
      const std::uint32_t linux_bits =
          destuffed + (destuffed - 1u) / 4u + (n <= 16 ? 28u : 33u) + 9u + 3u;
      EXPECT_EQ(fd_frame_bits(n, extended).total(), linux_bits)
          << n << (extended ? " ext" : " std");
    }
  }
  EXPECT_EQ(fd_frame_bits(64, true).total(), 41u + 512u + (41u + 512u - 1u) / 4u + 33u + 12u);
}

TEST(FdFrameBits, RejectsInvalidLengths) {
  for (const std::size_t n : {9u, 10u, 13u, 17u, 33u, 63u, 65u, 255u}) {
    EXPECT_EQ(fd_frame_bits(n, false).total(), 0u) << n;
  }
}

TEST(FdFrameBits, GrowsWithDataLengthAndCrcSwitchesAt20Bytes) {
  constexpr std::array<std::size_t, 16> kLengths{0, 1,  2,  3,  4,  5,  6,  7,
                                                 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::size_t i = 1; i < kLengths.size(); ++i) {
    EXPECT_GT(fd_frame_bits(kLengths[i], false).total(),
              fd_frame_bits(kLengths[i - 1], false).total());
    EXPECT_GT(fd_frame_bits(kLengths[i], false).data_bits,
              fd_frame_bits(kLengths[i - 1], false).data_bits);
    EXPECT_EQ(fd_frame_bits(kLengths[i], false).nominal_bits,
              34u);  // the arbitration part is fixed
  }
  // 16 → 20 bytes: 32 data bits, 8 more stuff bits, 5 more CRC-field bits (CRC-21, one more
  // fixed stuff bit).
  EXPECT_EQ(fd_frame_bits(20, false).total() - fd_frame_bits(16, false).total(), 32u + 8u + 5u);
}

TEST(FdPaddedLength, RoundsUpToTheNextValidLength) {
  EXPECT_EQ(fd_padded_length(0), 0u);
  EXPECT_EQ(fd_padded_length(8), 8u);
  EXPECT_EQ(fd_padded_length(9), 12u);
  EXPECT_EQ(fd_padded_length(10), 12u);
  EXPECT_EQ(fd_padded_length(16), 16u);
  EXPECT_EQ(fd_padded_length(17), 20u);
  EXPECT_EQ(fd_padded_length(33), 48u);
  EXPECT_EQ(fd_padded_length(64), 64u);
  EXPECT_EQ(fd_padded_length(65), 0u);
}

// ---- frame times ---------------------------------------------------------------------------

double time_of(const PeriodicFrame& frame, const BusConfig& bus) {
  double seconds = -1.0;
  EXPECT_EQ(frame_time_s(frame, bus, seconds), BudgetStatus::kOk);
  return seconds;
}

TEST(FrameTime, ClassicIsBitsOverBitRate) {
  EXPECT_DOUBLE_EQ(time_of({0x181, 8, false, false, 1e-3, "x"}, kClassicBus), 135e-6);
  EXPECT_DOUBLE_EQ(time_of({0x181, 8, false, false, 1e-3, "x"}, BusConfig{500e3, 0.0}), 270e-6);
  EXPECT_DOUBLE_EQ(time_of({0x181, 8, false, false, 1e-3, "x", true}, kClassicBus), 160e-6);
}

TEST(FrameTime, FdHandValue) {
  // 12 bytes, BRS, 1 / 5 Mbit/s: 34 bits at 1 µs + 153 bits at 0.2 µs = 64.6 µs.
  EXPECT_NEAR(time_of({0x181, 12, true, true, 1e-3, "x"}, kFdBus), 64.6e-6, 1e-12);
  // Without BRS every bit at the nominal rate: 187 µs.
  EXPECT_NEAR(time_of({0x181, 12, true, false, 1e-3, "x"}, kFdBus), 187e-6, 1e-12);
}

TEST(FrameTime, BitRateSwitchShortensEveryFdFrame) {
  constexpr std::array<std::size_t, 16> kLengths{0, 1,  2,  3,  4,  5,  6,  7,
                                                 8, 12, 16, 20, 24, 32, 48, 64};
  for (const std::size_t n : kLengths) {
    const auto bytes = static_cast<std::uint8_t>(n);
    const double plain = time_of({0x100, bytes, true, false, 1e-3, "x"}, kFdBus);
    const double switched = time_of({0x100, bytes, true, true, 1e-3, "x"}, kFdBus);
    EXPECT_LT(switched, plain) << n;
    EXPECT_DOUBLE_EQ(plain, fd_frame_bits(n, false).total() / 1e6) << n;
    // With the data rate equal to the nominal one, switching changes nothing.
    EXPECT_NEAR(time_of({0x100, bytes, true, true, 1e-3, "x"}, BusConfig{1e6, 1e6}), plain, 1e-15)
        << n;
    // A faster data phase is shorter still.
    EXPECT_LT(time_of({0x100, bytes, true, true, 1e-3, "x"}, BusConfig{1e6, 8e6}), switched) << n;
  }
}

// ---- invalid input -------------------------------------------------------------------------

FrameTable one_frame(const PeriodicFrame& frame) {
  FrameTable table;
  EXPECT_TRUE(table.add(frame));
  return table;
}

BudgetStatus check_one(const PeriodicFrame& frame, const BusConfig& bus, double reserve = 0.0) {
  BudgetReport report;
  return check_budget(one_frame(frame), bus, reserve, report);
}

TEST(CheckBudget, RejectsInvalidBitRates) {
  const PeriodicFrame classic{0x181, 8, false, false, 1e-3, "x"};
  const PeriodicFrame fd_brs{0x181, 12, true, true, 1e-3, "x"};
  for (const double rate : {0.0, -1e6, kNaN, kInf, -kInf}) {
    EXPECT_EQ(check_one(classic, BusConfig{rate, 5e6}), BudgetStatus::kInvalidNominalBitrate)
        << rate;
    EXPECT_EQ(check_one(fd_brs, BusConfig{1e6, rate}), BudgetStatus::kInvalidDataBitrate) << rate;
  }
  // Data bit rate below the nominal one.
  EXPECT_EQ(check_one(fd_brs, BusConfig{1e6, 0.5e6}), BudgetStatus::kInvalidDataBitrate);
  // The data bit rate only matters with BRS: a classic bus has none.
  EXPECT_EQ(check_one(classic, BusConfig{1e6, 0.0}), BudgetStatus::kOk);
  EXPECT_EQ(check_one({0x181, 12, true, false, 1e-3, "x"}, BusConfig{1e6, kNaN}),
            BudgetStatus::kOk);
}

TEST(CheckBudget, RejectsInvalidPeriods) {
  for (const double period : {0.0, -1e-3, kNaN, kInf}) {
    EXPECT_EQ(check_one({0x181, 8, false, false, period, "x"}, kClassicBus),
              BudgetStatus::kInvalidPeriod)
        << period;
  }
}

TEST(CheckBudget, RejectsInvalidLengthsIdsAndFlags) {
  EXPECT_EQ(check_one({0x181, 9, false, false, 1e-3, "x"}, kClassicBus),
            BudgetStatus::kClassicTooLong);
  EXPECT_EQ(check_one({0x181, 10, true, true, 1e-3, "x"}, kFdBus), BudgetStatus::kInvalidFdLength);
  EXPECT_EQ(check_one({0x181, 65, true, false, 1e-3, "x"}, kFdBus), BudgetStatus::kInvalidFdLength);
  EXPECT_EQ(check_one({0x181, 8, false, true, 1e-3, "x"}, kClassicBus),
            BudgetStatus::kBrsWithoutFd);
  EXPECT_EQ(check_one({0x800, 8, false, false, 1e-3, "x"}, kClassicBus), BudgetStatus::kInvalidId);
  EXPECT_EQ(check_one({0x2000'0000, 8, false, false, 1e-3, "x", true}, kClassicBus),
            BudgetStatus::kInvalidId);
  EXPECT_EQ(check_one({0x1FFF'FFFF, 8, false, false, 1e-3, "x", true}, kClassicBus),
            BudgetStatus::kOk);
  EXPECT_EQ(check_one({0x7FF, 64, true, true, 1e-3, "x"}, kFdBus), BudgetStatus::kOk);
}

TEST(CheckBudget, NamesTheFirstInvalidFrame) {
  FrameTable table = reference_rig_frames(false, 1000.0);
  table.frames[3].data_bytes = 9;
  table.frames[5].period_s = 0.0;
  BudgetReport report;
  EXPECT_EQ(check_budget(table, kClassicBus, 0.0, report), BudgetStatus::kClassicTooLong);
  EXPECT_EQ(report.bad_frame, 3u);
}

TEST(CheckBudget, RejectsAnInvalidReserveAndAnOverfullTable) {
  const FrameTable table = reference_rig_frames(true, 1000.0);
  BudgetReport report;
  for (const double reserve : {-0.01, 1.0, kNaN, kInf}) {
    EXPECT_EQ(check_budget(table, kFdBus, reserve, report), BudgetStatus::kInvalidReserve)
        << reserve;
  }
  FrameTable full;
  for (std::size_t i = 0; i < kMaxPeriodicFrames; ++i) {
    EXPECT_TRUE(full.add({static_cast<std::uint32_t>(0x100 + i), 0, false, false, 1.0, "x"}));
  }
  EXPECT_FALSE(full.add({0x7FF, 0, false, false, 1.0, "x"}));
  EXPECT_EQ(full.count, kMaxPeriodicFrames);
  EXPECT_EQ(check_budget(full, kClassicBus, 0.0, report), BudgetStatus::kOk);
  full.count = kMaxPeriodicFrames + 1;
  EXPECT_EQ(check_budget(full, kClassicBus, 0.0, report), BudgetStatus::kTooManyFrames);
}

TEST(CheckBudget, StatusesAreDistinctAndNamed) {
  std::set<std::string> names;
  for (std::uint8_t s = 0; s <= static_cast<std::uint8_t>(BudgetStatus::kInvalidReserve); ++s) {
    names.insert(to_string(static_cast<BudgetStatus>(s)));
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(BudgetStatus::kInvalidReserve) + 1u);
  EXPECT_EQ(names.count("unknown"), 0u);
}

// ---- the 80 % limit ------------------------------------------------------------------------

// n classic 8-byte frames every millisecond on 1 Mbit/s: n · 135 µs per ms.
FrameTable eight_byte_frames(std::size_t n) {
  FrameTable table;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_TRUE(table.add({static_cast<std::uint32_t>(0x181 + i), 8, false, false, 1e-3, "x"}));
  }
  return table;
}

TEST(CheckBudget, RefusesAConfigurationAbove80PercentAndReportsTheLoad) {
  BudgetReport report;
  // 6 · 135 µs / 1 ms = 81 %.
  EXPECT_EQ(check_budget(eight_byte_frames(6), kClassicBus, 0.0, report),
            BudgetStatus::kOverBudget);
  EXPECT_NEAR(report.periodic_load, 0.81, 1e-12);
  EXPECT_NEAR(report.total_load, 0.81, 1e-12);
  EXPECT_DOUBLE_EQ(report.limit, 0.80);
  EXPECT_EQ(report.bad_frame, kNoFrame);
  // 5 · 135 µs / 1 ms = 67.5 %: inside.
  EXPECT_EQ(check_budget(eight_byte_frames(5), kClassicBus, 0.0, report), BudgetStatus::kOk);
  EXPECT_NEAR(report.total_load, 0.675, 1e-12);
  // The same, with 20 % set aside for EMCY and SDO: 87.5 %, refused.
  EXPECT_EQ(check_budget(eight_byte_frames(5), kClassicBus, 0.20, report),
            BudgetStatus::kOverBudget);
  EXPECT_NEAR(report.periodic_load, 0.675, 1e-12);
  EXPECT_DOUBLE_EQ(report.reserve, 0.20);
  EXPECT_NEAR(report.total_load, 0.875, 1e-12);
}

TEST(CheckBudget, ExactlyAtTheLimitPasses) {
  // 55 bits at 1 bit/s every 68.75 s: 55 / 68.75 = 0.8 (exact operands, one rounding).
  BudgetReport report;
  EXPECT_EQ(check_budget(one_frame({0x080, 0, false, false, 68.75, "x"}), BusConfig{1.0, 0.0}, 0.0,
                         report),
            BudgetStatus::kOk);
  EXPECT_EQ(report.total_load, kBusLoadLimit);
  EXPECT_EQ(check_budget(one_frame({0x080, 0, false, false, 68.7, "x"}), BusConfig{1.0, 0.0}, 0.0,
                         report),
            BudgetStatus::kOverBudget);
}

TEST(WorstCaseLoad, IsTheSumOfTimeOverPeriod) {
  FrameTable table;
  ASSERT_TRUE(table.add({0x080, 0, false, false, 1e-3, "sync"}));      // 55 µs / 1 ms
  ASSERT_TRUE(table.add({0x181, 12, true, true, 2e-3, "fd"}));         // 64.6 µs / 2 ms
  ASSERT_TRUE(table.add({0x701, 1, false, false, 0.1, "heartbeat"}));  // 65 µs / 100 ms
  BudgetReport report;
  ASSERT_EQ(worst_case_load(table, kFdBus, report), BudgetStatus::kOk);
  EXPECT_NEAR(report.periodic_load, 0.055 + 0.0323 + 0.00065, 1e-12);
}

// ---- the reference rig ---------------------------------------------------------------------

TEST(ReferenceRig, FramesAreTheDocumentedPdoSet) {
  const FrameTable classic = reference_rig_frames(false, 1000.0);
  const FrameTable fd = reference_rig_frames(true, 1000.0);
  ASSERT_EQ(classic.count, 16u);
  ASSERT_EQ(fd.count, 12u);
  const std::set<std::uint32_t> classic_ids{0x080, 0x201, 0x202, 0x181, 0x182, 0x281, 0x282, 0x183,
                                            0x283, 0x184, 0x284, 0x77F, 0x701, 0x702, 0x703, 0x704};
  const std::set<std::uint32_t> fd_ids{0x080, 0x201, 0x202, 0x181, 0x182, 0x183,
                                       0x184, 0x77F, 0x701, 0x702, 0x703, 0x704};
  std::set<std::uint32_t> seen;
  for (std::size_t i = 0; i < classic.count; ++i) {
    seen.insert(classic.frames[i].id);
    EXPECT_FALSE(classic.frames[i].fd);
    EXPECT_EQ(check_frame(classic.frames[i], reference_rig_bus(false)), BudgetStatus::kOk) << i;
  }
  EXPECT_EQ(seen, classic_ids);
  seen.clear();
  for (std::size_t i = 0; i < fd.count; ++i) {
    seen.insert(fd.frames[i].id);
    EXPECT_EQ(check_frame(fd.frames[i], reference_rig_bus(true)), BudgetStatus::kOk) << i;
  }
  EXPECT_EQ(seen, fd_ids);
}

TEST(ReferenceRig, ClassicLoadAt1kHzIsOverBudget) {
  // Per 1 ms cycle, bits at 1 Mbit/s (= µs):
  //   SYNC 0 B                       55
  //   RPDO1 4 B × 2 drives       2 ×  95 = 190
  //   TPDO1 6 B × 2 drives       2 × 115 = 230
  //   TPDO2 4 B × 2 drives       2 ×  95 = 190
  //   F/T TPDO1 8 B + TPDO2 2 B  135 + 75 = 210
  //   camera TPDO1 + TPDO2 8 B   2 × 135 = 270
  //                                       1145 µs per 1000 µs = 114.5 %
  //   heartbeats 1 B × 5 every 10 ms: 5 × 65 µs / 10 ms = 3.25 %
  //   total 117.75 %
  BudgetReport report;
  EXPECT_EQ(
      check_budget(reference_rig_frames(false, 1000.0), reference_rig_bus(false), 0.0, report),
      BudgetStatus::kOverBudget);
  EXPECT_NEAR(report.periodic_load, 1.1775, 1e-9);
  EXPECT_NEAR(report.total_load, 1.1775, 1e-9);
  // At 500 Hz it fits: 1145 · 0.5 / 1000 + 3.25 % = 60.5 %.
  EXPECT_EQ(check_budget(reference_rig_frames(false, 500.0), reference_rig_bus(false), 0.0, report),
            BudgetStatus::kOk);
  EXPECT_NEAR(report.total_load, 0.605, 1e-9);
}

TEST(ReferenceRig, FdLoadAt1kHzIsInsideTheBudget) {
  // Per 1 ms cycle, nominal 1 Mbit/s, data 5 Mbit/s:
  //   SYNC (classic) 0 B                               55.0 µs
  //   RPDO1 4 B × 2: 34 nominal + 73 data bits  2 ×  48.6 =  97.2
  //   TPDO1 12 B × 2: 34 + 153                  2 ×  64.6 = 129.2
  //   F/T TPDO1 12 B                                   64.6
  //   camera TPDO1 16 B: 34 + 193                      72.6
  //                                                   418.6 µs per 1000 µs = 41.86 %
  //   heartbeats (classic) as above                                          3.25 %
  //   total 45.11 %
  BudgetReport report;
  EXPECT_EQ(check_budget(reference_rig_frames(true, 1000.0), reference_rig_bus(true), 0.0, report),
            BudgetStatus::kOk);
  EXPECT_NEAR(report.total_load, 0.4511, 1e-9);
  // It is the bit rate switch that pays: without it an FD frame is longer than the classic one
  // (4 bytes: 107 against 95 bits).
  EXPECT_EQ(fd_frame_bits(4, false).total(), 107u);
  EXPECT_GT(fd_frame_bits(4, false).total(), classic_frame_bits(4, false));
}

TEST(ReferenceRig, AnInvalidControlRateIsRefused) {
  BudgetReport report;
  for (const double rate : {0.0, -1000.0, kNaN, kInf}) {
    EXPECT_EQ(
        check_budget(reference_rig_frames(false, rate), reference_rig_bus(false), 0.0, report),
        BudgetStatus::kInvalidPeriod)
        << rate;
    EXPECT_EQ(report.bad_frame, 0u);
  }
}

// ---- vforce-busload ------------------------------------------------------------------------

#ifdef VFORCE_BUSLOAD_EXE
struct Outcome {
  int exit_code;
  std::string out;
  std::string err;
};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

Outcome run_busload(const std::string& args) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (std::string("vforce_busload_") + info->name());
  std::filesystem::create_directories(dir);
  const std::string command = std::string(VFORCE_BUSLOAD_EXE) + " " + args + " >" +
                              (dir / "out.txt").string() + " 2>" + (dir / "err.txt").string();
  const int status = std::system(command.c_str());
  Outcome outcome{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "out.txt"),
                  slurp(dir / "err.txt")};
  std::filesystem::remove_all(dir);
  return outcome;
}

TEST(BusloadCli, DefaultPrintsBothAndFailsOnTheClassicBudget) {
  const Outcome o = run_busload("");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.out.find("classic CAN, 1000000 bit/s"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("CAN FD, nominal 1000000 bit/s, data 5000000 bit/s"), std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("total worst-case load 117.750 %"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("total worst-case load 45.110 %"), std::string::npos) << o.out;
  EXPECT_NE(o.err.find("classic CAN at 1000 Hz is over budget: worst-case load 117.75 %"),
            std::string::npos)
      << o.err;
}

TEST(BusloadCli, FdOnlyIsInsideTheBudget) {
  const Outcome o = run_busload("--fd --data-bitrate 5000000");
  EXPECT_EQ(o.exit_code, 0) << o.err;
  EXPECT_EQ(o.out.find("classic CAN,"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("camera TPDO1 u,v,counter,age"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("34+193"), std::string::npos) << o.out;
}

TEST(BusloadCli, ClassicAtALowerRateOrWithAReserve) {
  EXPECT_EQ(run_busload("--classic --rate 500").exit_code, 0);
  EXPECT_EQ(run_busload("--classic --rate 500 --reserve 25").exit_code, 2);  // 60.5 % + 25 %
  EXPECT_EQ(run_busload("--fd --data-bitrate 2000000").exit_code, 0);
}

TEST(BusloadCli, BadArguments) {
  EXPECT_EQ(run_busload("--help").exit_code, 0);
  for (const char* args :
       {"--rate 0", "--rate abc", "--rate", "--bitrate -1", "--fd --data-bitrate 500000",
        "--reserve 100", "--classic --fd", "--frobnicate"}) {
    const Outcome o = run_busload(args);
    EXPECT_EQ(o.exit_code, 2) << args;
    EXPECT_NE(o.err.find("vforce-busload: "), std::string::npos) << args;
  }
}
#endif

}  // namespace
}  // namespace vforce::hal
