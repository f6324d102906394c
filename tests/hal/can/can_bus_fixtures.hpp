// The bus fixtures of the CAN transport tests: two ends, a and b, on one bus (the in-process
// virtual bus, or two sockets on the SocketCAN interface named by VFORCE_VCAN), and a data frame.
#pragma once

#include <gtest/gtest.h>

#include <poll.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <utility>

#include "vforce/hal/can/can_frame.hpp"
#include "vforce/hal/can/can_transport.hpp"
#include "vforce/hal/can/socketcan_transport.hpp"
#include "vforce/hal/can/virtual_can_bus.hpp"

// The two bus fixtures. They live in the global namespace so that ctest's names read
// CanConformance.<case><VirtualBus> and CanConformance.<case><SocketCanBus> (in gtest's own
// output CanConformance/0 is the virtual bus, CanConformance/1 SocketCAN).
namespace can = vforce::hal;

class VirtualBus {
 public:
  using Bus = can::VirtualCanBus<3, 256>;

  std::string open(bool a_fd, bool b_fd) {
    if (bus_.set_time_ns(time_ns_) != can::CanStatus::kOk) return "set_time_ns failed";
    if (bus_.open(0, a_fd) != can::CanStatus::kOk || bus_.open(1, b_fd) != can::CanStatus::kOk)
      return "open failed";
    return "";
  }
  Bus::Endpoint& a() { return bus_.endpoint(0); }
  Bus::Endpoint& b() { return bus_.endpoint(1); }
  Bus::Endpoint& unopened() { return bus_.endpoint(2); }
  can::CanStatus receive(can::CanTransport& end, can::CanFrame& out) { return end.receive(out); }
  void settle() {}
  void advance_time() {
    time_ns_ += 1'000;
    EXPECT_EQ(bus_.set_time_ns(time_ns_), can::CanStatus::kOk);
  }
  std::uint64_t b_rx_overruns() const { return bus_.endpoint(1).rx_overruns(); }

 private:
  std::unique_ptr<Bus> owned_ = std::make_unique<Bus>(2026);  // ~70 kB: not on the stack
  Bus& bus_ = *owned_;
  std::int64_t time_ns_ = 1'000'000;
};

class SocketCanBus {
 public:
  std::string open(bool a_fd, bool b_fd) {
    const char* name = std::getenv("VFORCE_VCAN");
    if (name == nullptr || *name == '\0') {
      return "VFORCE_VCAN is not set: the SocketCAN cases need a (v)can interface, e.g. "
             "VFORCE_VCAN=vcan0 (ip link add vcan0 type vcan && ip link set vcan0 mtu 72 up)";
    }
    for (auto [end, fd] : {std::pair{&a_, a_fd}, std::pair{&b_, b_fd}}) {
      const can::CanStatus status = end->open(name, fd);
      if (status != can::CanStatus::kOk) {
        std::string why = std::string("cannot open SocketCAN interface '") + name + "'" +
                          (fd ? " with CAN FD" : "") + ": " + can::to_string(status) + " (" +
                          std::strerror(end->last_errno()) + ")";
        if (fd && end->last_errno() == EPROTONOSUPPORT)
          why += "; for CAN FD: ip link set " + std::string(name) + " mtu 72";
        return why;
      }
    }
    return "";
  }
  can::SocketCanTransport& a() { return a_; }
  can::SocketCanTransport& b() { return b_; }
  can::SocketCanTransport& unopened() { return unopened_; }
  can::CanStatus receive(can::SocketCanTransport& end, can::CanFrame& out) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    for (;;) {
      const can::CanStatus status = end.receive(out);
      if (status != can::CanStatus::kWouldBlock || std::chrono::steady_clock::now() >= deadline)
        return status;
      pollfd waiting{end.native_handle(), POLLIN, 0};
      (void)::poll(&waiting, 1, 10);
    }
  }
  void settle() { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }
  void advance_time() {}
  std::uint64_t b_rx_overruns() const { return b_.rx_overruns(); }

 private:
  can::SocketCanTransport a_;
  can::SocketCanTransport b_;
  can::SocketCanTransport unopened_;
};

namespace vforce::hal::testing {

// A data frame whose bytes follow from its seed.
inline CanFrame data_frame(std::uint32_t id, std::uint8_t length, bool extended = false,
                           std::uint8_t seed = 0) {
  CanFrame f;
  f.id = id;
  f.length = length;
  f.extended = extended;
  for (std::size_t i = 0; i < length; ++i) f.data[i] = static_cast<std::uint8_t>(seed + 17 * i + 3);
  return f;
}

}  // namespace vforce::hal::testing
