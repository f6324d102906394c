// The reference rig's CANopen network as the master configures it: node ids, the PDO mappings it
// writes by SDO at start-up, heartbeat times and the SYNC counter. One place, read by the master
// (what to write), the host simulator's devices (what they are told) and the bus budget (what is
// on the bus). Every PDO is CAN FD with bit-rate switching (the classic 1 Mbit/s bus cannot carry
// the rig at 1 kHz: see bus_budget.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "vforce/hal/canopen/cob_id.hpp"

namespace vforce::hal::canopen::rig {

inline constexpr NodeId kMasterNode = 0x7F;
inline constexpr std::array<NodeId, 2> kDriveNodes = {1, 2};
inline constexpr NodeId kForceSensorNode = 3;
inline constexpr NodeId kCameraNode = 4;
inline constexpr std::size_t kDeviceCount = 4;
inline constexpr std::array<NodeId, kDeviceCount> kDeviceNodes = {1, 2, 3, 4};

// Heartbeats: every node produces one every 10 ms; a node is lost after 30 ms without one (three
// periods: one lost frame is not a fault, two in a row nearly are).
inline constexpr std::uint16_t kHeartbeatProducerMs = 10;  // 0x1017 of every node, and the master's
inline constexpr std::uint16_t kHeartbeatConsumerMs = 30;  // 0x1016 of the devices; the master's timeout

// The SYNC carries a counter 1 … kSyncCounterOverflow (0x1019), so that a device that missed one
// knows how many periods have passed.
inline constexpr std::uint8_t kSyncCounterOverflow = 240;

// A mapped object: index, sub-index, length in bits (the 32-bit mapping entry of 0x16xx/0x1Axx).
struct MappedObject {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;
  [[nodiscard]] constexpr std::uint32_t entry() const {
    return (std::uint32_t{index} << 16) | (std::uint32_t{sub} << 8) | bits;
  }
};

inline constexpr std::size_t kMaxMappedObjects = 4;

struct PdoLayout {
  std::uint8_t pdo = 1;                // 1 … 4
  bool transmit = true;                // TPDO (device → master) or RPDO (master → device)
  std::uint8_t transmission_type = 1;  // 1: on every SYNC; 254/255: on event (immediately)
  std::size_t count = 0;
  std::array<MappedObject, kMaxMappedObjects> objects{};
  [[nodiscard]] constexpr std::size_t payload_bytes() const {
    std::size_t bytes = 0;
    for (std::size_t i = 0; i < count; ++i) bytes += objects[i].bits / 8u;
    return bytes;
  }
  [[nodiscard]] constexpr std::uint16_t comm_index() const {
    return static_cast<std::uint16_t>((transmit ? 0x1800 : 0x1400) + pdo - 1);
  }
  [[nodiscard]] constexpr std::uint16_t map_index() const {
    return static_cast<std::uint16_t>((transmit ? 0x1A00 : 0x1600) + pdo - 1);
  }
  [[nodiscard]] constexpr std::uint32_t cob_id(NodeId node) const {
    return (transmit ? kTpdoBase[pdo - 1] : kRpdoBase[pdo - 1]) + node;
  }
};

// Drive RPDO1: controlword 0x6040 u16, target torque 0x6071 i16 [‰ of rated torque]. Acted on at
// receipt (type 255): the torque computed from the samples of SYNC k acts from t_k in lockstep,
// as in the in-process loop (host_sim/README.md, "Timing model").
inline constexpr PdoLayout kDriveRpdo1{1, false, 255, 2, {{{0x6040, 0, 16}, {0x6071, 0, 16}}}};
// Drive TPDO1 on SYNC: statusword 0x6041 u16, position actual 0x6064 i32 [counts], velocity actual
// 0x606C i32 [counts/s]: 10 bytes, a 12-byte FD frame.
inline constexpr PdoLayout kDriveTpdo1{1, true, 1, 3, {{{0x6041, 0, 16}, {0x6064, 0, 32}, {0x606C, 0, 32}}}};
// F/T TPDO1 on SYNC: force x, y i32 [mN, sensor frame], status u8 (bit 0 saturated), sample
// counter u16: 11 bytes, a 12-byte FD frame.
inline constexpr PdoLayout kForceTpdo1{1, true, 1, 4, {{{0x2000, 1, 32}, {0x2000, 2, 32}, {0x2001, 0, 8}, {0x2002, 0, 16}}}};
// Camera TPDO1 on every frame (type 254): u, v i32 [1/64 px; both INT32_MIN when the feature is
// out of view], frame counter u32, the frame's age u32 [µs: exposure to sending]: 16 bytes.
inline constexpr PdoLayout kCameraTpdo1{1, true, 254, 4, {{{0x2100, 1, 32}, {0x2100, 2, 32}, {0x2101, 0, 32}, {0x2102, 0, 32}}}};

inline constexpr std::int32_t kFeatureNotVisible = INT32_MIN;
inline constexpr double kFeatureUnitsPerPixel = 64.0;  // 0x2100 is in 1/64 px
inline constexpr double kForceUnitsPerNewton = 1000.0;  // 0x2000 is in mN

// The F/T sensor's tare object (write 1) and the SYNC counter overflow object of every device.
inline constexpr std::uint16_t kTareIndex = 0x2010;
inline constexpr std::uint16_t kSyncCounterOverflowIndex = 0x1019;

}  // namespace vforce::hal::canopen::rig
