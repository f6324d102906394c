// The bus budget of the periodic CAN traffic: worst-case frame lengths (bit stuffing included) of
// classic CAN and CAN FD frames, the worst-case bus load of a set of periodic frames, and the check
// the CANopen master runs once, when it loads its configuration, that refuses a PDO set whose
// worst-case load is above 80 % of the bus.
//
// Header-only, constexpr, no heap, no exceptions: every error is a returned status.
//
// What is counted. The load is Σ C_i / T_i over the periodic frames: C_i is the worst-case time the
// frame occupies the bus (from its start of frame to the end of the 3-bit intermission that must
// follow it before the next frame may start), T_i its period. Not counted: bus idle, error and
// overload frames, retransmissions after an error, and the traffic that is not periodic (EMCY,
// SDO, NMT commands, boot-up). Those are what the 20 % headroom is for; check_budget() takes an
// extra reserve (a fraction of the bus) for a configuration that wants it spelled out.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "vforce/hal/can/can_frame.hpp"

namespace vforce::hal {

// ---------------------------------------------------------------------------------------------
// Worst-case frame lengths
// ---------------------------------------------------------------------------------------------
//
// Bit stuffing (ISO 11898-1): after five consecutive bits of the same value the transmitter inserts
// one bit of the opposite value. The stuff bit itself starts the next run, so in the worst case
// (1 1111o 0000i 1111o …) the first stuff bit comes after 5 bits and every further one after 4: a
// stuffed region of L bits gains at most floor((L − 1) / 4) stuff bits.
//
// Classic CAN, data frame (ISO 11898-1; worst case as in R. I. Davis, A. Burns, R. J. Bril,
// J. J. Lukkien, "Controller Area Network (CAN) schedulability analysis: Refuted, revisited and
// revised", Real-Time Systems 35(3), 2007: their worst-case transmission time C_m / τ_bit):
//
//   C = g + 8n + 13 + floor((g + 8n − 1) / 4)   bits
//
//   stuffed, g + 8n bits            standard (g = 34)   extended (g = 54)
//     start of frame                         1                   1
//     identifier                            11                  31 (11 base, SRR, IDE, 18)
//     RTR, IDE, r0 / RTR, r1, r0             3                   3
//     DLC                                    4                   4
//     data                                  8n                  8n
//     CRC sequence                          15                  15
//   not stuffed, 13 bits: CRC delimiter 1, ACK slot 1, ACK delimiter 1, end of frame 7,
//     intermission 3 (the minimum inter-frame space).
//
//   e.g. standard: n = 0 → 55 bits, n = 8 → 135 bits; extended: n = 0 → 80, n = 8 → 160.
//   The Linux kernel's can_frame_bits() (include/linux/can/length.h, worst-case stuffing and
//   intermission on) gives the same numbers.
//
// CAN FD, FD base/extended format (ISO 11898-1:2015):
//
//   field                                  bits        stuffing   bit rate with BRS set
//   start of frame                            1        dynamic    nominal
//   identifier, standard: 11                 11 / 31   dynamic    nominal
//     extended: 11 base + SRR 1 + IDE 1 + 18
//   RRS                                       1        dynamic    nominal
//   IDE (standard format only)                1 / 0    dynamic    nominal
//   FDF, res                                  2        dynamic    nominal
//   BRS                                       1        dynamic    nominal (the switch is at its
//                                                                 sample point: counted whole)
//   ESI                                       1        dynamic    data
//   DLC                                       4        dynamic    data
//   data                                     8n        dynamic    data
//   stuff count (3 Gray-coded + 1 parity)     4        fixed      data
//   CRC sequence: CRC-17 (n ≤ 16)            17 / 21   fixed      data
//                 CRC-21 (n > 16)
//   fixed stuff bits: one before the stuff    6 / 7    —          data
//     count, then one after every 4 bits
//   CRC delimiter                             1        none       nominal (switches back at its
//                                                                 sample point: counted whole)
//   ACK slot, ACK delimiter                   2        none       nominal
//   end of frame                              7        none       nominal
//   intermission                              3        none       nominal
//
//   Arbitration part A (SOF … BRS): 17 bits standard, 36 extended. Dynamically stuffed region
//   L = A + 5 + 8n (SOF … data); at most floor((L − 1) / 4) dynamic stuff bits, of which at most
//   floor((A − 1) / 4) can fall in the arbitration part. As many as possible are put there, where
//   bits are slower, and the rest in the data phase.
//
//   S = floor((L − 1) / 4),  S_A = min(S, floor((A − 1) / 4))
//   nominal bits = A + S_A + 13
//   data bits    = 5 + 8n + (S − S_A) + (27 if n ≤ 16, else 32)
//
//   e.g. standard: n = 0 → 67 bits (34 nominal + 33 data), n = 8 → 147, n = 12 → 187 (34 + 153),
//   n = 16 → 227, n = 64 → 712; extended n = 0 → 91. The totals equal the Linux kernel's
//   can_frame_bits(is_fd = true, bitstuffing = true, intermission = true) (which counts the same
//   fields, all at one rate).
//
//   Assumptions, each erring long: (1) BRS and the CRC delimiter are counted whole at the nominal
//   rate, though each switches rate at its sample point; (2) a dynamic stuff bit after the last
//   data bit is counted in addition to the first fixed stuff bit (whether or not the controller
//   sends both, the count here is not lower); (3) the worst-case stuffing pattern is assumed even
//   where the fixed values of RRS, IDE, FDF and res make it unreachable. Each costs at most a few
//   bits a frame. With BRS clear every bit is at the nominal rate.

// Bits the worst-case stuffing can add to a region of stuffed_bits bits: floor((L − 1) / 4), and 0
// for an empty region. Never fails.
[[nodiscard]] constexpr std::uint32_t worst_case_stuff_bits(std::uint32_t stuffed_bits) {
  return stuffed_bits == 0 ? 0u : (stuffed_bits - 1u) / 4u;
}

inline constexpr std::uint32_t kClassicStuffedOverheadStandard = 34;  // g, standard identifier
inline constexpr std::uint32_t kClassicStuffedOverheadExtended = 54;  // g, extended identifier
inline constexpr std::uint32_t kFrameTrailerBits = 13;  // CRC delim, ACK slot + delim, EOF, IFS
inline constexpr std::uint32_t kFdArbitrationBitsStandard = 17;  // SOF … BRS
inline constexpr std::uint32_t kFdArbitrationBitsExtended = 36;  // SOF … BRS
inline constexpr std::uint32_t kFdControlDataPhaseBits = 5;      // ESI + DLC
inline constexpr std::uint32_t kFdCrcFieldBits17 = 4 + 17 + 6;   // stuff count, CRC-17, fixed stuff
inline constexpr std::uint32_t kFdCrcFieldBits21 = 4 + 21 + 7;   // stuff count, CRC-21, fixed stuff

// Worst-case length in bits of a classic CAN data frame with data_bytes data bytes (0 … 8),
// including the 3-bit intermission. Returns 0 (no frame is 0 bits long) when data_bytes > 8.
[[nodiscard]] constexpr std::uint32_t classic_frame_bits(std::size_t data_bytes, bool extended) {
  if (data_bytes > kCanMaxDataBytes) return 0;
  const std::uint32_t g =
      extended ? kClassicStuffedOverheadExtended : kClassicStuffedOverheadStandard;
  const std::uint32_t stuffed = g + 8u * static_cast<std::uint32_t>(data_bytes);
  return stuffed + kFrameTrailerBits + worst_case_stuff_bits(stuffed);
}

// A CAN FD frame's worst-case length, split by the bit rate the bits are sent at when BRS is set.
struct FdFrameBits {
  std::uint32_t nominal_bits = 0;  // SOF … BRS with their stuff bits, CRC delimiter … intermission
  std::uint32_t data_bits = 0;     // ESI … CRC sequence with their stuff bits
  [[nodiscard]] constexpr std::uint32_t total() const { return nominal_bits + data_bits; }
};

// Worst-case length of a CAN FD data frame with data_bytes data bytes, including the 3-bit
// intermission. Returns {0, 0} when data_bytes is not a valid FD length (0 … 8, 12, 16, 20, 24,
// 32, 48, 64).
[[nodiscard]] constexpr FdFrameBits fd_frame_bits(std::size_t data_bytes, bool extended) {
  if (!is_valid_fd_length(data_bytes)) return {};
  const std::uint32_t arbitration =
      extended ? kFdArbitrationBitsExtended : kFdArbitrationBitsStandard;
  const std::uint32_t data_field = 8u * static_cast<std::uint32_t>(data_bytes);
  const std::uint32_t dynamic_region = arbitration + kFdControlDataPhaseBits + data_field;
  const std::uint32_t stuff = worst_case_stuff_bits(dynamic_region);
  const std::uint32_t arbitration_stuff_max = worst_case_stuff_bits(arbitration);
  const std::uint32_t arbitration_stuff =
      stuff < arbitration_stuff_max ? stuff : arbitration_stuff_max;
  const std::uint32_t crc_field = data_bytes <= 16 ? kFdCrcFieldBits17 : kFdCrcFieldBits21;
  FdFrameBits bits;
  bits.nominal_bits = arbitration + arbitration_stuff + kFrameTrailerBits;
  bits.data_bits = kFdControlDataPhaseBits + data_field + (stuff - arbitration_stuff) + crc_field;
  return bits;
}

// The smallest valid CAN FD length that holds payload_bytes (e.g. 10 → 12, 16 → 16); 0 when
// payload_bytes > 64 (0 is also the answer for 0: check payload_bytes <= 64 first).
[[nodiscard]] constexpr std::size_t fd_padded_length(std::size_t payload_bytes) {
  if (payload_bytes > kCanFdMaxDataBytes) return 0;
  std::size_t length = payload_bytes;
  while (!is_valid_fd_length(length)) ++length;
  return length;
}

// ---------------------------------------------------------------------------------------------
// The budget
// ---------------------------------------------------------------------------------------------

// The highest worst-case load (periodic load + reserve) check_budget() accepts.
inline constexpr double kBusLoadLimit = 0.80;

enum class BudgetStatus : std::uint8_t {
  kOk = 0,
  kOverBudget,  // periodic load + reserve is above kBusLoadLimit (the figure is reported)
  kInvalidNominalBitrate,  // the nominal bit rate is not finite, or not > 0
  kInvalidDataBitrate,     // a frame with BRS, and the data bit rate is not finite or below the
                           // nominal one (ISO 11898-1: the data bit time is at most the nominal)
  kInvalidPeriod,          // a frame's period is not finite, or not > 0
  kInvalidFdLength,        // an FD frame's data length is not 0 … 8, 12, 16, 20, 24, 32, 48, 64
  kClassicTooLong,         // a classic frame with more than 8 data bytes
  kBrsWithoutFd,           // bit rate switch on a classic frame
  kInvalidId,              // the identifier does not fit 11 bits (29 with extended)
  kTooManyFrames,          // more frames than kMaxPeriodicFrames
  kInvalidReserve,         // the reserve is not finite, or outside [0, 1)
};

[[nodiscard]] constexpr const char* to_string(BudgetStatus status) {
  switch (status) {
    case BudgetStatus::kOk:
      return "ok";
    case BudgetStatus::kOverBudget:
      return "over budget";
    case BudgetStatus::kInvalidNominalBitrate:
      return "invalid nominal bit rate";
    case BudgetStatus::kInvalidDataBitrate:
      return "invalid data bit rate";
    case BudgetStatus::kInvalidPeriod:
      return "invalid period";
    case BudgetStatus::kInvalidFdLength:
      return "invalid CAN FD data length";
    case BudgetStatus::kClassicTooLong:
      return "more than 8 data bytes on classic CAN";
    case BudgetStatus::kBrsWithoutFd:
      return "bit rate switch on a classic frame";
    case BudgetStatus::kInvalidId:
      return "invalid identifier";
    case BudgetStatus::kTooManyFrames:
      return "too many frames";
    case BudgetStatus::kInvalidReserve:
      return "invalid reserve";
  }
  return "unknown";
}

// One frame sent periodically. The first six members are the configuration's; extended defaults to
// false (an 11-bit identifier, as every CANopen predefined-connection-set object).
struct PeriodicFrame {
  std::uint32_t id = 0;
  std::uint8_t data_bytes = 0;  // the DLC's length: 0 … 8 classic; 0 … 8, 12, 16, … 64 FD
  bool fd = false;              // a CAN FD frame
  bool brs = false;             // FD only: the data phase at the data bit rate
  double period_s = 0.0;        // time between two transmissions, > 0
  const char* name = "";        // for reports; may be null
  bool extended = false;        // 29-bit identifier
};

struct BusConfig {
  double nominal_bitrate_bps = 0.0;  // arbitration phase, and every bit of a classic frame
  double data_bitrate_bps = 0.0;     // FD data phase with BRS; only checked when a frame has BRS
};

inline constexpr std::size_t kMaxPeriodicFrames = 32;

// A fixed-capacity table of periodic frames: frames[0 … count).
struct FrameTable {
  std::array<PeriodicFrame, kMaxPeriodicFrames> frames{};
  std::size_t count = 0;

