#include "igtl/command_message.h"

#include "igtl/byte_io.h"

#include <limits>

namespace ostnav::igtl {
namespace {

std::string CommandProblem(const Command& command) {
  if (command.name.size() > kCommandNameSize) {
    return "command name '" + command.name + "' is longer than 128 bytes";
  }
  for (const char c : command.name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) return "the command name has a control character";
  }
  if (command.text.size() > std::numeric_limits<std::uint32_t>::max()) {
    return "command text over 4 GiB";
  }
  if (const std::string problem = TextEncodingProblem(command.encoding, command.text);
      !problem.empty()) {
    return "command text: " + problem;
  }
  return {};
}

Message Make(std::string_view type, std::string_view device_name, const Command& command,
             std::uint64_t timestamp, std::uint16_t header_version) {
  if (const std::string problem = CommandProblem(command); !problem.empty()) {
    throw ProtocolError(Describe(type, device_name) + ": " + problem);
  }
  Message message = MakeMessage(type, device_name, timestamp, header_version);
  message.content.reserve(kCommandFixedSize + command.text.size());
  ByteWriter w(message.content);
  w.U32(command.id);
  w.FixedString(command.name, kCommandNameSize);
  w.U16(command.encoding);
  w.U32(static_cast<std::uint32_t>(command.text.size()));
  w.Bytes(command.text);
  return message;
}

Command Read(const Message& message, std::string_view type) {
  ExpectType(message, type);
  const std::string what = Describe(message.type, message.device_name);
  ByteReader r(message.content, what);
  Command command;
  command.id = r.U32("COMMAND_ID");
  command.name = r.FixedString(kCommandNameSize, "COMMAND_NAME");
  command.encoding = r.U16("ENCODING");
  const std::uint32_t length = r.U32("LENGTH");
  if (r.remaining() != length) {
    throw ProtocolError(what + ": LENGTH " + std::to_string(length) + " but " +
                        std::to_string(r.remaining()) + " bytes of text follow");
  }
  command.text = r.String(length, "command text");
  if (const std::string problem = CommandProblem(command); !problem.empty()) {
    throw ProtocolError(what + ": " + problem);
  }
  return command;
}

}  // namespace

Message MakeCommandMessage(std::string_view device_name, const Command& command,
                           std::uint64_t timestamp, std::uint16_t header_version) {
  return Make(kCommandType, device_name, command, timestamp, header_version);
}

Message MakeCommandReplyMessage(std::string_view device_name, const Command& reply,
                                std::uint64_t timestamp, std::uint16_t header_version) {
  return Make(kCommandReplyType, device_name, reply, timestamp, header_version);
}

Command ReadCommandMessage(const Message& message) {
  return Read(message, kCommandType);
}

Command ReadCommandReplyMessage(const Message& message) {
  return Read(message, kCommandReplyType);
}

}  // namespace ostnav::igtl
