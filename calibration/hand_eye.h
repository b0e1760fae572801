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
//   2. Ceres refinement of both unknowns over every pose: the rotation and translation residuals
//      between the two sides in the camera's axes, whitened by their covariance as the data
//      shows it (the median residuals first, then the inliers' 6x6 covariance, so radians and
//      millimetres are weighed by their real noise and the camera's rotation-translation
//      coupling is kept), with a Cauchy loss to find the outliers, then a plain least-squares
//      solve over the inliers.
//
// HandEyeFromMotions solves the motion form AX = XB (A_ij = A_i^-1 A_j, B_ij = B_i B_j^-1) with
// OpenCV's calibrateHandEye (Park) for TagsToMarkers alone, and CameraToTracker as the chordal
// mean of A_i X B_i^-1.
//
// Degenerate motion is refused: too little rotation between poses, or rotations all about one
// axis (then the translation along that axis is unobservable).

#include "core/rigid_transform.h"
#include "core/timed_pose.h"

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ostnav::calibration {

struct HandEyePose {
  Rigid3 markers_to_tracker = Rigid3::Identity();  // A_i
  Rigid3 tags_to_camera = Rigid3::Identity();      // B_i
};

struct HandEyeOptions {
  // The refinement weighs each pose's residual by the noise the data shows (a robust estimate
  // of the residuals' 6x6 covariance in the camera's axes), never below these floors.
  double min_rotation_noise_deg = 1e-4;
  double min_translation_noise_mm = 1e-4;
  double cauchy_scale = 3.0;  // of the whitened residual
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

// Temporal alignment of the two sides. Both stamp their samples on one clock, but not at the
// same point of a measurement: the NDI driver stamps a frame when its reply arrives (filtered,
// server/devices/ndi/frame_clock.h), on average half a poll period after the measurement
// (21 ms for a Vicra polled at 24 Hz), a camera at exposure; real devices add latencies no one
// states. A moving body makes every pair wrong by the motion in that offset (52 degrees/s and
// 21 ms: a degree per pair, CameraToTracker 10 to 30 mm off). The offset is found from the data
// without knowing X or Y: the angle between two poses of the body is the same on both sides
// (A_i^-1 A_j = X B_i^-1 B_j X^-1), so the offset is the one at which the tracker's angles between
// the camera's sample times agree best with the camera's.
struct HandEyeTimeOffsetOptions {
  double max_offset_s = 0.25;  // searched in [-max, +max]
  // The tracker is interpolated only between two samples at most this many of its sample periods
  // apart (TrackerMaxGapS), and never less than min_gap_s: across a longer gap (the body out of
  // sight, a stalled device) the motion is unknown, so a camera sample there is not paired.
  double max_gap_periods = 3;
  double min_gap_s = 0.05;
  int max_partners = 40;  // each camera sample is compared with this many that follow it
};

// The longest gap between two tracker samples that is interpolated across: max_gap_periods times
// the tracker's sample period, measured as the median interval between consecutive `samples`
// (sorted by time; gaps where the body was out of sight do not move a median), and at least
// min_gap_s. A 60 Hz tracker: 50 ms; 20 Hz: 150 ms. min_gap_s with fewer than two samples.
double TrackerMaxGapS(std::span<const TimedPose> samples, const HandEyeTimeOffsetOptions& options);

struct HandEyeTimeOffset {
  // The tracker's pose at t + offset_s pairs with the camera's at t.
  double offset_s = 0;
  double max_gap_s = 0;        // the gap interpolated across (TrackerMaxGapS of the tracker)
  double rms_deg = 0;          // RMS angle disagreement at offset_s
  double rms_deg_at_zero = 0;  // and without the offset
  int comparisons = 0;         // pairs of camera samples compared at offset_s
};

// markers_to_tracker: every OK tracker sample, by time; tags_to_camera: the camera samples of the
// pairs, by time. Throws RefusedInput when fewer than 6 camera samples have the tracker around
// them at every offset searched.
HandEyeTimeOffset EstimateHandEyeTimeOffset(const std::vector<TimedPose>& markers_to_tracker,
                                            const std::vector<TimedPose>& tags_to_camera,
                                            const HandEyeTimeOffsetOptions& options = {});

// The pose at time_s between the two samples (sorted by time) that bracket it: slerp of the
// rotation, linear translation. nullopt outside the samples or between two more than max_gap_s
// apart.
std::optional<Rigid3> InterpolateTimedPose(const std::vector<TimedPose>& samples, double time_s,
                                           double max_gap_s);

}  // namespace ostnav::calibration
