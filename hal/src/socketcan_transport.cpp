// SocketCAN backend of CanTransport (see the header for the behaviour and the errno mapping).
#include "vforce/hal/can/socketcan_transport.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace vforce::hal {
namespace {

constexpr can_err_mask_t kErrorMask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT |
                                      CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR |
                                      CAN_ERR_RESTARTED;

// Room for SCM_TIMESTAMPNS (a timespec) and SO_RXQ_OVFL (a 32-bit count), with spare.
constexpr std::size_t kControlBytes = 128;

// The smallest valid FD length >= length (a length the wire cannot carry reads as the DLC's).
std::uint8_t valid_fd_length(std::uint8_t length) {
  if (length <= 8) return length;
  if (length <= 12) return 12;
  if (length <= 16) return 16;
  if (length <= 20) return 20;
  if (length <= 24) return 24;
  if (length <= 32) return 32;
  if (length <= 48) return 48;
  return 64;
}

bool set_int_option(int socket, int level, int name, int value) {
  return ::setsockopt(socket, level, name, &value, sizeof(value)) == 0;
}

}  // namespace

SocketCanTransport::~SocketCanTransport() {
  if (socket_ >= 0) (void)::close(socket_);
}

CanStatus SocketCanTransport::open(const char* interface, bool fd) {
  if (socket_ >= 0) {
    last_errno_ = EISCONN;
    return CanStatus::kInvalidArgument;
  }
  const std::size_t name_length = interface == nullptr ? 0 : ::strnlen(interface, IFNAMSIZ);
  if (name_length == 0 || name_length >= IFNAMSIZ) {
    last_errno_ = EINVAL;
    return CanStatus::kInvalidArgument;
  }
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    last_errno_ = errno;
    return CanStatus::kIoError;
  }
  const auto fail = [&](int error, CanStatus status) {
    (void)::close(s);
    last_errno_ = error;
    return status;
  };

  ifreq request{};
  std::memcpy(request.ifr_name, interface, name_length);  // zero-terminated by request{}
  if (::ioctl(s, SIOCGIFINDEX, &request) < 0) return fail(errno, CanStatus::kIoError);
  const int interface_index = request.ifr_ifindex;
  if (fd) {
    if (::ioctl(s, SIOCGIFMTU, &request) < 0) return fail(errno, CanStatus::kIoError);
    if (request.ifr_mtu < static_cast<int>(CANFD_MTU))
      return fail(EPROTONOSUPPORT, CanStatus::kInvalidArgument);
    if (!set_int_option(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1))
      return fail(errno, CanStatus::kIoError);
  }
  const can_err_mask_t error_mask = kErrorMask;
  if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof(error_mask)) != 0) {
    return fail(errno, CanStatus::kIoError);
  }
  if (!set_int_option(s, SOL_SOCKET, SO_TIMESTAMPNS, 1)) return fail(errno, CanStatus::kIoError);
  if (!set_int_option(s, SOL_SOCKET, SO_RXQ_OVFL, 1)) return fail(errno, CanStatus::kIoError);

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = interface_index;
  if (::bind(s, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    return fail(errno, CanStatus::kIoError);
  }

  take(s, fd);
  return CanStatus::kOk;
}

