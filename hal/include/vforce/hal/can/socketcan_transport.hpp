// The CAN transport on Linux SocketCAN: one non-blocking CAN_RAW socket bound to one interface.
//
// - Classic frames are written as struct can_frame (CAN_MTU), FD frames as struct canfd_frame
//   (CANFD_MTU) when opened with fd = true (CAN_RAW_FD_FRAMES). Without it the socket never sees FD
//   frames, and send() refuses them (kInvalidFrame).
// - Error frames (CAN_RAW_ERR_FILTER: TX timeout, controller problems, protocol violations, missing
//   ACK, bus-off, bus errors, restarts) are consumed inside receive(): each one counts in
//   error_frames() and updates bus_state(); they are never returned. So bus_state() is the state
//   as of the last receive() — call receive() regularly (the control loop drains it every tick).
// - timestamp_ns of a received frame is the kernel's receive timestamp (SO_TIMESTAMPNS), in
//   CLOCK_REALTIME nanoseconds since the Unix epoch: comparable between sockets of one host, but
//   it jumps when the wall clock is set. 0 if the kernel attached none.
// - rx_overruns() counts the frames the kernel dropped because this socket's receive buffer was
//   full (SO_RXQ_OVFL). The kernel attaches its drop count to the frames it queues AFTER the drops,
//   so the count catches up when the first such frame is received, not while the full queue drains.
// - The socket is the only resource: open() makes it (or adopt() takes it over), close() or the
//   destructor releases it (release() hands it on). No
//   allocation anywhere (buffers are on the stack), no exceptions. Not thread-safe.
//
// errno → CanStatus (last_errno() keeps the errno of the latest failed system call):
//   send():    EAGAIN/EWOULDBLOCK, ENOBUFS (socket or queue full) → kWouldBlock, or kBusOff when
//              the last reported state is bus-off; ENETDOWN (interface down: nothing can be sent
//              until it is up) → kBusOff — the kernel also reports it once, as a pending socket
//              error, on the first send() or receive() after the interface went down, even if it is
//              up again by then (the retry succeeds); EINVAL (the interface cannot carry the frame,
//              e.g. FD after its MTU was set back to 16) → kInvalidFrame; EINTR is retried once;
//              any other errno, or a short write → kIoError. Nothing was sent unless kOk.
//   receive(): EAGAIN/EWOULDBLOCK → kWouldBlock; EINTR is retried once; any other errno (ENETDOWN
//              once after the interface went down, ENODEV after it vanished, …) → kIoError.
//   open():    see open().
#pragma once

#include <cstddef>
#include <cstdint>

#include "vforce/hal/can/can_frame.hpp"
#include "vforce/hal/can/can_transport.hpp"

namespace vforce::hal {

class SocketCanTransport final : public CanTransport {
 public:
  // One receive() call reads at most this many messages from the socket. When all of them were
  // error frames (or messages of an unknown size) it returns kWouldBlock, leaving the rest (and any
  // data frame behind them) for the next call, so one call stays bounded under an error flood.
  static constexpr std::size_t kMaxErrorFramesPerReceive = 32;

  SocketCanTransport() = default;
  ~SocketCanTransport();
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;
  SocketCanTransport(SocketCanTransport&&) = delete;
  SocketCanTransport& operator=(SocketCanTransport&&) = delete;

  // Opens a CAN_RAW socket on `interface` (e.g. "can0", "vcan0"); fd: CAN FD frames too, which
  // needs an interface with the FD MTU (72; for vcan: `ip link set vcan0 mtu 72`). Accepts every
  // frame until set_filters(); resets bus_state() to error-active and the counters to 0. Returns
  // kOk; kInvalidArgument (already open, interface null, empty or longer than IFNAMSIZ − 1, or fd
  // requested on an interface whose MTU is not CAN FD's — last_errno() EINVAL, EISCONN or
  // EPROTONOSUPPORT); kIoError (socket, ioctl, setsockopt or bind failed, e.g. EAFNOSUPPORT when
  // the kernel has no CAN, ENODEV when the interface does not exist — see last_errno()).
  [[nodiscard]] CanStatus open(const char* interface, bool fd);

  // Takes over a CAN_RAW socket that another process opened as open() does (bound; with fd,
  // CAN_RAW_FD_FRAMES; CAN_RAW_ERR_FILTER, SO_TIMESTAMPNS and SO_RXQ_OVFL set) and handed down as
  // an inherited descriptor: for a process that cannot set CAN socket options itself (QEMU's user
  // mode refuses every one). Makes it non-blocking and close-on-exec; resets bus_state() and the
  // counters. Returns kOk; kInvalidArgument (already open, socket < 0, or not a bound AF_CAN
  // socket — last_errno() EISCONN, EBADF, ENOTSOCK or EAFNOSUPPORT); kIoError (fcntl failed).
  [[nodiscard]] CanStatus adopt(int socket, bool fd);

  // Gives the socket up without closing it (for handing it to another process): returns the
  // descriptor, which the caller then owns, or -1 when not open.
  [[nodiscard]] int release();

  // Releases the socket; queued received frames are lost. Returns kOk, kNotOpen, or kIoError
  // (close(2) failed; the descriptor is released anyway).
  [[nodiscard]] CanStatus close();

  // See CanTransport and the errno mapping above. Also kNotOpen.
  [[nodiscard]] CanStatus send(const CanFrame& frame) override;
  // See CanTransport and the errno mapping above. Also kNotOpen.
  [[nodiscard]] CanStatus receive(CanFrame& out) override;
  // CAN_RAW_FILTER; count 0 installs one accept-all filter (the kernel's count 0 would accept
  // nothing). Returns kOk, kNotOpen, kInvalidArgument, or kIoError (setsockopt failed).
  [[nodiscard]] CanStatus set_filters(const CanFilter* filters, std::size_t count) override;

  [[nodiscard]] CanBusState bus_state() const override { return state_; }
  [[nodiscard]] std::uint64_t error_frames() const override { return error_frames_; }

  [[nodiscard]] std::uint64_t rx_overruns() const { return rx_overruns_; }
  [[nodiscard]] int last_errno() const { return last_errno_; }
  // The socket descriptor (for poll/epoll), or -1 when closed.
  [[nodiscard]] int native_handle() const { return socket_; }
  [[nodiscard]] bool is_open() const { return socket_ >= 0; }
  [[nodiscard]] bool fd_enabled() const { return fd_frames_; }

 private:
  // The socket is ours from here: a fresh bus state and counters.
  void take(int socket, bool fd);
  void on_error_frame(std::uint32_t can_id, const std::uint8_t* data);
  void on_drop_count(std::uint32_t kernel_drops);

  int socket_ = -1;
  bool fd_frames_ = false;
  CanBusState state_ = CanBusState::kErrorActive;
  std::uint64_t error_frames_ = 0;
  std::uint64_t rx_overruns_ = 0;
  std::uint32_t kernel_drops_ = 0;  // the socket's cumulative drop count as last reported
  int last_errno_ = 0;
};

}  // namespace vforce::hal
