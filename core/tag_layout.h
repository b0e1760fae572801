#pragma once
// A rigid body that carries AprilTags at known places (a tool, the patient reference, the HMD):
// each tag's id, size and tag-to-body transform. Read from JSON:
//   {"body": "Reference", "family": "tag36h11",
//    "tags": [{"id": 3, "size_mm": 40, "translation_mm": [0, 0, 0],
//              "rotation_deg": [0, 0, 0]}, ...]}   // rotation vector (axis * angle), degrees
// The format is shared by the server (server/devices/camera) and the simulator (sim/camera).
// Tag frames are the library's (x right, y down the printed tag, z into it; tag_pose.h).

#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <array>

#include <filesystem>
#include <string>
#include <vector>

namespace ostnav {

// Corner i of the library's order in the tag frame (x right, y down the printed tag, z into it):
// (-s/2, +s/2, 0), (+s/2, +s/2, 0), (+s/2, -s/2, 0), (-s/2, -s/2, 0) for tag size s (mm).
std::array<Eigen::Vector3d, 4> TagCornersInTag(double tag_size_mm);

struct TagPlacement {
  int id = 0;
  double size_mm = 0;
  Rigid3 tag_to_body = Rigid3::Identity();
};

struct TagLayout {
  std::string body;  // a frame name: "Reference" gives ReferenceToCamera
  std::string family = "tag36h11";
  std::vector<TagPlacement> tags;

  const TagPlacement* Find(int id) const;
  // The four corners of a placed tag in the body frame, in the library's order.
  std::vector<Eigen::Vector3d> CornersInBody(const TagPlacement& tag) const;
};

// Throws ConfigError with the file, field and reason (also for a repeated id or no tags).
TagLayout LoadTagLayout(const std::filesystem::path& file);
TagLayout ParseTagLayout(const std::string& text, const std::filesystem::path& file);

}  // namespace ostnav