  // Appends a frame. Returns false (and changes nothing) when the table is full.
  [[nodiscard]] constexpr bool add(const PeriodicFrame& frame) {
    if (count >= kMaxPeriodicFrames) return false;
    frames[count++] = frame;
    return true;
  }
};

inline constexpr std::size_t kNoFrame = std::numeric_limits<std::size_t>::max();

// What check_budget() (or worst_case_load()) found. On an invalid-input status only bad_frame
// (for a per-frame status) is meaningful; on kOk and kOverBudget every load figure is.
struct BudgetReport {
  double periodic_load = 0.0;  // Σ C_i / T_i as a fraction of the bus (1.0 = 100 %)
  double reserve = 0.0;        // the reserve check_budget() was given
  double total_load = 0.0;     // periodic_load + reserve: what is compared with limit
  double limit = kBusLoadLimit;
  std::size_t bad_frame = kNoFrame;  // index of the first invalid frame, for per-frame statuses
};

namespace detail {

// Finite and not NaN, usable in constant expressions (std::isfinite is not constexpr in C++20).
[[nodiscard]] constexpr bool is_finite(double x) {
  return x == x && x != std::numeric_limits<double>::infinity() &&
         x != -std::numeric_limits<double>::infinity();
}

[[nodiscard]] constexpr bool is_positive_finite(double x) {
  return is_finite(x) && x > 0.0;
}

}  // namespace detail

// Checks one frame against the bus. Returns kOk, or, in this order of precedence, kInvalidId,
// kBrsWithoutFd, kClassicTooLong / kInvalidFdLength, kInvalidPeriod, kInvalidDataBitrate. Does not
// check the nominal bit rate (check_bus() does).
[[nodiscard]] constexpr BudgetStatus check_frame(const PeriodicFrame& frame, const BusConfig& bus) {
  const std::uint32_t id_mask = frame.extended ? kCanExtendedIdMask : kCanStandardIdMask;
  if ((frame.id & ~id_mask) != 0) return BudgetStatus::kInvalidId;
  if (frame.brs && !frame.fd) return BudgetStatus::kBrsWithoutFd;
  if (frame.fd) {
    if (!is_valid_fd_length(frame.data_bytes)) return BudgetStatus::kInvalidFdLength;
  } else if (frame.data_bytes > kCanMaxDataBytes) {
    return BudgetStatus::kClassicTooLong;
  }
  if (!detail::is_positive_finite(frame.period_s)) return BudgetStatus::kInvalidPeriod;
  if (frame.fd && frame.brs &&
      (!detail::is_finite(bus.data_bitrate_bps) ||
       !(bus.data_bitrate_bps >= bus.nominal_bitrate_bps))) {
    return BudgetStatus::kInvalidDataBitrate;
  }
  return BudgetStatus::kOk;
}

// Checks the bus on its own. Returns kOk or kInvalidNominalBitrate. (The data bit rate is checked
// per frame, and only for frames with BRS.)
[[nodiscard]] constexpr BudgetStatus check_bus(const BusConfig& bus) {
  return detail::is_positive_finite(bus.nominal_bitrate_bps) ? BudgetStatus::kOk
                                                             : BudgetStatus::kInvalidNominalBitrate;
}

// The worst-case time the frame occupies the bus, in seconds, written to seconds on kOk. Returns
// kOk, or what check_bus() or check_frame() returns; seconds is untouched then.
[[nodiscard]] constexpr BudgetStatus frame_time_s(const PeriodicFrame& frame, const BusConfig& bus,
                                                  double& seconds) {
  if (const BudgetStatus s = check_bus(bus); s != BudgetStatus::kOk) return s;
  if (const BudgetStatus s = check_frame(frame, bus); s != BudgetStatus::kOk) return s;
  if (!frame.fd) {
    seconds = static_cast<double>(classic_frame_bits(frame.data_bytes, frame.extended)) /
              bus.nominal_bitrate_bps;
    return BudgetStatus::kOk;
  }
  const FdFrameBits bits = fd_frame_bits(frame.data_bytes, frame.extended);
  const double data_rate = frame.brs ? bus.data_bitrate_bps : bus.nominal_bitrate_bps;
  seconds = static_cast<double>(bits.nominal_bits) / bus.nominal_bitrate_bps +
            static_cast<double>(bits.data_bits) / data_rate;
  return BudgetStatus::kOk;
}

// The worst-case bit count of the frame (all phases), or 0 for a length the frame type cannot
// carry.
[[nodiscard]] constexpr std::uint32_t frame_bits(const PeriodicFrame& frame) {
  return frame.fd ? fd_frame_bits(frame.data_bytes, frame.extended).total()
                  : classic_frame_bits(frame.data_bytes, frame.extended);
}

// The worst-case load Σ C_i / T_i of table on bus, into out.periodic_load (out.total_load too;
// out.reserve 0). Returns kOk, kTooManyFrames (count > kMaxPeriodicFrames), kInvalidNominalBitrate,
// or the first invalid frame's check_frame() status with its index in out.bad_frame. Never returns
// kOverBudget: it computes, check_budget() judges.
[[nodiscard]] constexpr BudgetStatus worst_case_load(const FrameTable& table, const BusConfig& bus,
                                                     BudgetReport& out) {
  out = BudgetReport{};
  if (table.count > kMaxPeriodicFrames) return BudgetStatus::kTooManyFrames;
  if (const BudgetStatus s = check_bus(bus); s != BudgetStatus::kOk) return s;
  double load = 0.0;
  for (std::size_t i = 0; i < table.count; ++i) {
    const PeriodicFrame& frame = table.frames[i];
    double seconds = 0.0;
    if (const BudgetStatus s = frame_time_s(frame, bus, seconds); s != BudgetStatus::kOk) {
      out.bad_frame = i;
      return s;
    }
    load += seconds / frame.period_s;
  }
  out.periodic_load = load;
  out.total_load = load;
  return BudgetStatus::kOk;
}

// The check the master runs on its configuration: the worst-case periodic load plus reserve (a
// fraction of the bus set aside for the aperiodic traffic: EMCY, SDO, NMT) must not be above
// kBusLoadLimit (80 %); exactly 80 % passes. Returns kOk, kOverBudget (out holds the figures),
// kInvalidReserve (reserve not finite or outside [0, 1); checked first), or what worst_case_load()
// returns for invalid input (out.bad_frame names the frame).
[[nodiscard]] constexpr BudgetStatus check_budget(const FrameTable& table, const BusConfig& bus,
                                                  double reserve, BudgetReport& out) {
  if (!detail::is_finite(reserve) || reserve < 0.0 || reserve >= 1.0) {
    out = BudgetReport{};
    return BudgetStatus::kInvalidReserve;
  }
  if (const BudgetStatus s = worst_case_load(table, bus, out); s != BudgetStatus::kOk) return s;
  out.reserve = reserve;
  out.total_load = out.periodic_load + reserve;
  out.limit = kBusLoadLimit;
  return out.total_load > kBusLoadLimit ? BudgetStatus::kOverBudget : BudgetStatus::kOk;
}

// ---------------------------------------------------------------------------------------------
// The reference rig: the PDO set the CANopen master configures
// ---------------------------------------------------------------------------------------------
//
// Nodes: master 127 (0x7F), joint drives 1 and 2 (CiA 402, cyclic synchronous torque), F/T sensor
// 3, camera 4. COB-IDs from the CiA 301 predefined connection set. Every PDO is synchronous: sent
// once per SYNC, and the master sends SYNC once per control cycle (control_rate_hz, 1 kHz on the
// rig). All integers little-endian.
//
// Classic CAN (1 Mbit/s), per control cycle:
//   SYNC            0x080  0 bytes
//   drive n RPDO1   0x200+n  4 bytes  controlword 0x6040 u16, target torque 0x6071 i16 (‰ rated)
//   drive n TPDO1   0x180+n  6 bytes  statusword 0x6041 u16, position actual 0x6064 i32
//   drive n TPDO2   0x280+n  4 bytes  velocity actual 0x606C i32
//   F/T TPDO1       0x183  8 bytes    force x, y i32 [mN] (sensor frame)
//   F/T TPDO2       0x283  2 bytes    status (bit 0: saturated) u8, sequence u8
//   camera TPDO1    0x184  8 bytes    u, v i32 [1/64 px] (u = v = INT32_MIN when the feature is
//                                     out of view)
//   camera TPDO2    0x284  8 bytes    frame counter u32, frame age u32 [µs]
//   (the camera's worst case: one image per control cycle)
// and heartbeats (0x700+node, 1 byte NMT state) of the master (0x77F) and of the 4 devices, with
// a producer time of 10 ms (kReferenceHeartbeatPeriodS). 10 ms rather than the common 100 ms: it
// lets a lost node be noticed within a few tens of milliseconds, and it is the larger load (5
// frames at 100 Hz: 3.25 % of a 1 Mbit/s bus, against 0.33 % at 10 Hz).
//
// CAN FD (nominal 1 Mbit/s, data 5 Mbit/s, BRS on every PDO), the same objects packed:
//   drive n RPDO1   0x200+n  4 bytes  controlword, target torque (as classic)
//   drive n TPDO1   0x180+n 12 bytes  statusword u16, position i32, velocity i32 (10 + 2 padding)
//   F/T TPDO1       0x183 12 bytes    force x, y i32, status u8, sample counter u16 (11 + 1 padding)
//   camera TPDO1    0x184 16 bytes    u, v i32, frame counter u32, frame age u32
// SYNC and the heartbeats stay classic frames: any CANopen (FD) device takes them, and a classic
// 0- or 1-byte frame at 1 Mbit/s (55 / 65 µs) takes longer than the FD one with BRS
// (40.6 / 42.6 µs), so the budget is the conservative one.
//
// Not in the table (aperiodic, not part of the steady-state budget): EMCY (0x080+node, on a fault),
// SDO (0x580/0x600+node: configuration at start-up, occasional reads), NMT commands (0x000), and
// boot-up messages. They are what the headroom (and check_budget()'s reserve) is for.

inline constexpr double kReferenceControlRateHz = 1000.0;
inline constexpr double kReferenceHeartbeatPeriodS = 0.010;
inline constexpr double kReferenceNominalBitrateBps = 1'000'000.0;
inline constexpr double kReferenceDataBitrateBps = 5'000'000.0;

// The rig's bus: 1 Mbit/s nominal, and (FD) 5 Mbit/s data. Never fails.
[[nodiscard]] constexpr BusConfig reference_rig_bus(bool fd) {
  return BusConfig{kReferenceNominalBitrateBps, fd ? kReferenceDataBitrateBps : 0.0};
}

// The rig's periodic frames (classic or FD variant, as documented above) at control_rate_hz. Never
// fails: a control rate that is not finite and > 0 gives period 0 to the per-cycle frames, which
// check_budget() then refuses with kInvalidPeriod.
[[nodiscard]] constexpr FrameTable reference_rig_frames(bool fd, double control_rate_hz) {
  const double cycle_s = detail::is_positive_finite(control_rate_hz) ? 1.0 / control_rate_hz : 0.0;
  const double hb_s = kReferenceHeartbeatPeriodS;
  FrameTable t;
  // The table holds at most 16 frames, well inside kMaxPeriodicFrames: add() cannot fail here.
  const auto add = [&t](const PeriodicFrame& frame) { static_cast<void>(t.add(frame)); };
  add({0x080, 0, false, false, cycle_s, "SYNC"});
  if (!fd) {
    add({0x201, 4, false, false, cycle_s, "drive 1 RPDO1 cw+torque"});
    add({0x202, 4, false, false, cycle_s, "drive 2 RPDO1 cw+torque"});
    add({0x181, 6, false, false, cycle_s, "drive 1 TPDO1 sw+position"});
    add({0x182, 6, false, false, cycle_s, "drive 2 TPDO1 sw+position"});
    add({0x281, 4, false, false, cycle_s, "drive 1 TPDO2 velocity"});
    add({0x282, 4, false, false, cycle_s, "drive 2 TPDO2 velocity"});
    add({0x183, 8, false, false, cycle_s, "F/T TPDO1 force x,y"});
    add({0x283, 2, false, false, cycle_s, "F/T TPDO2 status+seq"});
    add({0x184, 8, false, false, cycle_s, "camera TPDO1 u,v"});
    add({0x284, 8, false, false, cycle_s, "camera TPDO2 counter+age"});
  } else {
    add({0x201, 4, true, true, cycle_s, "drive 1 RPDO1 cw+torque"});
    add({0x202, 4, true, true, cycle_s, "drive 2 RPDO1 cw+torque"});
    add({0x181, 12, true, true, cycle_s, "drive 1 TPDO1 sw+pos+vel"});
    add({0x182, 12, true, true, cycle_s, "drive 2 TPDO1 sw+pos+vel"});
    add({0x183, 12, true, true, cycle_s, "F/T TPDO1 force+status+seq"});
    add({0x184, 16, true, true, cycle_s, "camera TPDO1 u,v,counter,age"});
  }
  add({0x77F, 1, false, false, hb_s, "master heartbeat"});
  add({0x701, 1, false, false, hb_s, "drive 1 heartbeat"});
  add({0x702, 1, false, false, hb_s, "drive 2 heartbeat"});
  add({0x703, 1, false, false, hb_s, "F/T heartbeat"});
  add({0x704, 1, false, false, hb_s, "camera heartbeat"});
  return t;
}

}  // namespace vforce::hal
