#pragma once
// Hand-eye calibration between the NDI tracker and a camera: a body carries both markers (the
// tracker sees MarkersToTracker) and tags (the camera sees TagsToCamera). At every pose i
//
//   MarkersToTracker_i * TagsToMarkers = CameraToTracker * TagsToCamera_i      (AX = YB)
//
// with two constant unknowns: TagsToMarkers (X, where the tags sit on the body) and
// CameraToTracker (Y, where the camera is), the transform that brings camera poses into the
// tracker's frame and so into the same transform repository.
//
//   1. closed form: OpenCV's calibrateRobotWorldHandEye (Shah's Kronecker method) for AX = YB;
//   2. Ceres refinement of both unknowns over every pose: rotation and translation residuals
//      between the two sides, each divided by the combined noise of the two sides (the camera's
//      translation noise taken larger along its optical axis), with a Cauchy loss to find the
//      outliers, then a plain least-squares solve over the inliers.
//
// HandEyeFromMotions solves the motion form AX = XB (A_ij = A_i^-1 A_j, B_ij = B_i B_j^-1) with
// OpenCV's calibrateHandEye (Park) for TagsToMarkers alone, and CameraToTracker as the chordal
// mean of A_i X B_i^-1.
//
// Degenerate motion is refused: too little rotation between poses, or rotations all about one
// axis (then the translation along that axis is unobservable).

#include "core/rigid_transform.h"

#include <string>
#include <vector>

namespace ostnav::calibration {

struct HandEyePose {
  Rigid3 markers_to_tracker = Rigid3::Identity();  // A_i
  Rigid3 tags_to_camera = Rigid3::Identity();      // B_i
};

struct HandEyeOptions {
  // Noise of each side's pose (1 sigma), for weighting the residuals.
  double tracker_rotation_sigma_deg = 0.1;
  double tracker_translation_sigma_mm = 0.25;
  double camera_rotation_sigma_deg = 0.3;
  double camera_lateral_sigma_mm = 0.3;  // across the camera's optical axis
  double camera_depth_sigma_mm = 1.5;    // along it
  double cauchy_scale = 3.0;             // of the whitened residual
  // A pose whose whitened residual norm exceeds this (sigmas over 6 numbers) is an outlier.
  double outlier_threshold = 5.0;
  int min_poses = 6;
  double min_rotation_deg = 20;     // the largest rotation between two poses must reach this
  double min_axis_spread_deg = 10;  // and the rotation axes must spread at least this much
  bool refine = true;
};

struct HandEyeResult {
  Rigid3 camera_to_tracker = Rigid3::Identity();  // Y
  Rigid3 tags_to_markers = Rigid3::Identity();    // X
  Rigid3 closed_form_camera_to_tracker = Rigid3::Identity();
  Rigid3 closed_form_tags_to_markers = Rigid3::Identity();
  bool refined = false;
  // Per pose: the angle and distance between A_i X and Y B_i (TagsToTracker both ways).
  std::vector<double> rotation_residual_deg;
  std::vector<double> translation_residual_mm;
  std::vector<bool> outlier;
  int outlier_count = 0;
  double rotation_rms_deg = 0;    // over inliers
  double translation_rms_mm = 0;  // over inliers
  double rotation_range_deg = 0;  // largest rotation between two poses
  double axis_spread_deg = 0;     // spread of the rotation axes between poses
};

// Throws RefusedInput with the reason for too few poses or degenerate motion.
HandEyeResult CalibrateHandEye(const std::vector<HandEyePose>& poses,
                               const HandEyeOptions& options = {});

struct HandEyeMotionResult {
  Rigid3 tags_to_markers = Rigid3::Identity();
  Rigid3 camera_to_tracker = Rigid3::Identity();
};
// AX = XB from the motions between poses. Same refusals as CalibrateHandEye.
HandEyeMotionResult HandEyeFromMotions(const std::vector<HandEyePose>& poses,
                                       const HandEyeOptions& options = {});

}  // namespace ostnav::calibration
