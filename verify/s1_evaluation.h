#pragma once
// The S1 accuracy-block protocol computed from what the tracker reported (seed system S1,
// issue 9): the probe's pivot and axis calibrations, the paired-point registration on the
// fiducial holes refined by ICP on surface points (registration/combined_registration.h), then
// the error of every target hole (distance) and through hole (angle) in the image (block) frame.
//
// Frames: Tracker; Reference (the patient reference mounted on the block); Stylus (the probe's
// markers); Image = the block frame of preop/accuracy_block.h, where the hole table is the
// truth. Per frame StylusToReference = inverse(ReferenceToTracker) * StylusToTracker; a frame
// where either tool is not OK is not used (an unsure pose is never a measurement).
//  - distance error = |ReferenceToImage * mean tip - planned position| over a dwell's frames;
//  - angular error = angle between ReferenceToImage * mean(R_i * shaft) and the planned axis.
//
// The same code serves a live session and the simulation; in simulation each stage's estimate
// can be replaced by the truth (S1Options), so the report says where the error comes from.

#include "calibration/axis_calibration.h"
#include "calibration/pivot_calibration.h"
#include "core/rigid_transform.h"
#include "core/timed_pose.h"
#include "preop/accuracy_block.h"
#include "registration/closest_point.h"
#include "registration/combined_registration.h"
#include "verify/error_statistics.h"
#include "verify/s1_plan.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace ostnav::verify {

// Both tools as the tracker reported them in one frame.
struct TrackedFrame {
  TimedPose stylus_to_tracker;
  TimedPose reference_to_tracker;
};
using Capture = std::vector<TrackedFrame>;

// What a session recorded, step by step, in the order of the plan.
struct S1Recording {
  Capture pivot;                    // tip in a divot, shaft tilted around it
  Capture spin;                     // tip in a divot, stylus turned about its shaft
  std::vector<Capture> fiducials;   // one dwell per S1Plan::fiducial_hole_ids
  Capture surface;                  // one frame per collected surface point
  std::vector<Capture> targets;     // one dwell per S1Plan::target_hole_ids (tip in the hole)
  std::vector<Capture> axis_holes;  // one dwell per S1Plan::axis_hole_ids (probe in the hole)
};

struct S1Options {
  calibration::PivotOptions pivot;
  calibration::AxisOptions axis;
  registration::CombinedRegistrationOptions registration;
  // Truth in place of a stage's estimate (simulation only; nullopt: estimate it).
  std::optional<Eigen::Vector3d> true_tip_in_stylus_mm;  // replaces the pivot calibration
  std::optional<Eigen::Vector3d> true_shaft_in_stylus;   // replaces the axis calibration
  std::optional<Rigid3> true_reference_to_image;         // replaces the registration
  // Added to the calibrated tip (stylus frame): a stage broken on purpose, to prove that the
  // verification catches it.
  Eigen::Vector3d injected_tip_error_mm = Eigen::Vector3d::Zero();
};

struct S1Evaluation {
  calibration::PivotResult pivot;
  calibration::AxisResult axis;
  registration::CombinedRegistrationResult registration;
  // What the measurements used (estimates, or the truth where S1Options gave it).
  Eigen::Vector3d tip_in_stylus_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d shaft_in_stylus = Eigen::Vector3d::UnitZ();  // from the tip towards the markers
  Rigid3 reference_to_image = Rigid3::Identity();
  // One per target hole, then one per through hole; an error is NaN where the dwell had no
  // usable frame.
  std::vector<HoleMeasurement> holes;
  // Calibrations or a registration that are not trustworthy, dwells without usable frames.
  std::vector<std::string> warnings;
};

// StylusToReference of one frame: OK only when both tools are OK.
TimedPose StylusToReference(const TrackedFrame& frame);

// Throws RefusedInput (the step named in the message) when a calibration or the registration
// refuses its data, or when the recording does not match the plan (dwell counts).
S1Evaluation EvaluateS1(const S1Recording& recording, const S1Plan& plan,
                        const preop::AccuracyBlock& block,
                        const registration::ClosestPointTree& block_surface,
                        const S1Options& options = {});

}  // namespace ostnav::verify
