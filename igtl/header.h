#pragma once
// The 58-byte OpenIGTLink header, big-endian:
//   VERSION u16 | TYPE char[12] | DEVICE_NAME char[20] | TIMESTAMP u64 | BODY_SIZE u64 | CRC u64
// VERSION is the header version: 1 for protocol v1/v2 messages, 2 for v3 messages (whose body
// starts with the extended header and ends with metadata). TIMESTAMP is 32.32 fixed-point Unix
// time (core/clock.h converts). CRC is the CRC64 of the body (igtl/crc64.h).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::igtl {

inline constexpr std::size_t kHeaderSize = 58;
inline constexpr std::size_t kTypeSize = 12;
inline constexpr std::size_t kDeviceNameSize = 20;

inline constexpr std::uint16_t kHeaderVersion1 = 1;  // protocol v1/v2: the body is the content
inline constexpr std::uint16_t kHeaderVersion2 = 2;  // protocol v3: extended header + metadata

struct Header {
  std::uint16_t version = kHeaderVersion1;
  std::string type;         // "TRANSFORM", "GET_STATUS", ...: 1 to 12 printable ASCII characters
  std::string device_name;  // 0 to 20 bytes, no control characters
  std::uint64_t timestamp = 0;  // 32.32 seconds since 1970 UTC; 0 means "not given"
  std::uint64_t body_size = 0;
  std::uint64_t crc = 0;
};

// Empty if the type and device name fit their fields; otherwise the reason.
std::string HeaderFieldProblem(std::string_view type, std::string_view device_name);

// Appends the 58 bytes. Throws ProtocolError if the version is not 1 or 2 or a name does not fit.
void AppendHeader(const Header& header, std::vector<std::uint8_t>& out);

// Reads the first 58 bytes of `bytes`. Throws ProtocolError if there are fewer, the version is
// not 1 or 2, the type is empty or not printable ASCII, or the device name has control
// characters: such bytes are not the start of an OpenIGTLink message.
Header DecodeHeader(std::span<const std::uint8_t> bytes);

}  // namespace ostnav::igtl
