#pragma once
// STATUS: the state of a device or the answer to a request.
//   CODE u16 | SUBCODE int64 (device specific) | ERROR_NAME char[20] | STATUS_STRING, ended by 0
// GET_STATUS (empty body, see query_messages.h) asks for one.

#include "igtl/message.h"

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::string_view kStatusType = "STATUS";
inline constexpr std::string_view kGetStatusType = "GET_STATUS";
inline constexpr std::size_t kStatusFixedSize = 30;  // CODE + SUBCODE + ERROR_NAME
inline constexpr std::size_t kErrorNameSize = 20;

// The protocol's status codes. Other values can arrive and are kept as they are.
enum class StatusCode : std::uint16_t {
  kInvalid = 0,
  kOk = 1,
  kUnknownError = 2,
  kPanicMode = 3,
  kNotFound = 4,  // file, configuration, device, ...
  kAccessDenied = 5,
  kBusy = 6,
  kTimeOut = 7,  // time out or connection lost
  kOverflow = 8,
  kChecksumError = 9,
  kConfigError = 10,
  kResourceError = 11,  // not enough memory, storage, ...
  kUnknownInstruction = 12,
  kNotReady = 13,  // starting up
  kManualMode = 14,
  kDisabled = 15,
  kNotPresent = 16,
  kUnknownVersion = 17,
  kHardwareFailure = 18,
  kShuttingDown = 19,
};

// "OK", "NOT_FOUND", ...; "UNKNOWN_CODE" for values the protocol does not define.
std::string_view ToString(StatusCode code);

struct Status {
  StatusCode code = StatusCode::kOk;
  std::int64_t subcode = 0;
  std::string error_name;  // at most 20 bytes
  std::string text;        // no zero bytes (the field ends at the first)
  bool operator==(const Status&) const = default;
};

// Throws ProtocolError if the error name is longer than 20 bytes or the text has a zero byte.
Message MakeStatusMessage(std::string_view device_name, const Status& status,
                          std::uint64_t timestamp = 0,
                          std::uint16_t header_version = kHeaderVersion1);
// Throws ProtocolError unless the message is a STATUS of at least 30 bytes. The text is what
// precedes the terminating zero (all the rest if a sender left the zero out).
Status ReadStatusMessage(const Message& message);

}  // namespace ostnav::igtl
