#pragma once
// A calibration capture in the running server: poses of a tool relative to a reference, taken
// from published frames, until enough are taken; then the calibration from calibration/.
//
//   CalibrationCapture capture(spec, &repository);
//   auto sub = bus.Subscribe([&](const PublishedFrame& f) { capture.OnFrame(f); });
//   capture.Progress();                 // 120 of 300 poses, rotation spread 21.4 deg
//   CaptureResult result = capture.Finish();   // throws RefusedInput with the reason
//
// Kinds:
//  - pivot: the tip in the tool frame (calibration/pivot_calibration.h, default options, the
//    same as `ostnav-calibrate pivot`) and <Tool>TipTo<Tool> from it (TipToToolFromPivot);
//  - axis: the shaft direction (calibration/axis_calibration.h), signed towards the markers with
//    the known tip, and <Tool>TipTo<Tool> from both (TipToToolFromPivotAndAxis);
//  - points: one landmark, the mean position of the tool's origin in the reference frame (use the
//    tip frame, "StylusTip", as the tool) and the RMS spread of the samples about it.
//  - landmarks: hands-free landmark collection (calibration/landmark_detector.h, PLUS's rule: the
//    tip still within 1.5 mm for 1 s while the shaft pivots): the tool is the stylus marker frame
//    ("Stylus") and spec.tip_in_tool_mm its tip; wanted_poses is the number of landmarks. Every
//    sample feeds the detector; "taken" counts the landmarks found.
//  - surface: tip positions streamed while the user sweeps the anatomy (the tool is the tip frame,
//    "StylusTip"): the tool's origin in the reference frame, one point per novel pose (at least
//    spec.novelty's translation from the last point taken); wanted_poses is the number of points.
//  - hand-eye: pose pairs of one body seen by the tracker and by a camera (calibration/hand_eye.h,
//    AX = YB): the tool is the body's marker frame ("Reference") in the tracker's frame
//    (reference "Tracker"), spec.camera_tool its tag frame ("ReferenceTags") in
//    spec.camera_frame ("CamA"). Pairs are taken at the camera's sample times: the camera's
//    latest <CameraTool>To<CameraFrame>, and <Tool>To<Reference> interpolated at its timestamp
//    (GetAt) once the tracker has a sample at or after it; a pair counts as taken only when both
//    are OK and the tracker pose is novel. The capture also keeps every OK tracker sample, and
//    Finish first aligns the two in time (calibration::EstimateHandEyeTimeOffset: the tracker's
//    stamps and the camera's need not mark the same instant of a measurement), then pairs each
//    camera sample with the tracker at its time plus that offset, interpolated only across gaps
//    of about three tracker periods (calibration::TrackerMaxGapS: a camera sample where the
//    tracker lost sight longer is not paired). The tracker samples are kept in a bounded window
//    that slides: those no kept pair and no later camera sample can need (farther from every
//    kept pair than the offset search and a gap) are dropped, so an hours-long capture still
//    pairs its last camera samples. The result is <CameraFrame>To<Reference> (CameraToTracker,
//    the transform to accept) and <CameraTool>To<Tool> (TagsToMarkers, the second transform),
//    with per-pair residuals; acceptable when few pairs are outliers and the residuals' RMS are
//    within spec's limits.
//
// Only poses that add information are taken when spec.novelty is set
// (calibration/pose_novelty.h: moved and turned enough since the last pose taken, SlicerIGT's
// auto-calibration rule); the others are counted as redundant and neither kept nor written, so
// holding a tool still fills no capture with copies of one pose.
//
// Where a pose comes from, per published frame: the transform <Tool>To<Reference> if the frame
// publishes it, otherwise repository->Get(tool, reference, frame.time_s). A sample with the same
// timestamp as the previous one (a watchdog frame, a second device) is not taken twice. Samples
// that are not OK are kept (the file shows them) but do not count as taken poses.
//
// Finish writes every kept sample to spec.sequence_file as <Tool>To<Reference> with its status
// and timestamp (hand-eye: both transforms of each pair), so `ostnav-calibrate pivot --recording F
// --tool StylusToReference` computes the same result offline; it is written even when the
// calibration is refused (for diagnosis). Hand-eye aligned in time also writes the pairs as
// solved (the tracker interpolated at each camera sample's time plus the offset, stamped at the
// camera's time) to <stem>-aligned.igs.mha beside it (CaptureResult::aligned_sequence_file), so
// `ostnav-calibrate hand-eye --recording` on that file reproduces the live result.

