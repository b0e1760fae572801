#include "ndi/reply.h"

#include "ndi/crc16.h"
#include "ndi/text_fields.h"

namespace ostnav::ndi {

Result<std::size_t> CompleteReplyLength(std::span<const std::uint8_t> stream) {
  if (stream.empty()) return std::size_t{0};
  if (stream[0] == kBinaryStart0) {
    if (stream.size() >= 2 && stream[1] != kBinaryStart1) {
      return Malformed("reply stream: byte 0xC4 not followed by 0xA5 (not a binary reply)");
    }
    if (stream.size() < 6) return std::size_t{0};
    const std::uint16_t header_crc = Crc16(stream.first(4));
    const std::uint16_t sent = static_cast<std::uint16_t>(stream[4] | (stream[5] << 8));
    if (header_crc != sent) return BadCrc("binary reply header: CRC does not match");
    const std::size_t body_length = static_cast<std::size_t>(stream[2] | (stream[3] << 8));
    const std::size_t total = 6 + body_length + 2;
    return stream.size() >= total ? total : std::size_t{0};
  }
  for (std::size_t i = 0; i < stream.size(); ++i) {
    if (stream[i] == '\r') return i + 1;
  }
  return std::size_t{0};
}

Result<AsciiReply> DecodeAsciiReply(std::string_view frame) {
  if (frame.empty() || frame.back() != '\r') {
    return Truncated("ASCII reply: no CR at the end (" + std::to_string(frame.size()) + " bytes)");
  }
  if (frame.size() < 5) {
    return Truncated("ASCII reply: " + std::to_string(frame.size() - 1) +
                     " characters before the CR, fewer than the 4 CRC digits");
  }
  const std::size_t text_length = frame.size() - 5;
  const std::string_view text = frame.substr(0, text_length);
  if (text.find('\r') != std::string_view::npos) {
    return Malformed("ASCII reply: CR inside the reply at offset " +
                     std::to_string(text.find('\r')));
  }
  detail::TextCursor crc_field(frame.substr(text_length, 4), "ASCII reply CRC");
  const Result<std::uint64_t> sent = crc_field.Hex(4);
  if (!sent) return sent.error();
  const std::uint16_t computed = Crc16(text);
  if (computed != sent.value()) {
    return BadCrc("ASCII reply: CRC " + std::string(frame.substr(text_length, 4)) +
                  " does not match the text (computed " + Crc16Hex(computed) + ")");
  }

  AsciiReply reply;
  reply.text = text;
  if (text == "OKAY") {
    reply.word = ReplyWord::kOkay;
  } else if (text.starts_with("ERROR") && text.size() == 7) {
    detail::TextCursor code_field(text.substr(5), "ERROR reply code");
    const Result<std::uint64_t> code = code_field.Hex(2);
    if (!code) return code.error();
    const int device_code = static_cast<int>(code.value());
    return DecodeError{DecodeError::Kind::kDeviceError, DescribeDeviceError(device_code),
                       device_code};
  } else if (text == "WARNING") {
    reply.word = ReplyWord::kWarning;
  } else if (text.starts_with("WARNING") && text.size() == 9) {
    detail::TextCursor code_field(text.substr(7), "WARNING reply code");
    const Result<std::uint64_t> code = code_field.Hex(2);
    if (!code) return code.error();
    reply.word = ReplyWord::kWarning;
    reply.warning_code = static_cast<int>(code.value());
  }
  return reply;
}

Result<AsciiReply> DecodeOkayReply(std::string_view frame) {
  Result<AsciiReply> reply = DecodeAsciiReply(frame);
  if (!reply || reply->word != ReplyWord::kData) return reply;
  return Malformed("expected OKAY or WARNING, got \"" + std::string(reply->text.substr(0, 40)) +
                   "\"");
}

std::string FormatAsciiReply(std::string_view text) {
  std::string frame;
  frame.reserve(text.size() + 5);
  frame.append(text);
  frame.append(Crc16Hex(Crc16(text)));
  frame.push_back('\r');
  return frame;
}

std::string FormatErrorReply(DeviceError error) {
  return FormatAsciiReply(DeviceErrorWord(error));
}

}  // namespace ostnav::ndi
