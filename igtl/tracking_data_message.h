#pragma once
// TDATA and its control messages: many tools' transforms in one message.
//   TDATA      one 70-byte element per tool: NAME char[20] | TYPE u8 | reserved u8 | 12 float32
//              (the TRANSFORM layout: rotation columns, then translation in mm). Tools that are
//              not visible are left out.
//   STT_TDATA  start streaming, 36 bytes: RESOLUTION u32 (minimum ms between messages) |
//              COORDINATE_NAME char[32]
//   STP_TDATA  stop streaming, empty
//   RTS_TDATA  reply to STT_/STP_TDATA, 1 byte: STATUS u8 (0 success, 1 error)

#include "igtl/message.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::igtl {

inline constexpr std::string_view kTrackingDataType = "TDATA";
inline constexpr std::string_view kStartTrackingDataType = "STT_TDATA";
inline constexpr std::string_view kStopTrackingDataType = "STP_TDATA";
inline constexpr std::string_view kRtsTrackingDataType = "RTS_TDATA";
inline constexpr std::size_t kTrackingDataElementSize = 70;
inline constexpr std::size_t kStartTrackingDataContentSize = 36;
inline constexpr std::size_t kTrackingElementNameSize = 20;
inline constexpr std::size_t kCoordinateNameSize = 32;

enum class TrackingElementType : std::uint8_t {
  kTracker = 1,
  k6D = 2,  // a regular tool: full pose
  k3D = 3,  // only the tip position is defined
  k5D = 4,  // tip and axis, no roll
};

struct TrackingDataElement {
  std::string name;  // at most 20 bytes
  TrackingElementType type = TrackingElementType::k6D;
  Eigen::Matrix4d tool_to_reference = Eigen::Matrix4d::Identity();
  bool operator==(const TrackingDataElement&) const = default;
};

struct StartTrackingData {
  std::uint32_t resolution_ms = 0;  // 0: as fast as possible
  std::string coordinate_name;      // at most 32 bytes
  bool operator==(const StartTrackingData&) const = default;
};

inline constexpr std::uint8_t kRtsSuccess = 0;
inline constexpr std::uint8_t kRtsError = 1;

// Throw ProtocolError if a name does not fit or a transform is not finite with last row 0 0 0 1.
Message MakeTrackingDataMessage(std::string_view device_name,
                                const std::vector<TrackingDataElement>& elements,
                                std::uint64_t timestamp = 0,
                                std::uint16_t header_version = kHeaderVersion1);
Message MakeStartTrackingDataMessage(std::string_view device_name, const StartTrackingData& start,
                                     std::uint64_t timestamp = 0,
                                     std::uint16_t header_version = kHeaderVersion1);
Message MakeStopTrackingDataMessage(std::string_view device_name, std::uint64_t timestamp = 0,
                                    std::uint16_t header_version = kHeaderVersion1);
Message MakeRtsTrackingDataMessage(std::string_view device_name, std::uint8_t status,
                                   std::uint64_t timestamp = 0,
                                   std::uint16_t header_version = kHeaderVersion1);

// Each throws ProtocolError unless the message has the right type and size (TDATA: a multiple of
// 70 bytes; element types 1 to 4; names without control characters; finite numbers).
std::vector<TrackingDataElement> ReadTrackingDataMessage(const Message& message);
StartTrackingData ReadStartTrackingDataMessage(const Message& message);
void ReadStopTrackingDataMessage(const Message& message);
std::uint8_t ReadRtsTrackingDataMessage(const Message& message);

}  // namespace ostnav::igtl
