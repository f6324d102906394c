// The CAN transport the CANopen master runs on: send and receive frames, without blocking. Two
// implementations: SocketCAN (Linux) and an in-process virtual bus with fault injection. One
// conformance suite (tests/hal/can/) runs against both.
#pragma once

#include <cstddef>
#include <cstdint>

#include "vforce/hal/can/can_frame.hpp"

namespace vforce::hal {

enum class CanStatus : std::uint8_t {
  kOk = 0,
  kWouldBlock,      // nothing to receive, or no room to send: try again later
  kInvalidFrame,    // send(): the frame fails is_valid(), or is FD on a transport opened without FD
  kInvalidArgument, // set_filters(): too many filters
  kBusOff,          // the controller is bus-off: nothing is sent until it recovers
  kNotOpen,         // the transport has no open bus
  kIoError,         // the operating system refused (details: the backend's last_errno())
};

[[nodiscard]] constexpr const char* to_string(CanStatus status) {
  switch (status) {
    case CanStatus::kOk: return "ok";
    case CanStatus::kWouldBlock: return "would block";
    case CanStatus::kInvalidFrame: return "invalid frame";
    case CanStatus::kInvalidArgument: return "invalid argument";
    case CanStatus::kBusOff: return "bus off";
    case CanStatus::kNotOpen: return "not open";
    case CanStatus::kIoError: return "I/O error";
  }
  return "unknown";
}

// The controller's fault confinement state (ISO 11898-1).
enum class CanBusState : std::uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

// Accept a received frame when (frame.id & mask) == (id & mask) and the formats match.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

inline constexpr std::size_t kCanMaxFilters = 16;

class CanTransport {
 public:

  // Queues one frame for transmission. Returns kOk, kWouldBlock (the transmit queue is full;
  // nothing was queued), kInvalidFrame, kBusOff, kNotOpen or kIoError.
  [[nodiscard]] virtual CanStatus send(const CanFrame& frame) = 0;

  // Takes the oldest received frame that passed the filters. Returns kOk (out written, with its
  // receive timestamp), kWouldBlock (none waiting), kNotOpen or kIoError. Error frames are not
  // returned here: they update bus_state() and error_frames().
  [[nodiscard]] virtual CanStatus receive(CanFrame& out) = 0;

  // Replaces the receive filters; an empty set (count 0) accepts every frame. Returns kOk,
  // kInvalidArgument (count > kCanMaxFilters, or filters null with count > 0), kNotOpen or
  // kIoError.
  [[nodiscard]] virtual CanStatus set_filters(const CanFilter* filters, std::size_t count) = 0;

  // The fault confinement state as last reported by the controller.
  [[nodiscard]] virtual CanBusState bus_state() const = 0;
  // How many error frames (bus errors, controller problems, bus-off, restarts) have been seen.
  [[nodiscard]] virtual std::uint64_t error_frames() const = 0;

 protected:
  // Not deleted through the interface: a non-virtual destructor keeps operator delete (the heap)
  // out of bare-metal images.
  ~CanTransport() = default;
};

}  // namespace vforce::hal
