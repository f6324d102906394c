// vforce-can-socket IF N COMMAND [ARG...]: opens a CAN FD raw socket on IF as vforce-fw would
// (hal::SocketCanTransport::open), puts it at descriptor N and runs COMMAND with it inherited —
// for a vforce-fw under QEMU user mode, which cannot set CAN socket options itself and takes the
// socket with --can-socket N instead. Exit status 127 when it cannot, else COMMAND's.
#include <fcntl.h>
#include <unistd.h>

#include <charconv>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "vforce/hal/can/socketcan_transport.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fputs("usage: vforce-can-socket IF N COMMAND [ARG...]\n", stderr);
    return 127;
  }
  const std::string_view number = argv[2];
  int target = -1;
  const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(), target);
  if (error != std::errc() || end != number.data() + number.size() || target < 3 || target > 1000) {
    std::fprintf(stderr, "vforce-can-socket: N must be a descriptor number in [3, 1000], not '%s'\n", argv[2]);
    return 127;
  }
  vforce::hal::SocketCanTransport bus;
  if (bus.open(argv[1], true) != vforce::hal::CanStatus::kOk) {
    std::fprintf(stderr, "vforce-can-socket: cannot open %s with CAN FD: %s\n", argv[1], std::strerror(bus.last_errno()));
    return 127;
  }
  const int socket = bus.release();
  if (socket != target && ::dup2(socket, target) != target) {
    std::fprintf(stderr, "vforce-can-socket: dup2: %s\n", std::strerror(errno));
    return 127;
  }
  if (socket != target) (void)::close(socket);
  (void)::fcntl(target, F_SETFD, 0);  // inherited by COMMAND
  ::execvp(argv[3], argv + 3);
  std::fprintf(stderr, "vforce-can-socket: cannot run %s: %s\n", argv[3], std::strerror(errno));
  return 127;
}