#include "calibration/axis_calibration.h"
#include "calibration/hand_eye.h"
#include "calibration/landmark_detector.h"
#include "calibration/pivot_calibration.h"
#include "calibration/pose_novelty.h"
#include "core/timed_pose.h"
#include "core/transform_name.h"
#include "core/transform_repository.h"
#include "server/published_frame.h"

#include <Eigen/Core>

#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::server {

enum class CaptureKind { kPivot, kAxis, kPoints, kLandmarks, kSurface, kHandEye };
// "pivot", "axis", "points", "landmarks", "surface", "hand-eye"
const char* ToString(CaptureKind kind);
std::optional<CaptureKind> CaptureKindFromString(std::string_view text);

struct CaptureSpec {
  CaptureKind kind = CaptureKind::kPivot;
  std::string tool;                     // a frame: "Stylus"
  std::string reference = "Reference";  // a frame: "Reference" or "Tracker"
  int wanted_poses = 300;               // OK poses to take; then the capture takes no more
  std::filesystem::path sequence_file;  // the captured samples; empty: not written
  // Axis: the tip in the tool frame (from the current <Tool>TipTo<Tool>), to sign the shaft.
  // Landmarks: the tip whose stillness makes a landmark.
  std::optional<Eigen::Vector3d> tip_in_tool_mm;
  // When set, an OK pose is taken only if it moved and turned enough since the last one taken.
  std::optional<calibration::PoseNoveltyOptions> novelty;
  // Landmarks: the detector's rule (PLUS's defaults).
  calibration::LandmarkDetectorOptions landmark_options;
  // Hand-eye: the body's tag frame ("ReferenceTags") and the camera frame ("CamA").
  std::string camera_tool;
  std::string camera_frame;
  calibration::HandEyeOptions hand_eye_options;
  // Hand-eye: align the tracker's samples with the camera's in time before pairing (see above);
  // false pairs them at their stamps as they are.
  bool hand_eye_align_time = true;
  calibration::HandEyeTimeOffsetOptions hand_eye_time_offset_options;
  // Hand-eye: the result is acceptable only when the inliers' residuals stay within these RMS
  // limits and at most a fifth of the pairs are outliers. The outlier test weighs the residuals
  // by the pairs' own spread, so a uniformly bad set passes it; these limits do not.
  double hand_eye_max_translation_rms_mm = 2.0;
  double hand_eye_max_rotation_rms_deg = 0.5;

  // "StylusToReference": the transform captured.
  std::string CapturedName() const { return TransformName(tool, reference).ToString(); }
};

struct CaptureProgress {
  CaptureSpec spec;
  int taken = 0;                   // OK poses taken
  int skipped = 0;                 // samples seen that were not OK
  int redundant = 0;               // OK poses not taken: too close to the last one taken
  double rotation_spread_deg = 0;  // of the poses taken so far (RotationSpreadDeg)
  double position_rms_mm = 0;      // RMS distance of the taken origins from their mean
  std::vector<calibration::Landmark> landmarks;  // landmarks: those found so far, in order
  std::size_t tracker_samples = 0;  // hand-eye: the tracker samples kept for the alignment
  bool complete() const { return taken >= spec.wanted_poses; }
};

