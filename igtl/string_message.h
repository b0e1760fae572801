#pragma once
// STRING: a text of up to 65535 bytes.
//   ENCODING u16 (IANA MIBenum: 3 US-ASCII, 106 UTF-8) | LENGTH u16 | the bytes, no terminator

#include "igtl/message.h"
#include "igtl/text_encoding.h"

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::string_view kStringType = "STRING";
inline constexpr std::size_t kMaxStringLength = 65535;

struct Text {
  std::uint16_t encoding = kEncodingUsAscii;
  std::string bytes;
  bool operator==(const Text&) const = default;
};

// Throws ProtocolError if the text is longer than 65535 bytes or not valid in its encoding.
Message MakeStringMessage(std::string_view device_name, const Text& text,
                          std::uint64_t timestamp = 0,
                          std::uint16_t header_version = kHeaderVersion1);
// Throws ProtocolError unless the message is a STRING whose LENGTH matches its content and whose
// bytes are valid in the declared encoding.
Text ReadStringMessage(const Message& message);

}  // namespace ostnav::igtl
