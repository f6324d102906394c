// SocketCanTransport's own cases, which the virtual bus has no counterpart for: open's errors, and
// error frames injected by a third raw socket on the interface named by VFORCE_VCAN (skipped, with
// the reason, when the variable is unset).
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "can_bus_fixtures.hpp"
#include "vforce/hal/can/can_frame.hpp"
#include "vforce/hal/can/socketcan_transport.hpp"

namespace vforce::hal {
namespace {

using testing::data_frame;  // can_bus_fixtures.hpp

TEST(SocketCanTransport, OpenRefusesBadArguments) {
  SocketCanTransport t;
  EXPECT_EQ(t.open(nullptr, false), CanStatus::kInvalidArgument);
  EXPECT_EQ(t.open("", false), CanStatus::kInvalidArgument);
  EXPECT_EQ(t.open("a_name_longer_than_ifnamsiz", false), CanStatus::kInvalidArgument);
  EXPECT_EQ(t.last_errno(), EINVAL);
  EXPECT_FALSE(t.is_open());
  EXPECT_EQ(t.native_handle(), -1);
  EXPECT_EQ(t.close(), CanStatus::kNotOpen);
}

// The interface the SocketCAN-only cases use, or nullptr (then they skip).
const char* vcan_interface() {
  const char* name = std::getenv("VFORCE_VCAN");
  return name == nullptr || *name == '\0' ? nullptr : name;
}

#define VFORCE_NEED_VCAN()                                                                  \
  do {                                                                                      \
    if (vcan_interface() == nullptr) GTEST_SKIP() << "VFORCE_VCAN is not set (e.g. vcan0)"; \
  } while (false)

TEST(SocketCanTransport, OpenReportsAMissingInterface) {
  VFORCE_NEED_VCAN();
  SocketCanTransport t;
  EXPECT_EQ(t.open("vforce_none0", false), CanStatus::kIoError);
  EXPECT_EQ(t.last_errno(), ENODEV);
  EXPECT_FALSE(t.is_open());
}

TEST(SocketCanTransport, AdoptRefusesWhatIsNotABoundCanSocket) {
  SocketCanTransport t;
  EXPECT_EQ(t.adopt(-1, true), CanStatus::kInvalidArgument);
  EXPECT_EQ(t.last_errno(), EBADF);
  int pipe_ends[2];
  ASSERT_EQ(::pipe(pipe_ends), 0);
  EXPECT_EQ(t.adopt(pipe_ends[0], true), CanStatus::kInvalidArgument);
  EXPECT_EQ(t.last_errno(), ENOTSOCK);
  EXPECT_FALSE(t.is_open());
  (void)::close(pipe_ends[0]);
  (void)::close(pipe_ends[1]);
  EXPECT_EQ(t.release(), -1);
}

// A socket released by one transport and adopted by another carries FD frames as before.
TEST(SocketCanTransport, AReleasedSocketIsAdoptedWithItsOptions) {
  VFORCE_NEED_VCAN();
  SocketCanTransport opener, adopter, peer;
  ASSERT_EQ(opener.open(vcan_interface(), true), CanStatus::kOk) << std::strerror(opener.last_errno());
  ASSERT_EQ(peer.open(vcan_interface(), true), CanStatus::kOk);
  const int socket = opener.release();
  EXPECT_FALSE(opener.is_open());
  ASSERT_EQ(adopter.adopt(socket, true), CanStatus::kOk) << std::strerror(adopter.last_errno());
  EXPECT_EQ(adopter.adopt(socket, true), CanStatus::kInvalidArgument);
  CanFrame frame;
  frame.id = 0x123;
  frame.fd = true;
  frame.length = 24;
  for (std::uint8_t i = 0; i < 24; ++i) frame.data[i] = i;
  ASSERT_EQ(peer.send(frame), CanStatus::kOk);
  CanFrame got;
  CanStatus status = CanStatus::kWouldBlock;
  for (int i = 0; i < 1000 && status == CanStatus::kWouldBlock; ++i) status = adopter.receive(got);
  ASSERT_EQ(status, CanStatus::kOk);
  EXPECT_TRUE(got.fd);
  EXPECT_EQ(got.length, 24);
  EXPECT_NE(got.timestamp_ns, 0);
  EXPECT_EQ(adopter.close(), CanStatus::kOk);
}

TEST(SocketCanTransport, OpenTwiceIsRefusedAndCloseReleases) {
  VFORCE_NEED_VCAN();
  SocketCanTransport t;
  ASSERT_EQ(t.open(vcan_interface(), false), CanStatus::kOk) << std::strerror(t.last_errno());
  EXPECT_TRUE(t.is_open());
  EXPECT_GE(t.native_handle(), 0);
  EXPECT_EQ(t.open(vcan_interface(), false), CanStatus::kInvalidArgument);
  EXPECT_EQ(t.last_errno(), EISCONN);
  EXPECT_EQ(t.close(), CanStatus::kOk);
  EXPECT_EQ(t.close(), CanStatus::kNotOpen);
  CanFrame f;
  EXPECT_EQ(t.receive(f), CanStatus::kNotOpen);
  ASSERT_EQ(t.open(vcan_interface(), true), CanStatus::kOk) << std::strerror(t.last_errno());
  EXPECT_TRUE(t.fd_enabled());
}

// Error frames written by a third raw socket stand in for a controller's reports (vcan passes them
// on like any frame; the transport subscribes to them with CAN_RAW_ERR_FILTER).
class ErrorFrameInjector {
 public:
  ErrorFrameInjector() {
    socket_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (socket_ < 0) return;
    ifreq request{};
    std::strncpy(request.ifr_name, vcan_interface(), IFNAMSIZ - 1);
    sockaddr_can address{};
    address.can_family = AF_CAN;
    if (::ioctl(socket_, SIOCGIFINDEX, &request) == 0) {
      address.can_ifindex = request.ifr_ifindex;
      if (::bind(socket_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0)
        return;
    }
    ::close(socket_);
    socket_ = -1;
  }
  ~ErrorFrameInjector() {
    if (socket_ >= 0) ::close(socket_);
  }
  ErrorFrameInjector(const ErrorFrameInjector&) = delete;
  ErrorFrameInjector& operator=(const ErrorFrameInjector&) = delete;
  [[nodiscard]] bool ok() const { return socket_ >= 0; }
  [[nodiscard]] bool inject(canid_t error_class, std::uint8_t controller = 0) const {
    can_frame f{};
    f.can_id = CAN_ERR_FLAG | error_class;
    f.len = CAN_ERR_DLC;
    f.data[1] = controller;
    return ::write(socket_, &f, sizeof(f)) == static_cast<ssize_t>(sizeof(f));
  }

 private:
  int socket_ = -1;
};

TEST(SocketCanTransport, ErrorFramesUpdateTheBusStateAndAreNotReturned) {
  VFORCE_NEED_VCAN();
  SocketCanTransport sender;
  SocketCanTransport t;
  ASSERT_EQ(sender.open(vcan_interface(), false), CanStatus::kOk);
  ASSERT_EQ(t.open(vcan_interface(), false), CanStatus::kOk);
  ErrorFrameInjector controller;
  ASSERT_TRUE(controller.ok()) << std::strerror(errno);

  const auto receive_data = [&t](CanFrame& out) {
    SocketCanBus waiter;
    return waiter.receive(t, out);
  };
  CanFrame got;
  ASSERT_TRUE(controller.inject(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING));
  ASSERT_EQ(sender.send(data_frame(0x11, 1)), CanStatus::kOk);
  ASSERT_EQ(receive_data(got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x11u);  // the error frame before it was consumed, not returned
  EXPECT_EQ(t.bus_state(), CanBusState::kErrorWarning);
  EXPECT_EQ(t.error_frames(), 1u);

  ASSERT_TRUE(controller.inject(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE));
  ASSERT_TRUE(controller.inject(CAN_ERR_BUSOFF));
  ASSERT_EQ(sender.send(data_frame(0x12, 1)), CanStatus::kOk);
  ASSERT_EQ(receive_data(got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x12u);
  EXPECT_EQ(t.bus_state(), CanBusState::kBusOff);
  EXPECT_EQ(t.error_frames(), 3u);

  ASSERT_TRUE(controller.inject(CAN_ERR_RESTARTED));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(t.receive(got), CanStatus::kWouldBlock);  // only an error frame was waiting
  EXPECT_EQ(t.bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(t.error_frames(), 4u);
  // Every socket with the error mask gets them, counted when it reads its queue.
  EXPECT_EQ(sender.error_frames(), 0u);
  EXPECT_EQ(sender.receive(got), CanStatus::kWouldBlock);
  EXPECT_EQ(sender.error_frames(), 4u);
  EXPECT_EQ(sender.bus_state(), CanBusState::kErrorActive);
}

TEST(SocketCanTransport, AnErrorFrameFloodIsConsumedInBoundedSteps) {
  VFORCE_NEED_VCAN();
  SocketCanTransport sender;
  SocketCanTransport t;
  ASSERT_EQ(sender.open(vcan_interface(), false), CanStatus::kOk);
  ASSERT_EQ(t.open(vcan_interface(), false), CanStatus::kOk);
  ErrorFrameInjector controller;
  ASSERT_TRUE(controller.ok()) << std::strerror(errno);
  constexpr std::size_t kFlood = SocketCanTransport::kMaxErrorFramesPerReceive + 8;
  for (std::size_t i = 0; i < kFlood; ++i)
    ASSERT_TRUE(controller.inject(CAN_ERR_PROT | CAN_ERR_BUSERROR));
  ASSERT_EQ(sender.send(data_frame(0x13, 1)), CanStatus::kOk);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  CanFrame got;
  EXPECT_EQ(t.receive(got), CanStatus::kWouldBlock);  // one call reads at most 32 messages
  EXPECT_EQ(t.error_frames(), SocketCanTransport::kMaxErrorFramesPerReceive);
  ASSERT_EQ(t.receive(got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x13u);
  EXPECT_EQ(t.error_frames(), kFlood);
  EXPECT_EQ(t.bus_state(), CanBusState::kErrorActive);  // bus errors alone do not change the state
}

}  // namespace
}  // namespace vforce::hal
