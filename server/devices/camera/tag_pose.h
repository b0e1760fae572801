#pragma once
// The pose of one square tag from its four corners: IPPE-square (OpenCV's SOLVEPNP_IPPE_SQUARE)
// gives the two poses a planar square allows, each refined by Levenberg-Marquardt; both are kept
// and the ambiguity is resolved, in this order:
//   1. by the previous pose of the same tag, when there is one and it tells the two apart;
//   2. by the ratio of their reprojection errors, when it is clear (second / best above
//      min_error_ratio);
//   3. otherwise the pose is ambiguous: the best is returned but flagged, and must not be
//      presented as valid (a multi-tag body or the other tracker resolves it, body_pose.h).
// Near frontal views (tilt under about 10 degrees) are where the two poses look alike.

#include "core/rigid_transform.h"
#include "core/tag_layout.h"
#include "core/timed_pose.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/reprojection_covariance.h"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <vector>

namespace ostnav::server {

using ostnav::TagCornersInTag;  // core/tag_layout.h: the corners in the tag frame

struct TagPoseSolution {
  Rigid3 tag_to_camera = Rigid3::Identity();
  double reprojection_px = 0;  // RMS over the four corners (ideal pixels)
};

enum class TagPoseChoice {
  kByPreviousPose,  // the solution nearer the previous pose
  kByErrorRatio,    // the other one reprojects clearly worse
  kAmbiguous,       // could not tell: do not trust
};

struct TagPose {
  TagPoseSolution best;                   // the chosen solution
  std::optional<TagPoseSolution> second;  // the other one, when IPPE found two
  TagPoseChoice choice = TagPoseChoice::kAmbiguous;
  double error_ratio = 1;  // second / best reprojection error (both refined); inf if one only
  PoseCovariance covariance =
      PoseCovariance::Zero();  // of best.tag_to_camera, TimedPose convention
};

struct TagPoseOptions {
  double sigma_px = 0.1;  // calibrated corner noise, for the covariance
  // The sd of an error shared by every corner of a view that the detector makes (px per axis;
  // reprojection_covariance.h: measured at decimation 2). The calibration's principal point
  // standard errors are added to it.
  double shared_offset_px = kDetectorSharedOffsetPx;
  double min_error_ratio = 3.0;  // second / best above this resolves by error alone
  // The previous pose decides when one solution is this many times nearer to it (in rotation)
  // than the other.
  double previous_pose_margin = 2.0;
};

// `ideal_corners_px`: the four corners in the library's order, undistorted (UndistortPixels).
// Throws std::invalid_argument for a non-positive size or non-finite corners.
TagPose EstimateTagPose(const std::array<Eigen::Vector2d, 4>& ideal_corners_px, double tag_size_mm,
                        const CameraIntrinsics& intrinsics, const TagPoseOptions& options = {},
                        const std::optional<Rigid3>& previous_tag_to_camera = std::nullopt);

// Refines object_to_camera by Levenberg-Marquardt on the reprojection of `object_points` onto
// `ideal_pixels` (no distortion); returns the refined pose and its RMS error (px).
TagPoseSolution RefinePose(const std::vector<Eigen::Vector3d>& object_points,
                           const std::vector<Eigen::Vector2d>& ideal_pixels,
                           const CameraIntrinsics& intrinsics, const Rigid3& object_to_camera);

// RMS reprojection error (px) of object points under a pose, against ideal pixels.
double ReprojectionRms(const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector2d>& ideal_pixels,
                       const CameraIntrinsics& intrinsics, const Rigid3& object_to_camera);

}  // namespace ostnav::server
