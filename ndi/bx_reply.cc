#include "ndi/bx_reply.h"

#include "core/refused_input.h"
#include "ndi/checked_pose.h"
#include "ndi/crc16.h"
#include "ndi/reply.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>

namespace ostnav::ndi {
namespace {

// Reads little-endian fields from a body, never past its end.
class ByteCursor {
 public:
  explicit ByteCursor(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  std::size_t offset() const { return offset_; }
  std::size_t remaining() const { return bytes_.size() - offset_; }

  bool U8(std::uint8_t& out) {
    if (remaining() < 1) return false;
    out = bytes_[offset_++];
    return true;
  }
  bool U16(std::uint16_t& out) {
    if (remaining() < 2) return false;
    out = static_cast<std::uint16_t>(bytes_[offset_] | (bytes_[offset_ + 1] << 8));
    offset_ += 2;
    return true;
  }
  bool U32(std::uint32_t& out) {
    if (remaining() < 4) return false;
    out = static_cast<std::uint32_t>(bytes_[offset_]) |
          (static_cast<std::uint32_t>(bytes_[offset_ + 1]) << 8) |
          (static_cast<std::uint32_t>(bytes_[offset_ + 2]) << 16) |
          (static_cast<std::uint32_t>(bytes_[offset_ + 3]) << 24);
    offset_ += 4;
    return true;
  }
  bool F32(double& out) {
    std::uint32_t bits = 0;
    if (!U32(bits)) return false;
    out = static_cast<double>(std::bit_cast<float>(bits));
    return true;
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t offset_ = 0;
};

class ByteWriter {
 public:
  void U8(std::uint8_t v) { bytes.push_back(v); }
  void U16(std::uint16_t v) {
    bytes.push_back(static_cast<std::uint8_t>(v & 0xFF));
    bytes.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  void U32(std::uint32_t v) {
    for (int shift = 0; shift < 32; shift += 8) {
      bytes.push_back(static_cast<std::uint8_t>((v >> shift) & 0xFF));
    }
  }
  void F32(double v) { U32(std::bit_cast<std::uint32_t>(static_cast<float>(v))); }
  std::vector<std::uint8_t> bytes;
};

Result<std::uint16_t> CheckOption(std::uint16_t option) {
  if (option == 0) option = reply_option::kTransforms;
  constexpr std::uint16_t kDecoded = reply_option::kTransforms | reply_option::kReportOutOfVolume |
                                     reply_option::kStrayPassiveMarkers;
  if (option & ~kDecoded) {
    return Unsupported("BX reply option " + std::to_string(option) +
                       ": only 0001, 0800 and 1000 are decoded");
  }
  if (!(option & reply_option::kTransforms)) {
    return Unsupported("BX reply option without 0001 (transforms) is not decoded");
  }
  return option;
}

DecodeError BodyEnds(const ByteCursor& cursor, std::string_view expected) {
  // The header's length said the body ends here: the length disagrees with the contents.
  return Malformed("BX reply: body ends at byte " + std::to_string(cursor.offset()) +
                   " of its stated length, expected " + std::string(expected));
}

Result<HandleRecord> DecodeRecord(ByteCursor& cursor, std::size_t index) {
  HandleRecord record;
  std::uint8_t status = 0;
  if (!cursor.U8(record.handle) || !cursor.U8(status)) {
    return BodyEnds(cursor, "handle " + std::to_string(index + 1) + " and its status");
  }
  switch (status) {
    case static_cast<std::uint8_t>(HandleStatus::kDisabled):
      record.status = HandleStatus::kDisabled;
      return record;
    case static_cast<std::uint8_t>(HandleStatus::kMissing):
      record.status = HandleStatus::kMissing;
      break;
    case static_cast<std::uint8_t>(HandleStatus::kValid): {
      record.status = HandleStatus::kValid;
      for (double& value : record.ndi_pose) {
        if (!cursor.F32(value)) return BodyEnds(cursor, "the 8 floats of a valid handle");
      }
      if (!cursor.F32(record.rms_error_mm)) {
        return BodyEnds(cursor, "the 8 floats of a valid handle");
      }
      Result<Rigid3> pose = detail::CheckedPose(record.ndi_pose, "BX reply", record.handle);
      if (!pose) return pose.error();
      if (!std::isfinite(record.rms_error_mm)) {
        return Malformed("BX reply, handle " + std::to_string(record.handle) +
                         ": error is not finite");
      }
      record.tool_to_tracker = pose.value();
      break;
    }
    default:
      return Malformed("BX reply: handle " + std::to_string(record.handle) +
                       " has unknown status byte " + std::to_string(status) + " at body offset " +
                       std::to_string(cursor.offset() - 1));
  }
  if (!cursor.U32(record.port_status.bits) || !cursor.U32(record.frame_number)) {
    return BodyEnds(cursor, "port status and frame number");
  }
  return record;
}

Result<std::vector<StrayMarker>> DecodeStrays(ByteCursor& cursor) {
  std::uint8_t count = 0;
  if (!cursor.U8(count)) return BodyEnds(cursor, "the stray marker count");
  std::vector<StrayMarker> strays(count);
  std::uint8_t flags = 0;
  for (std::size_t k = 0; k < strays.size(); ++k) {
    if (k % 8 == 0 && !cursor.U8(flags)) return BodyEnds(cursor, "the strays' out-of-volume bytes");
    strays[k].out_of_volume = (flags >> (k % 8)) & 1;
  }
  for (StrayMarker& stray : strays) {
    Eigen::Vector3d position;
    for (int axis = 0; axis < 3; ++axis) {
      if (!cursor.F32(position[axis])) return BodyEnds(cursor, "a stray marker position");
    }
    if (!position.allFinite()) return Malformed("BX reply: a stray marker position is not finite");
    stray.position_mm = position;
  }
  return strays;
}

}  // namespace

Result<TrackingReply> DecodeBxReply(std::span<const std::uint8_t> bytes,
                                    std::uint16_t option_requested) {
  // An error reply to a binary command is ASCII: ERRORxx + CRC + CR.
  if (!bytes.empty() && bytes[0] == 'E') {
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const Result<AsciiReply> ascii = DecodeAsciiReply(text);
    if (!ascii) return ascii.error();
    return Malformed("BX reply: an ASCII reply that is not ERRORxx");
  }
  if (bytes.size() < 6) {
    return Truncated("BX reply: " + std::to_string(bytes.size()) + " bytes, the header needs 6");
  }
  if (bytes[0] != kBinaryStart0 || bytes[1] != kBinaryStart1) {
    return Malformed("BX reply: does not start with C4 A5");
  }
  const std::uint16_t header_crc = static_cast<std::uint16_t>(bytes[4] | (bytes[5] << 8));
  if (Crc16(bytes.first(4)) != header_crc) return BadCrc("BX reply: header CRC does not match");
  const std::size_t body_length = static_cast<std::size_t>(bytes[2] | (bytes[3] << 8));
  const std::size_t total = 6 + body_length + 2;
  if (bytes.size() < total) {
    return Truncated("BX reply: " + std::to_string(bytes.size()) + " bytes, the header says " +
                     std::to_string(total));
  }
  if (bytes.size() > total) {
    return Malformed("BX reply: " + std::to_string(bytes.size() - total) +
                     " bytes after the reply's final CRC");
  }
  const std::span<const std::uint8_t> body = bytes.subspan(6, body_length);
  const std::uint16_t body_crc =
      static_cast<std::uint16_t>(bytes[total - 2] | (bytes[total - 1] << 8));
  if (Crc16(body) != body_crc) return BadCrc("BX reply: body CRC does not match");
  const Result<std::uint16_t> option = CheckOption(option_requested);
  if (!option) return option.error();

  ByteCursor cursor(body);
  std::uint8_t count = 0;
  if (!cursor.U8(count)) return BodyEnds(cursor, "the handle count");
  TrackingReply reply;
  reply.handles.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    Result<HandleRecord> record = DecodeRecord(cursor, i);
    if (!record) return record.error();
    reply.handles.push_back(std::move(record).value());
  }
  if (option.value() & reply_option::kStrayPassiveMarkers) {
    Result<std::vector<StrayMarker>> strays = DecodeStrays(cursor);
    if (!strays) return strays.error();
    reply.strays = std::move(strays).value();
  }
  if (!cursor.U16(reply.system_status.bits)) return BodyEnds(cursor, "the system status");
  if (cursor.remaining() != 0) {
    return Malformed("BX reply: " + std::to_string(cursor.remaining()) +
                     " body bytes after the system status (the length lies)");
  }
  return reply;
}

std::vector<std::uint8_t> EncodeBxReply(const TrackingReply& reply,
                                        std::uint16_t option_requested) {
  const Result<std::uint16_t> option = CheckOption(option_requested);
  if (!option) throw RefusedInput(option.error().message);
  if (reply.handles.size() > 0xFF) throw RefusedInput("BX reply: more than 255 handles");

  ByteWriter body;
  body.bytes.reserve(3 + reply.handles.size() * 42 + reply.strays.size() * 12 + 40);
  body.U8(static_cast<std::uint8_t>(reply.handles.size()));
  for (const HandleRecord& record : reply.handles) {
    body.U8(record.handle);
    body.U8(static_cast<std::uint8_t>(record.status));
    if (record.status == HandleStatus::kDisabled) continue;
    if (record.status == HandleStatus::kValid) {
      for (const double value : record.ndi_pose) body.F32(value);
      body.F32(record.rms_error_mm);
    }
    body.U32(record.port_status.bits);
    body.U32(record.frame_number);
  }
  if (option.value() & reply_option::kStrayPassiveMarkers) {
    if (reply.strays.size() > 0xFF) throw RefusedInput("BX reply: more than 255 strays");
    body.U8(static_cast<std::uint8_t>(reply.strays.size()));
    std::uint8_t flags = 0;
    for (std::size_t k = 0; k < reply.strays.size(); ++k) {
      if (reply.strays[k].out_of_volume) flags = static_cast<std::uint8_t>(flags | (1u << (k % 8)));
      if (k % 8 == 7 || k + 1 == reply.strays.size()) {
        body.U8(flags);
        flags = 0;
      }
    }
    for (const StrayMarker& stray : reply.strays) {
      if (!stray.position_mm) throw RefusedInput("BX reply: a stray marker without a position");
      for (int axis = 0; axis < 3; ++axis) body.F32((*stray.position_mm)[axis]);
    }
  }
  body.U16(reply.system_status.bits);
  if (body.bytes.size() > 0xFFFF) throw RefusedInput("BX reply: body over 65535 bytes");

  ByteWriter frame;
  frame.bytes.reserve(body.bytes.size() + 8);
  frame.U8(kBinaryStart0);
  frame.U8(kBinaryStart1);
  frame.U16(static_cast<std::uint16_t>(body.bytes.size()));
  frame.U16(Crc16(frame.bytes));
  frame.bytes.insert(frame.bytes.end(), body.bytes.begin(), body.bytes.end());
  frame.U16(Crc16(body.bytes));
  return std::move(frame.bytes);
}

}  // namespace ostnav::ndi
