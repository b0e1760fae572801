#pragma once
// The HMD's share of the error (issue 9): how far from a target the surgeon sees its overlay
// after the SPAAM eye calibration (calibration/spaam.h), in millimetres at the target's depth and
// in display pixels. Simulation only: it needs the true eye to say where the overlay is seen.
//
// Frames: HMD (the HMD's markers); the eye's vision frame (x right, y down, z forward), fixed to
// the HMD (SimulatedEye::hmd_to_eye). A target is drawn at the pixel the calibrated SPAAM matrix
// gives for where the system believes the target is; the true eye sees that pixel along a ray;
// the error in mm is the distance from the real target to that ray's point at the target's depth
// (the quantity of DESIGN.md's "under 2 mm at the target at arm's length"); the error in pixels
// is the distance between that pixel and where the true eye sees the real target.

#include "calibration/spaam.h"
#include "calibration/spaam_session.h"
#include "verify/error_statistics.h"

#include <Eigen/Core>

#include <vector>

namespace ostnav::verify {

struct OverlayError {
  double mm = 0;        // at the target's depth
  double px = 0;        // on the display
  double depth_mm = 0;  // of the real target from the eye, along its viewing axis
};

// `target_in_hmd`: where the target really is; `believed_in_hmd`: where the system believes it
// is (the same point when only the eye calibration is judged). A target behind the eye gives
// infinite errors.
OverlayError OverlayErrorOf(const SimulatedEye& eye, const SpaamMatrix& drawn_with,
                            const Eigen::Vector3d& target_in_hmd,
                            const Eigen::Vector3d& believed_in_hmd);

struct OverlayStatistics {
  ErrorStatistics mm;
  ErrorStatistics px;
  double mean_depth_mm = 0;
};
OverlayStatistics SummarizeOverlay(const std::vector<OverlayError>& errors);

struct HmdOverlayOptions {
  SpaamSessionOptions session;       // display size, alignments, depths
  SimulatedSpaamUser::Options user;  // pointing and tracking noise of the simulated user
  unsigned seed = 1;
};

// Both eyes calibrated by a simulated user (one SPAAM session each), then every target judged
// through both eyes (the statistics pool the two).
struct HmdOverlay {
  SpaamResult left, right;
  // The eye calibration alone: the system knows where the targets are.
  OverlayStatistics eye_calibration;
  // What the surgeon sees: the targets drawn where the system believes they are (registration
  // and calibrations included), with the calibrated eyes.
  OverlayStatistics as_seen;
};

// Throws RefusedInput when a session cannot be solved, std::invalid_argument when the target
// lists differ in length.
HmdOverlay SimulateHmdOverlay(const SimulatedEye& left_eye, const SimulatedEye& right_eye,
                              const std::vector<Eigen::Vector3d>& targets_in_hmd,
                              const std::vector<Eigen::Vector3d>& believed_in_hmd,
                              const HmdOverlayOptions& options = {});

}  // namespace ostnav::verify
