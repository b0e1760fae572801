#include "igtl/message.h"

#include "igtl/byte_io.h"
#include "igtl/crc64.h"

#include <limits>

namespace ostnav::igtl {
namespace {

constexpr std::size_t kCrcOffset = 50;  // VERSION 2 + TYPE 12 + NAME 20 + TIMESTAMP 8 + SIZE 8

}  // namespace

std::string Describe(std::string_view type, std::string_view device_name) {
  return std::string(type) + " '" + std::string(device_name) + "'";
}

Message MakeMessage(std::string_view type, std::string_view device_name, std::uint64_t timestamp,
                    std::uint16_t header_version) {
  Message message;
  message.header_version = header_version;
  message.type = type;
  message.device_name = device_name;
  message.timestamp = timestamp;
  return message;
}

void ExpectType(const Message& message, std::string_view type) {
  if (message.type != type) {
    throw ProtocolError(Describe(message.type, message.device_name) + " is not a " +
                        std::string(type) + " message");
  }
}

void ExpectContentSize(const Message& message, std::size_t size) {
  if (message.content.size() != size) {
    throw ProtocolError(Describe(message.type, message.device_name) + ": content of " +
                        std::to_string(message.content.size()) + " bytes, expected " +
                        std::to_string(size));
  }
}

void AppendEncoded(const Message& message, std::vector<std::uint8_t>& out) {
  const bool v3 = message.header_version == kHeaderVersion2;
  if (!v3 && (!message.metadata.empty() || message.message_id != 0)) {
    throw ProtocolError("cannot encode " + Describe(message.type, message.device_name) +
                        ": metadata and message IDs need header version 2");
  }
  std::size_t metadata_header_size = 0;
  std::size_t metadata_size = 0;
  std::size_t body_size = message.content.size();
  if (v3) {
    metadata_header_size = MetadataHeaderSize(message.metadata);
    metadata_size = MetadataDataSize(message.metadata);
    if (metadata_header_size > std::numeric_limits<std::uint16_t>::max() ||
        metadata_size > std::numeric_limits<std::uint32_t>::max()) {
      throw ProtocolError("cannot encode " + Describe(message.type, message.device_name) +
                          ": metadata too large for the extended header");
    }
    body_size += kExtendedHeaderSize + metadata_header_size + metadata_size;
  }

  Header header;
  header.version = message.header_version;
  header.type = message.type;
  header.device_name = message.device_name;
  header.timestamp = message.timestamp;
  header.body_size = body_size;
  const std::size_t start = out.size();
  out.reserve(start + kHeaderSize + body_size);
  AppendHeader(header, out);  // CRC 0 for now: patched below once the body is written

  ByteWriter w(out);
  if (v3) {
    w.U16(static_cast<std::uint16_t>(kExtendedHeaderSize));
    w.U16(static_cast<std::uint16_t>(metadata_header_size));
    w.U32(static_cast<std::uint32_t>(metadata_size));
    w.U32(message.message_id);
  }
  w.Bytes(message.content);
  if (v3) AppendMetadata(message.metadata, out);

  const std::span<const std::uint8_t> body(out.data() + start + kHeaderSize, body_size);
  const std::uint64_t crc = Crc64(body);
  for (int i = 0; i < 8; ++i) {
    out[start + kCrcOffset + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(crc >> (56 - 8 * i));
  }
}

std::vector<std::uint8_t> Encode(const Message& message) {
  std::vector<std::uint8_t> out;
  AppendEncoded(message, out);
  return out;
}

Message Decode(std::span<const std::uint8_t> bytes) {
  const Header header = DecodeHeader(bytes);
  const std::size_t available = bytes.size() - kHeaderSize;
  if (header.body_size != available) {
    throw ProtocolError(Describe(header.type, header.device_name) + ": BODY_SIZE " +
                        std::to_string(header.body_size) + " but " + std::to_string(available) +
                        " bytes follow the header");
  }
  return DecodeBody(header, bytes.subspan(kHeaderSize));
}

Message DecodeBody(const Header& header, std::span<const std::uint8_t> body) {
  const std::string what = Describe(header.type, header.device_name);
  if (body.size() != header.body_size) {
    throw ProtocolError(what + ": BODY_SIZE " + std::to_string(header.body_size) + " but " +
                        std::to_string(body.size()) + " body bytes given");
  }
  if (const std::uint64_t crc = Crc64(body); crc != header.crc) {
    throw CrcMismatch(what + ": body CRC64 does not match the header's (a corrupted message)");
  }

  Message message;
  message.header_version = header.version;
  message.type = header.type;
  message.device_name = header.device_name;
  message.timestamp = header.timestamp;
  if (header.version == kHeaderVersion1) {
    message.content.assign(body.begin(), body.end());
    return message;
  }

  ByteReader r(body, what);
  const std::uint16_t extended_header_size = r.U16("EXT_HEADER_SIZE");
  const std::uint16_t metadata_header_size = r.U16("METADATA_HEADER_SIZE");
  const std::uint32_t metadata_size = r.U32("METADATA_SIZE");
  message.message_id = r.U32("MESSAGE_ID");
  // A larger extended header is a later protocol revision: its extra fields are skipped.
  const std::uint64_t framing =
      std::uint64_t{extended_header_size} + metadata_header_size + metadata_size;
  if (extended_header_size < kExtendedHeaderSize || framing > body.size()) {
    throw ProtocolError(what + ": extended header (EXT_HEADER_SIZE " +
                        std::to_string(extended_header_size) + ", METADATA_HEADER_SIZE " +
                        std::to_string(metadata_header_size) + ", METADATA_SIZE " +
                        std::to_string(metadata_size) + ") does not fit a body of " +
                        std::to_string(body.size()) + " bytes");
  }
  const std::size_t content_size = body.size() - static_cast<std::size_t>(framing);
  const auto content = body.subspan(extended_header_size, content_size);
  const auto metadata_header =
      body.subspan(extended_header_size + content_size, metadata_header_size);
  const auto metadata = body.subspan(extended_header_size + content_size + metadata_header_size);
  message.metadata = DecodeMetadata(metadata_header, metadata, what);
  message.content.assign(content.begin(), content.end());
  return message;
}

}  // namespace ostnav::igtl
