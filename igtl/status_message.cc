#include "igtl/status_message.h"

#include "igtl/byte_io.h"

#include <array>

namespace ostnav::igtl {

std::string_view ToString(StatusCode code) {
  static constexpr std::array<std::string_view, 20> kNames = {"INVALID",
                                                              "OK",
                                                              "UNKNOWN_ERROR",
                                                              "PANIC_MODE",
                                                              "NOT_FOUND",
                                                              "ACCESS_DENIED",
                                                              "BUSY",
                                                              "TIME_OUT",
                                                              "OVERFLOW",
                                                              "CHECKSUM_ERROR",
                                                              "CONFIG_ERROR",
                                                              "RESOURCE_ERROR",
                                                              "UNKNOWN_INSTRUCTION",
                                                              "NOT_READY",
                                                              "MANUAL_MODE",
                                                              "DISABLED",
                                                              "NOT_PRESENT",
                                                              "UNKNOWN_VERSION",
                                                              "HARDWARE_FAILURE",
                                                              "SHUTTING_DOWN"};
  const auto index = static_cast<std::size_t>(code);
  return index < kNames.size() ? kNames[index] : "UNKNOWN_CODE";
}

Message MakeStatusMessage(std::string_view device_name, const Status& status,
                          std::uint64_t timestamp, std::uint16_t header_version) {
  const std::string what = Describe(kStatusType, device_name);
  if (status.error_name.size() > kErrorNameSize) {
    throw ProtocolError(what + ": error name '" + status.error_name + "' is longer than 20 bytes");
  }
  if (status.text.find('\0') != std::string::npos) {
    throw ProtocolError(what + ": the status text has a zero byte");
  }
  Message message = MakeMessage(kStatusType, device_name, timestamp, header_version);
  message.content.reserve(kStatusFixedSize + status.text.size() + 1);
  ByteWriter w(message.content);
  w.U16(static_cast<std::uint16_t>(status.code));
  w.I64(status.subcode);
  w.FixedString(status.error_name, kErrorNameSize);
  w.Bytes(status.text);
  w.U8(0);
  return message;
}

Status ReadStatusMessage(const Message& message) {
  ExpectType(message, kStatusType);
  const std::string what = Describe(message.type, message.device_name);
  ByteReader r(message.content, what);
  Status status;
  status.code = static_cast<StatusCode>(r.U16("CODE"));
  status.subcode = r.I64("SUBCODE");
  status.error_name = r.FixedString(kErrorNameSize, "ERROR_NAME");
  status.text = r.FixedString(r.remaining(), "STATUS_STRING");
  return status;
}

}  // namespace ostnav::igtl