struct CaptureResult {
  CaptureSpec spec;
  int taken = 0;
  int skipped = 0;
  int redundant = 0;
  std::optional<calibration::PivotResult> pivot;
  std::optional<calibration::AxisResult> axis;
  Eigen::Vector3d axis_towards_markers = Eigen::Vector3d::UnitZ();  // axis: the signed shaft
  // Points: the landmark in the reference frame and the spread of its samples.
  Eigen::Vector3d point_in_reference_mm = Eigen::Vector3d::Zero();
  double point_rms_mm = 0;
  // Landmarks: every landmark found, in the reference frame, in the order found.
  std::vector<calibration::Landmark> landmarks;
  // Surface: the tip positions taken, in the reference frame.
  std::vector<Eigen::Vector3d> surface_points_mm;
  // Hand-eye: the solution; transform_name/transform is <CameraFrame>To<Reference> and
  // second_transform_name/second_transform <CameraTool>To<Tool>.
  std::optional<calibration::HandEyeResult> hand_eye;
  // Hand-eye: the time offset the pairs were formed with (when aligned), and the file of the
  // aligned pairs (empty: not written).
  std::optional<calibration::HandEyeTimeOffset> hand_eye_time_offset;
  std::filesystem::path aligned_sequence_file;
  std::optional<std::string> second_transform_name;
  Rigid3 second_transform = Rigid3::Identity();

  // The calibration to accept (pivot, axis): "StylusTipToStylus" and its value. Not for points.
  std::optional<std::string> transform_name;
  Rigid3 transform = Rigid3::Identity();
  // Whether the result may be accepted; when not, why (a poor pivot).
  bool acceptable = false;
  std::string quality = "good";  // "good" or "poor"
  std::string quality_reason;
};

class CalibrationCapture {
 public:
  // `repository` may be null: then only frames that publish <Tool>To<Reference> feed it. Throws
  // std::invalid_argument for a bad spec (frame names, wanted_poses < 1, axis or landmarks
  // without a tip).
  CalibrationCapture(CaptureSpec spec, const TransformRepository* repository);

  // From a FrameBus subscription (any thread): takes the frame's pose (see above).
  void OnFrame(const PublishedFrame& frame);
  // Takes one sample of <Tool>To<Reference> directly (not for hand-eye).
  void AddSample(const TimedPose& tool_to_reference);
  // Hand-eye: takes one pair of one instant, <Tool>To<Reference> and <CameraTool>To<CameraFrame>
  // (a pair with the camera timestamp of the previous one is not taken twice).
  void AddPair(const TimedPose& tool_to_reference, const TimedPose& tags_to_camera);

  CaptureProgress Progress() const;
  const CaptureSpec& spec() const { return spec_; }
  // Writes the sequence file (if named), then calibrates. Throws RefusedInput with the reason
  // (too few poses, too little rotation, ...), SequenceFileError if the file cannot be written.
  CaptureResult Finish() const;

 private:
  // Hand-eye, the caller holds mutex_: how far from a camera sample's time the alignment reads
  // tracker samples (the offset search and a gap on each side), whether a tracker sample at
  // time_s may still be needed once the capture is complete, and the window's slide.
  double TrackerReachS() const;
  bool TrackerStillNeeded(double time_s) const;
  void DropUnneededTrackerSamples();

  CaptureSpec spec_;
  std::string captured_name_;
  const TransformRepository* repository_;
  mutable std::mutex mutex_;
  std::vector<TimedPose> samples_;         // every kept sample, in order
  std::vector<TimedPose> camera_samples_;  // hand-eye: the camera's side of each kept pair
  std::string camera_name_;                // hand-eye: "ReferenceTagsToCamA"
  std::optional<double> last_camera_time_s_;
  std::vector<TimedPose> tracker_history_;  // hand-eye: the OK tracker samples kept, by time
  int taken_ = 0;
  int redundant_ = 0;
  std::optional<calibration::PoseNoveltyFilter> novelty_;
  std::optional<calibration::LandmarkDetector> landmark_detector_;
};

}  // namespace ostnav::server
