#pragma once
// TRANSFORM: one 4x4 homogeneous transform, named by the DEVICE_NAME ("StylusTipToReference"
// maps stylus-tip coordinates into the reference frame). The content is 12 float32, 48 bytes:
//   R11 R21 R31 | R12 R22 R32 | R13 R23 R33 | TX TY TZ
// the three columns of the upper 3x3, then the translation in mm; the last row 0 0 0 1 is
// implied. 3D Slicer also sends non-rigid (scaled, sheared) matrices this way, so the plain
// reader returns the matrix as sent and ReadRigidTransformMessage checks rigidity.

#include "core/rigid_transform.h"
#include "igtl/byte_io.h"
#include "igtl/message.h"

#include <Eigen/Core>

#include <cstdint>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::string_view kTransformType = "TRANSFORM";
inline constexpr std::string_view kGetTransformType = "GET_TRANS";
inline constexpr std::size_t kTransformContentSize = 48;

// The 12 numbers, as in TRANSFORM and each TDATA element. Rounds to float32. Throws ProtocolError
// (prefixed with `what`) if a number is not finite or the last row is not 0 0 0 1.
void WriteTransform12(ByteWriter& w, const Eigen::Matrix4d& from_to_to, std::string_view what);
// Throws ProtocolError if a number is not finite.
Eigen::Matrix4d ReadTransform12(ByteReader& r, std::string_view what);

Message MakeTransformMessage(std::string_view device_name, const Eigen::Matrix4d& from_to_to,
                             std::uint64_t timestamp = 0,
                             std::uint16_t header_version = kHeaderVersion1);

// The matrix as sent. Throws ProtocolError unless the message is a 48-byte TRANSFORM of finite
// numbers.
Eigen::Matrix4d ReadTransformMessage(const Message& message);
// Also throws ProtocolError if the upper 3x3 is not a rotation within `tolerance` (float32
// rounding is about 1e-7).
Rigid3 ReadRigidTransformMessage(const Message& message,
                                 double tolerance = kOrthonormalityTolerance);

}  // namespace ostnav::igtl
