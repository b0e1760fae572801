#include "igtl/string_message.h"

#include "igtl/byte_io.h"

namespace ostnav::igtl {

Message MakeStringMessage(std::string_view device_name, const Text& text, std::uint64_t timestamp,
                          std::uint16_t header_version) {
  const std::string what = Describe(kStringType, device_name);
  if (text.bytes.size() > kMaxStringLength) {
    throw ProtocolError(what + ": text of " + std::to_string(text.bytes.size()) +
                        " bytes is over 65535");
  }
  if (const std::string problem = TextEncodingProblem(text.encoding, text.bytes);
      !problem.empty()) {
    throw ProtocolError(what + ": " + problem);
  }
  Message message = MakeMessage(kStringType, device_name, timestamp, header_version);
  message.content.reserve(4 + text.bytes.size());
  ByteWriter w(message.content);
  w.U16(text.encoding);
  w.U16(static_cast<std::uint16_t>(text.bytes.size()));
  w.Bytes(text.bytes);
  return message;
}

Text ReadStringMessage(const Message& message) {
  ExpectType(message, kStringType);
  const std::string what = Describe(message.type, message.device_name);
  ByteReader r(message.content, what);
  Text text;
  text.encoding = r.U16("ENCODING");
  const std::uint16_t length = r.U16("LENGTH");
  if (r.remaining() != length) {
    throw ProtocolError(what + ": LENGTH " + std::to_string(length) + " but " +
                        std::to_string(r.remaining()) + " bytes of text follow");
  }
  text.bytes = r.String(length, "text");
  if (const std::string problem = TextEncodingProblem(text.encoding, text.bytes);
      !problem.empty()) {
    throw ProtocolError(what + ": " + problem);
  }
  return text;
}

}  // namespace ostnav::igtl
