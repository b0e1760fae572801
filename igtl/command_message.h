#pragma once
// COMMAND (protocol v3, sent with header version 2) and its reply RTS_COMMAND, same layout:
//   COMMAND_ID u32 | COMMAND_NAME char[128] | ENCODING u16 | LENGTH u32 | the text (XML for
//   3D Slicer and PLUS), no terminator
// The reply carries the request's ID and name.

#include "igtl/message.h"
#include "igtl/text_encoding.h"

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::string_view kCommandType = "COMMAND";
inline constexpr std::string_view kCommandReplyType = "RTS_COMMAND";
inline constexpr std::size_t kCommandNameSize = 128;
inline constexpr std::size_t kCommandFixedSize = 138;  // ID + NAME + ENCODING + LENGTH

struct Command {
  std::uint32_t id = 0;
  std::string name;  // at most 128 bytes
  std::uint16_t encoding = kEncodingUsAscii;
  std::string text;
  bool operator==(const Command&) const = default;
};

// Throw ProtocolError if the name does not fit or has control characters, or the text is not
// valid in its encoding.
Message MakeCommandMessage(std::string_view device_name, const Command& command,
                           std::uint64_t timestamp = 0,
                           std::uint16_t header_version = kHeaderVersion2);
Message MakeCommandReplyMessage(std::string_view device_name, const Command& reply,
                                std::uint64_t timestamp = 0,
                                std::uint16_t header_version = kHeaderVersion2);

// Throw ProtocolError unless the message has the right type and LENGTH matches the content.
Command ReadCommandMessage(const Message& message);
Command ReadCommandReplyMessage(const Message& message);

}  // namespace ostnav::igtl
