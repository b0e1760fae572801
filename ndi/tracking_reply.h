#pragma once
// What a TX or BX tracking reply carries, decoded: one record per port handle (its pose as the
// tool's frame in the tracker's frame, tool_to_tracker), the stray passive markers if they were
// asked for, and the system status. TX (ASCII) and BX (binary) decode into, and encode from,
// these same types; see tx_reply.h and bx_reply.h.

#include "core/pose_status.h"
#include "core/rigid_transform.h"
#include "ndi/status_bits.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

namespace ostnav::ndi {

// Reply options of TX and BX (they can be OR'd). This codec decodes 0001, 0800 and 1000;
// 0002, 0004 and 0008 are refused as kUnsupported.
namespace reply_option {
inline constexpr std::uint16_t kTransforms = 0x0001;           // per-handle pose records
inline constexpr std::uint16_t kToolAndMarkerInfo = 0x0002;    // (not decoded)
inline constexpr std::uint16_t kStrayActiveMarker = 0x0004;    // (not decoded)
inline constexpr std::uint16_t kMarkersOnTools = 0x0008;       // (not decoded)
inline constexpr std::uint16_t kReportOutOfVolume = 0x0800;    // do not withhold poses
inline constexpr std::uint16_t kStrayPassiveMarkers = 0x1000;  // up to 50 stray markers
// What every client polls with: transforms, including those out of volume.
inline constexpr std::uint16_t kDefault = kTransforms | kReportOutOfVolume;
}  // namespace reply_option

// The handle status byte of BX (01, 02, 04); in TX, the record's form (a pose, MISSING, DISABLED).
enum class HandleStatus : std::uint8_t { kValid = 0x01, kMissing = 0x02, kDisabled = 0x04 };

struct HandleRecord {
  std::uint8_t handle = 0;
  HandleStatus status = HandleStatus::kDisabled;
  // Valid records only: the pose as the device sent it (q0 qx qy qz, then mm), the same pose as a
  // transform, and the RMS residual of the marker fit in mm.
  NdiPose ndi_pose{1, 0, 0, 0, 0, 0, 0};
  Rigid3 tool_to_tracker = Rigid3::Identity();
  double rms_error_mm = 0;
  // Valid and missing records; zero for disabled ones.
  TrackingPortStatus port_status;
  std::uint32_t frame_number = 0;
};

// A valid record from a transform (the simulator's side). The quaternion is written with q0 >= 0.
HandleRecord ValidRecord(std::uint8_t handle, const Rigid3& tool_to_tracker, double rms_error_mm,
                         std::uint32_t port_status, std::uint32_t frame_number);
HandleRecord MissingRecord(std::uint8_t handle, std::uint32_t port_status,
                           std::uint32_t frame_number);
HandleRecord DisabledRecord(std::uint8_t handle);

// The status our pipeline gives the record's pose: kOk only for a valid record whose port is
// occupied, initialized and enabled and inside the volume; kOutOfVolume or kPartiallyOutOfVolume
// from the port status bits (a MISSING record with the out-of-volume bit is kOutOfVolume, which
// says why it is missing); kMissing for other missing records; kInvalid for disabled handles and
// for valid records of a port that is not ready.
PoseStatus ToPoseStatus(const HandleRecord& record);

// A stray passive marker (reply option 1000), in the tracker's frame. Out-of-volume markers carry
// a position only when option 0800 was also given (TX); BX always carries positions.
struct StrayMarker {
  bool out_of_volume = false;
  std::optional<Eigen::Vector3d> position_mm;
};

struct TrackingReply {
  std::vector<HandleRecord> handles;
  std::vector<StrayMarker> strays;  // only with option 1000
  SystemStatus system_status;

  // The record for a handle, or nullptr if the reply does not list it.
  const HandleRecord* Find(std::uint8_t handle) const;
};

}  // namespace ostnav::ndi
