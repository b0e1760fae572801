#include "igtl/position_message.h"

#include "igtl/byte_io.h"

#include <cmath>

namespace ostnav::igtl {

Position PositionFromRigid(const Rigid3& from_to_to) {
  const NdiPose ndi = ToNdi(from_to_to);  // q0 qx qy qz tx ty tz
  Position position;
  position.position_mm = {static_cast<float>(ndi[4]), static_cast<float>(ndi[5]),
                          static_cast<float>(ndi[6])};
  position.quaternion_xyzw = {static_cast<float>(ndi[1]), static_cast<float>(ndi[2]),
                              static_cast<float>(ndi[3]), static_cast<float>(ndi[0])};
  return position;
}

Rigid3 RigidFromPosition(const Position& position) {
  const auto& q = position.quaternion_xyzw;
  const auto& p = position.position_mm;
  try {
    return FromNdi({q[3], q[0], q[1], q[2], p[0], p[1], p[2]});
  } catch (const GeometryError& e) {
    throw ProtocolError(std::string("POSITION is not a rigid transform: ") + e.what());
  }
}

Message MakePositionMessage(std::string_view device_name, const Position& position,
                            std::uint64_t timestamp, std::uint16_t header_version) {
  for (const float v : position.position_mm) {
    if (!std::isfinite(v)) {
      throw ProtocolError(Describe(kPositionType, device_name) + ": position is not finite");
    }
  }
  for (const float v : position.quaternion_xyzw) {
    if (!std::isfinite(v)) {
      throw ProtocolError(Describe(kPositionType, device_name) + ": quaternion is not finite");
    }
  }
  Message message = MakeMessage(kPositionType, device_name, timestamp, header_version);
  message.content.reserve(kPositionContentSize);
  ByteWriter w(message.content);
  for (const float v : position.position_mm) w.F32(v);
  for (const float v : position.quaternion_xyzw) w.F32(v);
  return message;
}

Position ReadPositionMessage(const Message& message) {
  ExpectType(message, kPositionType);
  const std::string what = Describe(message.type, message.device_name);
  if (message.content.size() == 12 || message.content.size() == 24) {
    throw ProtocolError(what + ": " + std::to_string(message.content.size()) +
                        "-byte POSITION (without a full quaternion) is not supported");
  }
  ExpectContentSize(message, kPositionContentSize);
  ByteReader r(message.content, what);
  Position position;
  for (float& v : position.position_mm) v = r.F32("position");
  for (float& v : position.quaternion_xyzw) v = r.F32("quaternion");
  for (const float v : position.position_mm) {
    if (!std::isfinite(v)) throw ProtocolError(what + ": position is not finite");
  }
  for (const float v : position.quaternion_xyzw) {
    if (!std::isfinite(v)) throw ProtocolError(what + ": quaternion is not finite");
  }
  return position;
}

}  // namespace ostnav::igtl
