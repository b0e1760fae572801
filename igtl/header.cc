#include "igtl/header.h"

#include "igtl/byte_io.h"

namespace ostnav::igtl {
namespace {

std::string TypeProblem(std::string_view type) {
  if (type.empty()) return "the message type is empty";
  if (type.size() > kTypeSize) {
    return "the message type '" + std::string(type) + "' is longer than 12 characters";
  }
  for (const char c : type) {
    if (c < 0x20 || c > 0x7E) return "the message type has a byte that is not printable ASCII";
  }
  return {};
}

std::string DeviceNameProblem(std::string_view name) {
  if (name.size() > kDeviceNameSize) {
    return "the device name '" + std::string(name) + "' is longer than 20 bytes";
  }
  for (const char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) return "the device name has a control character";
  }
  return {};
}

std::string VersionProblem(std::uint16_t version) {
  if (version == kHeaderVersion1 || version == kHeaderVersion2) return {};
  return "header version " + std::to_string(version) + " is not 1 or 2";
}

}  // namespace

std::string HeaderFieldProblem(std::string_view type, std::string_view device_name) {
  std::string problem = TypeProblem(type);
  return problem.empty() ? DeviceNameProblem(device_name) : problem;
}

void AppendHeader(const Header& header, std::vector<std::uint8_t>& out) {
  std::string problem = VersionProblem(header.version);
  if (problem.empty()) problem = HeaderFieldProblem(header.type, header.device_name);
  if (!problem.empty()) throw ProtocolError("cannot encode an OpenIGTLink header: " + problem);
  ByteWriter w(out);
  w.U16(header.version);
  w.FixedString(header.type, kTypeSize);
  w.FixedString(header.device_name, kDeviceNameSize);
  w.U64(header.timestamp);
  w.U64(header.body_size);
  w.U64(header.crc);
}

Header DecodeHeader(std::span<const std::uint8_t> bytes) {
  ByteReader r(bytes, "OpenIGTLink header");
  Header header;
  header.version = r.U16("VERSION");
  header.type = r.FixedString(kTypeSize, "TYPE");
  header.device_name = r.FixedString(kDeviceNameSize, "DEVICE_NAME");
  header.timestamp = r.U64("TIMESTAMP");
  header.body_size = r.U64("BODY_SIZE");
  header.crc = r.U64("CRC");
  std::string problem = VersionProblem(header.version);
  if (problem.empty()) problem = HeaderFieldProblem(header.type, header.device_name);
  if (!problem.empty()) throw ProtocolError("not an OpenIGTLink header: " + problem);
  return header;
}

}  // namespace ostnav::igtl
