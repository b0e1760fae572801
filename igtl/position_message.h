#pragma once
// POSITION (alias QTRANS in v3): a position and an orientation quaternion, the compact form
// for high-rate tracking. The content is 7 float32, 28 bytes:
//   X Y Z (mm) | OX OY OZ W (unit quaternion, vector part first, scalar last)
// The protocol also allows 12-byte (position only) and 24-byte (three-element quaternion)
// bodies; neither PLUS nor this system sends them, and the reader refuses them by name.

#include "core/rigid_transform.h"
#include "igtl/message.h"

#include <array>
#include <cstdint>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::string_view kPositionType = "POSITION";
inline constexpr std::size_t kPositionContentSize = 28;

struct Position {
  std::array<float, 3> position_mm{0, 0, 0};
  std::array<float, 4> quaternion_xyzw{0, 0, 0, 1};
  bool operator==(const Position&) const = default;
};

// Rounds to float32.
Position PositionFromRigid(const Rigid3& from_to_to);
// Throws ProtocolError if the quaternion is not unit within kQuaternionNormTolerance.
Rigid3 RigidFromPosition(const Position& position);

// Throws ProtocolError if a number is not finite.
Message MakePositionMessage(std::string_view device_name, const Position& position,
                            std::uint64_t timestamp = 0,
                            std::uint16_t header_version = kHeaderVersion1);
// Throws ProtocolError unless the message is a 28-byte POSITION of finite numbers.
Position ReadPositionMessage(const Message& message);

}  // namespace ostnav::igtl
