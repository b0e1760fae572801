#pragma once
// The pose of a rigid body carrying several tags (tag_layout.h) from one camera's detections:
// every detected tag of the layout gives two candidate body poses (its two IPPE solutions through
// its tag-to-body transform); the candidate that reprojects all the body's corners best starts an
// iterative PnP over every corner, refined by Levenberg-Marquardt. Several tags at different
// places resolve the single-tag flip; a body seen through one tag only inherits that tag's
// ambiguity handling (tag_pose.h).
//
// The covariance comes from the reprojection Jacobian of all corners, with the error every corner
// of the view shares (the detector's, the principal point's) included (reprojection_covariance.h).

#include "core/rigid_transform.h"
#include "core/tag_layout.h"
#include "core/timed_pose.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/tag_detector.h"
#include "server/devices/camera/tag_pose.h"

#include <optional>
#include <vector>

namespace ostnav::server {

struct BodyPose {
  Rigid3 body_to_camera = Rigid3::Identity();
  PoseCovariance covariance = PoseCovariance::Zero();  // TimedPose convention, camera frame
  double reprojection_px = 0;                          // RMS over every corner used
  std::vector<int> tag_ids;                            // the tags used
  bool ambiguous = false;  // one tag only and its flip not resolved: do not trust
};

struct BodyPoseOptions {
  TagPoseOptions tag;  // sigma_px, ambiguity thresholds
  // Above this RMS reprojection error (px) the fit is refused (a wrong tag id or a bad corner).
  double max_reprojection_px = 2.0;
};

// Detections are those of one camera frame (distorted pixels; they are undistorted here). Ids
// not in the layout are ignored, an id detected twice is dropped. Empty when no tag of the body
// is seen or the fit is refused.
std::optional<BodyPose> EstimateBodyPose(
    const TagLayout& layout, const std::vector<TagDetection>& detections,
    const CameraIntrinsics& intrinsics, const BodyPoseOptions& options = {},
    const std::optional<Rigid3>& previous_body_to_camera = std::nullopt);

}  // namespace ostnav::server