CanStatus SocketCanTransport::adopt(int socket, bool fd) {
  if (socket_ >= 0) {
    last_errno_ = EISCONN;
    return CanStatus::kInvalidArgument;
  }
  if (socket < 0) {
    last_errno_ = EBADF;
    return CanStatus::kInvalidArgument;
  }
  sockaddr_can address{};
  socklen_t length = sizeof(address);
  if (::getsockname(socket, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    last_errno_ = errno;
    return CanStatus::kInvalidArgument;
  }
  if (address.can_family != AF_CAN || address.can_ifindex == 0) {
    last_errno_ = EAFNOSUPPORT;
    return CanStatus::kInvalidArgument;
  }
  const int flags = ::fcntl(socket, F_GETFL);
  if (flags < 0 || ::fcntl(socket, F_SETFL, flags | O_NONBLOCK) != 0 || ::fcntl(socket, F_SETFD, FD_CLOEXEC) != 0) {
    last_errno_ = errno;
    return CanStatus::kIoError;
  }
  take(socket, fd);
  return CanStatus::kOk;
}

void SocketCanTransport::take(int socket, bool fd) {
  socket_ = socket;
  fd_frames_ = fd;
  state_ = CanBusState::kErrorActive;
  error_frames_ = 0;
  rx_overruns_ = 0;
  kernel_drops_ = 0;
}

int SocketCanTransport::release() {
  const int socket = socket_;
  socket_ = -1;
  fd_frames_ = false;
  return socket;
}

CanStatus SocketCanTransport::close() {
  if (socket_ < 0) return CanStatus::kNotOpen;
  const int result = ::close(socket_);
  socket_ = -1;
  fd_frames_ = false;
  if (result != 0) {
    last_errno_ = errno;
    return CanStatus::kIoError;
  }
  return CanStatus::kOk;
}

CanStatus SocketCanTransport::send(const CanFrame& frame) {
  if (socket_ < 0) return CanStatus::kNotOpen;
  if (!is_valid(frame) || (frame.fd && !fd_frames_)) return CanStatus::kInvalidFrame;

  canid_t can_id = frame.id;
  if (frame.extended) can_id |= CAN_EFF_FLAG;
  if (frame.remote) can_id |= CAN_RTR_FLAG;

  canfd_frame wire{};  // a can_frame has the same layout in its first CAN_MTU bytes
  wire.can_id = can_id;
  wire.len = frame.length;
  if (frame.fd) {
    wire.flags = frame.bit_rate_switch ? CANFD_BRS : 0;
#ifdef CANFD_FDF
    wire.flags = static_cast<std::uint8_t>(wire.flags | CANFD_FDF);
#endif
  }
  if (!frame.remote) std::memcpy(wire.data, frame.data.data(), frame.length);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;

  ssize_t written = ::write(socket_, &wire, size);
  if (written < 0 && errno == EINTR) written = ::write(socket_, &wire, size);
  if (written == static_cast<ssize_t>(size)) return CanStatus::kOk;
  if (written >= 0) {
    last_errno_ = EIO;
    return CanStatus::kIoError;
  }
  last_errno_ = errno;
  switch (last_errno_) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
    case ENOBUFS:
      return state_ == CanBusState::kBusOff ? CanStatus::kBusOff : CanStatus::kWouldBlock;
    case ENETDOWN:
      return CanStatus::kBusOff;
    case EINVAL:
      return CanStatus::kInvalidFrame;
    default:
      return CanStatus::kIoError;
  }
}

