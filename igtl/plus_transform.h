#pragma once
// The TRANSFORM message as PlusServer sends it, so that 3D Slicer and PLUS clients read our
// poses as they read PLUS's:
//   DEVICE_NAME       the transform name ("StylusTipToReference") cut to 20 bytes
//   content           the transform (transform_message.h), in mm
//   metadata (header version 2 only):
//     IGTL_DEVICE_NAME  the full transform name
//     TransformStatus   "OK", "MISSING", "OUT_OF_VOLUME", ... (core/pose_status.h)
//     TransformValid    "true" if the status is OK, else "false"
// all US-ASCII. With header version 1 there is no metadata: a client then sees only the matrix,
// so version 1 suits old clients that never get non-OK poses (PLUS's SendValidTransformsOnly).

#include "core/pose_status.h"
#include "core/rigid_transform.h"
#include "igtl/message.h"

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::string_view kMetadataDeviceName = "IGTL_DEVICE_NAME";
inline constexpr std::string_view kMetadataTransformStatus = "TransformStatus";
inline constexpr std::string_view kMetadataTransformValid = "TransformValid";

// `from_to_to` is what the name says (for a pose that is not OK, the last known one or
// identity: the status tells the client not to use it). `timestamp` is the measurement time in
// 32.32 Unix time: ToIgtlTimestamp(UnixSecondsFromProcessSeconds(t)) with core/clock.h. Throws
// ProtocolError if the name is empty or a field does not fit.
Message MakePlusTransformMessage(std::string_view transform_name, const Rigid3& from_to_to,
                                 PoseStatus status, std::uint64_t timestamp,
                                 std::uint16_t header_version);

struct ReceivedTransform {
  std::string name;  // IGTL_DEVICE_NAME if present, else DEVICE_NAME
  Eigen::Matrix4d from_to_to = Eigen::Matrix4d::Identity();  // as sent, possibly not rigid
  PoseStatus status = PoseStatus::kOk;                       // kOk when the sender gave no status
  std::uint64_t timestamp = 0;
};

// Reads a TRANSFORM from PLUS, 3D Slicer or MakePlusTransformMessage. Throws ProtocolError if
// it is not a valid TRANSFORM, TransformStatus is not a known status name, TransformValid is not
// "true" or "false", or the two contradict each other.
ReceivedTransform ReadPlusTransformMessage(const Message& message);

}  // namespace ostnav::igtl
