#include "igtl/transform_message.h"

#include <cmath>

namespace ostnav::igtl {

void WriteTransform12(ByteWriter& w, const Eigen::Matrix4d& from_to_to, std::string_view what) {
  if (!from_to_to.allFinite()) {
    throw ProtocolError(std::string(what) + ": the transform has a number that is not finite");
  }
  if (from_to_to.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    throw ProtocolError(std::string(what) + ": the last row of the transform is not 0 0 0 1");
  }
  for (int column = 0; column < 4; ++column) {
    for (int row = 0; row < 3; ++row) w.F32(static_cast<float>(from_to_to(row, column)));
  }
}

Eigen::Matrix4d ReadTransform12(ByteReader& r, std::string_view what) {
  Eigen::Matrix4d from_to_to = Eigen::Matrix4d::Identity();
  for (int column = 0; column < 4; ++column) {
    for (int row = 0; row < 3; ++row) {
      const float value = r.F32("transform element");
      if (!std::isfinite(value)) {
        throw ProtocolError(std::string(what) + ": transform element (" + std::to_string(row) +
                            ", " + std::to_string(column) + ") is not finite");
      }
      from_to_to(row, column) = value;
    }
  }
  return from_to_to;
}

Message MakeTransformMessage(std::string_view device_name, const Eigen::Matrix4d& from_to_to,
                             std::uint64_t timestamp, std::uint16_t header_version) {
  Message message = MakeMessage(kTransformType, device_name, timestamp, header_version);
  message.content.reserve(kTransformContentSize);
  ByteWriter w(message.content);
  WriteTransform12(w, from_to_to, Describe(kTransformType, device_name));
  return message;
}

Eigen::Matrix4d ReadTransformMessage(const Message& message) {
  ExpectType(message, kTransformType);
  ExpectContentSize(message, kTransformContentSize);
  const std::string what = Describe(message.type, message.device_name);
  ByteReader r(message.content, what);
  return ReadTransform12(r, what);
}

Rigid3 ReadRigidTransformMessage(const Message& message, double tolerance) {
  const Eigen::Matrix4d matrix = ReadTransformMessage(message);
  try {
    return FromMatrix(matrix, tolerance);
  } catch (const GeometryError& e) {
    throw ProtocolError(Describe(message.type, message.device_name) +
                        " is not a rigid transform: " + e.what());
  }
}

}  // namespace ostnav::igtl
