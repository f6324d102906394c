// The master's SDO client for one server: one expedited transfer at a time, with a timeout.
// Time is an input (now_ns); nothing here blocks or allocates.
#pragma once

#include <cstdint>

#include "vforce/hal/can/can_transport.hpp"
#include "vforce/hal/canopen/sdo.hpp"

namespace vforce::hal::canopen {

enum class SdoStatus : std::uint8_t {
  kIdle = 0,        // no transfer since construction or reset()
  kInProgress,      // waiting for the server
  kDone,            // finished: for an upload, value()/size() hold the result
  kAborted,         // the server aborted: abort_code() says why
  kTimedOut,        // no answer within the timeout (the client sent abort 0x05040000)
  kProtocolError,   // the server answered with something that does not fit the request
  kSendFailed,      // the request could not be sent (transport_status() says why)
  kBusy,            // start_*() while a transfer is in progress: the new one was refused
  kInvalidRequest,  // start_download() with a size outside 1 … 4
};

[[nodiscard]] constexpr const char* to_string(SdoStatus status) {
  switch (status) {
    case SdoStatus::kIdle: return "idle";
    case SdoStatus::kInProgress: return "in progress";
    case SdoStatus::kDone: return "done";
    case SdoStatus::kAborted: return "aborted by the server";
    case SdoStatus::kTimedOut: return "timed out";
    case SdoStatus::kProtocolError: return "protocol error";
    case SdoStatus::kSendFailed: return "send failed";
    case SdoStatus::kBusy: return "busy";
    case SdoStatus::kInvalidRequest: return "invalid request";
  }
  return "unknown";
}

class SdoClient {
 public:
  SdoClient(CanTransport& bus, NodeId server, std::int64_t timeout_ns)
      : bus_(bus), server_(server), timeout_ns_(timeout_ns) {}

  // Writes value (size bytes, little-endian) to the server's object. Returns kInProgress, kBusy
  // (a transfer is running; it continues), kInvalidRequest or kSendFailed.
  [[nodiscard]] SdoStatus start_download(ObjectAddress object, std::uint32_t value, std::uint8_t size,
                                         std::int64_t now_ns) {
    if (status_ == SdoStatus::kInProgress) return SdoStatus::kBusy;
    if (size < 1 || size > 4) return status_ = SdoStatus::kInvalidRequest;
    return begin(sdo_download_request(server_, object, value, size), object, false, now_ns);
  }

  // Reads the server's object. Returns kInProgress, kBusy or kSendFailed.
  [[nodiscard]] SdoStatus start_upload(ObjectAddress object, std::int64_t now_ns) {
    if (status_ == SdoStatus::kInProgress) return SdoStatus::kBusy;
    return begin(sdo_upload_request(server_, object), object, true, now_ns);
  }

  // Offers a received frame. Returns true when it was this server's SDO response (consumed).
  bool on_frame(const CanFrame& frame) {
    if (frame.id != kSdoServerToClientBase + server_ || frame.extended) return false;
    if (status_ != SdoStatus::kInProgress) return true;  // a late or stray answer: ignored
    const std::optional<SdoMessage> message = decode_sdo(frame, false);
    if (!message || !(message->object == object_)) {
      status_ = SdoStatus::kProtocolError;
      return true;
    }
    switch (message->kind) {
      case SdoMessage::Kind::kAbort:
        abort_code_ = message->abort_code;
        status_ = SdoStatus::kAborted;
        break;
      case SdoMessage::Kind::kDownloadResponse:
        status_ = upload_ ? SdoStatus::kProtocolError : SdoStatus::kDone;
        break;
      case SdoMessage::Kind::kUploadResponse:
        value_ = message->value;
        size_ = message->size;
        status_ = upload_ ? SdoStatus::kDone : SdoStatus::kProtocolError;
        break;
      default:
        status_ = SdoStatus::kProtocolError;
        break;
    }
    return true;
  }

  // Ends a transfer that has waited longer than the timeout (and tells the server so).
  void poll(std::int64_t now_ns) {
    if (status_ != SdoStatus::kInProgress || now_ns - started_ns_ < timeout_ns_) return;
    (void)bus_.send(sdo_abort_frame(kSdoClientToServerBase + server_, object_, SdoAbort::kTimeout));
    abort_code_ = static_cast<std::uint32_t>(SdoAbort::kTimeout);
    status_ = SdoStatus::kTimedOut;
  }

  void reset() { status_ = SdoStatus::kIdle; }
  // The timeout of the transfers started from now on.
  void set_timeout_ns(std::int64_t timeout_ns) { timeout_ns_ = timeout_ns; }

  [[nodiscard]] SdoStatus status() const { return status_; }
  [[nodiscard]] std::uint32_t value() const { return value_; }
  [[nodiscard]] std::uint8_t size() const { return size_; }
  [[nodiscard]] std::uint32_t abort_code() const { return abort_code_; }
  [[nodiscard]] CanStatus transport_status() const { return transport_status_; }
  [[nodiscard]] NodeId server() const { return server_; }
  [[nodiscard]] ObjectAddress object() const { return object_; }

 private:
  SdoStatus begin(const CanFrame& request, ObjectAddress object, bool upload, std::int64_t now_ns) {
    object_ = object;
    upload_ = upload;
    value_ = 0;
    size_ = 0;
    abort_code_ = 0;
    transport_status_ = bus_.send(request);
    if (transport_status_ != CanStatus::kOk) return status_ = SdoStatus::kSendFailed;
    started_ns_ = now_ns;
    return status_ = SdoStatus::kInProgress;
  }

  CanTransport& bus_;
  NodeId server_;
  std::int64_t timeout_ns_;
  SdoStatus status_ = SdoStatus::kIdle;
  ObjectAddress object_;
  bool upload_ = false;
  std::int64_t started_ns_ = 0;
  std::uint32_t value_ = 0;
  std::uint8_t size_ = 0;
  std::uint32_t abort_code_ = 0;
  CanStatus transport_status_ = CanStatus::kOk;
};

}  // namespace vforce::hal::canopen
