#pragma once
// A whole OpenIGTLink message as a value: the header fields, the v3 extras (message ID and
// metadata) and the content bytes. The typed files (transform_message.h, status_message.h, ...)
// turn content into values and back; this file turns messages into wire bytes and back.
//
// Wire layout:
//   header version 1 (protocol v1/v2):  HEADER(58) | CONTENT
//   header version 2 (protocol v3):     HEADER(58) | EXTENDED HEADER(12) | CONTENT |
//                                       METADATA HEADER | METADATA
// BODY_SIZE and the CRC cover everything after the header, so a reader that knows only
// version 1 can skip a version-2 message whole. The extended header is
//   EXT_HEADER_SIZE u16 (12) | METADATA_HEADER_SIZE u16 | METADATA_SIZE u32 | MESSAGE_ID u32.

#include "igtl/header.h"
#include "igtl/metadata.h"
#include "igtl/protocol_error.h"

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::igtl {

inline constexpr std::size_t kExtendedHeaderSize = 12;

struct Message {
  std::uint16_t header_version = kHeaderVersion1;
  std::string type;              // "TRANSFORM", ...; at most 12 characters
  std::string device_name;       // at most 20 bytes (PLUS puts longer names in the metadata)
  std::uint64_t timestamp = 0;   // 32.32 Unix time (core/clock.h: ToIgtlTimestamp)
  std::uint32_t message_id = 0;  // header version 2 only
  Metadata metadata;             // header version 2 only
  std::vector<std::uint8_t> content;
  bool operator==(const Message&) const = default;
};

// A message without content yet: the typed Make functions fill it in; GET_ requests and
// STP_TDATA stay empty.
Message MakeMessage(std::string_view type, std::string_view device_name,
                    std::uint64_t timestamp = 0, std::uint16_t header_version = kHeaderVersion1);

// Appends the message's wire bytes to `out` (reusing its capacity). Throws ProtocolError if a
// field does not fit, or a header-version-1 message has metadata or a message ID (version 1
// cannot carry them, and dropping them silently would lose the status PLUS sends there).
void AppendEncoded(const Message& message, std::vector<std::uint8_t>& out);
std::vector<std::uint8_t> Encode(const Message& message);

// Decodes one complete message that fills `bytes` exactly. Throws ProtocolError (CrcMismatch
// for a bad checksum) saying what is wrong.
Message Decode(std::span<const std::uint8_t> bytes);

// Decodes the body that follows a decoded header (body.size() must equal header.body_size):
// checks the CRC first, then the v3 framing. Throws CrcMismatch or ProtocolError.
Message DecodeBody(const Header& header, std::span<const std::uint8_t> body);

// "TRANSFORM 'StylusToTracker'": how error messages name a message.
std::string Describe(std::string_view type, std::string_view device_name);

// For the typed readers: throws ProtocolError unless the message has this type, and (the second)
// unless its content has exactly `size` bytes.
void ExpectType(const Message& message, std::string_view type);
void ExpectContentSize(const Message& message, std::size_t size);

}  // namespace ostnav::igtl
