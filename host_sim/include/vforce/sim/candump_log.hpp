// Writes CAN frames as `candump -L` does (can-utils' log format), so that a run on the in-process
// virtual bus can be read by the same tools as one recorded on vcan (tshark, canplayer):
//   (1700000000.000100) vcan0 181##5<hex data>   CAN FD: flags nibble, FDF (4) | BRS (1) | ESI (2)
//   (1700000000.000100) vcan0 080#01             classic
//   (1700000000.000100) vcan0 123#R              remote frame
// Extended identifiers have 8 hex digits.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "vforce/hal/can/can_frame.hpp"

namespace vforce::sim {

class CandumpLog {
 public:
  CandumpLog() = default;
  ~CandumpLog() { (void)close(); }
  CandumpLog(const CandumpLog&) = delete;
  CandumpLog& operator=(const CandumpLog&) = delete;

  // Returns false when the file cannot be opened.
  [[nodiscard]] bool open(const std::string& path, std::string interface = "vcan0") {
    interface_ = std::move(interface);
    file_ = std::fopen(path.c_str(), "w");
    return file_ != nullptr;
  }
  [[nodiscard]] bool is_open() const { return file_ != nullptr; }

  // One frame at t_ns (written as seconds.microseconds).
  void write(const hal::CanFrame& frame, std::int64_t t_ns) {
    if (file_ == nullptr) return;
    const std::int64_t us = t_ns / 1000;
    std::fprintf(file_, "(%010lld.%06lld) %s ", static_cast<long long>(us / 1'000'000),
                 static_cast<long long>(us % 1'000'000), interface_.c_str());
    std::fprintf(file_, frame.extended ? "%08X" : "%03X", static_cast<unsigned>(frame.id));
    if (frame.fd) {
      std::fprintf(file_, "##%X", 4u | (frame.bit_rate_switch ? 1u : 0u));
    } else {
      std::fputc('#', file_);
      if (frame.remote) std::fputc('R', file_);
    }
    if (!frame.remote) {
      for (std::size_t i = 0; i < frame.length; ++i) std::fprintf(file_, "%02X", unsigned{frame.data[i]});
    }
    std::fputc('\n', file_);
  }

  // Returns false when a write failed.
  [[nodiscard]] bool close() {
    if (file_ == nullptr) return true;
    const bool ok = std::ferror(file_) == 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    return ok && closed;
  }

 private:
  std::FILE* file_ = nullptr;
  std::string interface_;
};

}  // namespace vforce::sim