CanStatus SocketCanTransport::receive(CanFrame& out) {
  if (socket_ < 0) return CanStatus::kNotOpen;
  // Each pass either returns or skips one message that is not a data frame (an error frame, or
  // anything of a size other than CAN_MTU / CANFD_MTU): at most kMaxErrorFramesPerReceive passes.
  for (std::size_t skipped = 0; skipped < kMaxErrorFramesPerReceive; ++skipped) {
    canfd_frame wire{};
    iovec vector{&wire, sizeof(wire)};
    alignas(cmsghdr) unsigned char control[kControlBytes];
    msghdr message{};
    message.msg_iov = &vector;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof(control);

    ssize_t received = ::recvmsg(socket_, &message, MSG_DONTWAIT);
    if (received < 0 && errno == EINTR) received = ::recvmsg(socket_, &message, MSG_DONTWAIT);
    if (received < 0) {
      last_errno_ = errno;
      if (last_errno_ == EAGAIN || last_errno_ == EWOULDBLOCK) return CanStatus::kWouldBlock;
      return CanStatus::kIoError;
    }

    std::int64_t timestamp_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        timespec stamp{};
        std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
        timestamp_ns = static_cast<std::int64_t>(stamp.tv_sec) * 1'000'000'000 +
                       static_cast<std::int64_t>(stamp.tv_nsec);
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        on_drop_count(drops);
      }
    }

    const auto size = static_cast<std::size_t>(received);
    if (size != CAN_MTU && size != CANFD_MTU) continue;  // not a CAN or CAN FD frame: skip it
    if ((wire.can_id & CAN_ERR_FLAG) != 0) {
      on_error_frame(wire.can_id, wire.data);
      continue;
    }

    out = CanFrame{};
    out.extended = (wire.can_id & CAN_EFF_FLAG) != 0;
    out.id = wire.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.fd = size == CANFD_MTU;
    if (out.fd) {
      out.length =
          valid_fd_length(wire.len > CANFD_MAX_DLEN ? std::uint8_t{CANFD_MAX_DLEN} : wire.len);
      out.bit_rate_switch = (wire.flags & CANFD_BRS) != 0;
    } else {
      out.length = wire.len > CAN_MAX_DLEN ? std::uint8_t{CAN_MAX_DLEN} : wire.len;
      out.remote = (wire.can_id & CAN_RTR_FLAG) != 0;
    }
    if (!out.remote) std::memcpy(out.data.data(), wire.data, out.length);
    out.timestamp_ns = timestamp_ns;
    return CanStatus::kOk;
  }
  return CanStatus::kWouldBlock;
}

CanStatus SocketCanTransport::set_filters(const CanFilter* filters, std::size_t count) {
  if (socket_ < 0) return CanStatus::kNotOpen;
  if (count > kCanMaxFilters || (filters == nullptr && count > 0))
    return CanStatus::kInvalidArgument;
  can_filter kernel_filters[kCanMaxFilters]{};
  std::size_t kernel_count = 1;  // count 0: one filter {0, 0}, which accepts every frame
  if (count > 0) {
    for (std::size_t i = 0; i < count; ++i) {
      const CanFilter& f = filters[i];
      const canid_t id_mask = f.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
      // The format always takes part (CAN_EFF_FLAG in the mask); remote and data frames both pass.
      kernel_filters[i].can_id = (f.id & id_mask) | (f.extended ? CAN_EFF_FLAG : 0u);
      kernel_filters[i].can_mask = (f.mask & id_mask) | CAN_EFF_FLAG;
    }
    kernel_count = count;
  }
  if (::setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FILTER, kernel_filters,
                   static_cast<socklen_t>(kernel_count * sizeof(can_filter))) != 0) {
    last_errno_ = errno;
    return CanStatus::kIoError;
  }
  return CanStatus::kOk;
}

void SocketCanTransport::on_error_frame(std::uint32_t can_id, const std::uint8_t* data) {
  ++error_frames_;
  if ((can_id & CAN_ERR_BUSOFF) != 0) {
    state_ = CanBusState::kBusOff;
    return;
  }
  if ((can_id & CAN_ERR_RESTARTED) != 0) state_ = CanBusState::kErrorActive;
  if ((can_id & CAN_ERR_CRTL) != 0) {
    const std::uint8_t controller = data[1];
    if ((controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      state_ = CanBusState::kErrorPassive;
    } else if ((controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      state_ = CanBusState::kErrorWarning;
    }
#ifdef CAN_ERR_CRTL_ACTIVE
    else if ((controller & CAN_ERR_CRTL_ACTIVE) != 0) {
      state_ = CanBusState::kErrorActive;
    }
#endif
  }
}

void SocketCanTransport::on_drop_count(std::uint32_t kernel_drops) {
  // The kernel's count is cumulative and 32-bit: add the difference, modulo 2^32.
  rx_overruns_ += static_cast<std::uint32_t>(kernel_drops - kernel_drops_);
  kernel_drops_ = kernel_drops;
}

}  // namespace vforce::hal
