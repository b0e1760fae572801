#include "ndi/tracking_reply.h"

namespace ostnav::ndi {

HandleRecord ValidRecord(std::uint8_t handle, const Rigid3& tool_to_tracker, double rms_error_mm,
                         std::uint32_t port_status, std::uint32_t frame_number) {
  HandleRecord record;
  record.handle = handle;
  record.status = HandleStatus::kValid;
  record.ndi_pose = ToNdi(tool_to_tracker);
  record.tool_to_tracker = tool_to_tracker;
  record.rms_error_mm = rms_error_mm;
  record.port_status.bits = port_status;
  record.frame_number = frame_number;
  return record;
}

HandleRecord MissingRecord(std::uint8_t handle, std::uint32_t port_status,
                           std::uint32_t frame_number) {
  HandleRecord record;
  record.handle = handle;
  record.status = HandleStatus::kMissing;
  record.port_status.bits = port_status;
  record.frame_number = frame_number;
  return record;
}

HandleRecord DisabledRecord(std::uint8_t handle) {
  HandleRecord record;
  record.handle = handle;
  record.status = HandleStatus::kDisabled;
  return record;
}

PoseStatus ToPoseStatus(const HandleRecord& record) {
  switch (record.status) {
    case HandleStatus::kDisabled:
      return PoseStatus::kInvalid;
    case HandleStatus::kMissing:
      return record.port_status.out_of_volume() ? PoseStatus::kOutOfVolume : PoseStatus::kMissing;
    case HandleStatus::kValid:
      break;
  }
  if (!record.port_status.ready()) return PoseStatus::kInvalid;
  if (record.port_status.out_of_volume()) return PoseStatus::kOutOfVolume;
  if (record.port_status.partially_out_of_volume()) return PoseStatus::kPartiallyOutOfVolume;
  return PoseStatus::kOk;
}

const HandleRecord* TrackingReply::Find(std::uint8_t handle) const {
  for (const HandleRecord& record : handles) {
    if (record.handle == handle) return &record;
  }
  return nullptr;
}

}  // namespace ostnav::ndi
