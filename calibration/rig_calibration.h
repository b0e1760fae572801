#pragma once
// Extrinsics of a rig of calibrated cameras from synchronised observations of a body with a known
// tag layout (core/tag_layout.h): where each camera is in the rig frame, the first camera's frame.
//
//   1. per camera and frame, the body's pose by PnP on the undistorted corners of its tags;
//   2. an initial CameraToRig per camera by averaging BodyToCameraA * inverse(BodyToCameraB) over
//      the frames both see (chained through other cameras when a camera never shares a frame
//      with the first): "pairwise PnP averaging", kept in the result for comparison;
//   3. Ceres bundle adjustment over every CameraToRig (the first held at identity) and every
//      frame's BodyToRig, minimising the reprojection error of every corner in pixels with a
//      Huber loss, so that a few bad corners do not pull the rig.
//
//   const RigCalibrationResult rig = CalibrateRig({camera_a, camera_b}, layout, observations);
//   const Rigid3 camera_b_to_camera_a = rig.cameras[1].camera_to_rig;
//
// Frames: the rig frame is camera 0's. Pixel convention: OpenCV's.

#include "calibration/camera_calibration.h"
#include "core/rigid_transform.h"
#include "core/tag_layout.h"

#include <Eigen/Core>

#include <array>
#include <map>
#include <string>
#include <vector>

namespace ostnav::calibration {

// One tag's four corners as camera `camera` saw them in synchronised frame `frame`.
struct RigTagObservation {
  int camera = 0;
  int frame = 0;
  int tag_id = 0;
  std::array<Eigen::Vector2d, 4> corners_px;  // the library's order, distorted pixels
};

struct RigCalibrationOptions {
  double huber_px = 1.0;      // the loss is quadratic below, linear above
  double outlier_px = 3.0;    // a corner further than this from its reprojection is an outlier
  int min_shared_frames = 3;  // frames two cameras must both see to be linked
  int max_iterations = 200;
};

struct RigCameraResult {
  Rigid3 camera_to_rig = Rigid3::Identity();          // after bundle adjustment
  Rigid3 initial_camera_to_rig = Rigid3::Identity();  // pairwise PnP averaging
  double rms_px = 0;  // reprojection RMS over this camera's inlier corners
  int corners = 0;    // corners this camera observed (of tags in the layout)
  int outliers = 0;   // of them, beyond outlier_px
  int frames = 0;     // frames in which it saw the body
};

struct RigCalibrationResult {
  std::vector<RigCameraResult> cameras;  // in the order given; cameras[0] is the rig frame
  std::map<int, Rigid3> body_to_rig;     // per frame
  double rms_px = 0;                     // over every inlier corner
  bool converged = false;
  std::string solver_report;  // Ceres's one-line summary
};

// Throws RefusedInput for fewer than two cameras, a camera that never sees the body or shares
// too few frames to be linked to the others; std::invalid_argument for an observation naming a
// camera that is not given.
RigCalibrationResult CalibrateRig(const std::vector<PinholeCamera>& cameras,
                                  const TagLayout& layout,
                                  const std::vector<RigTagObservation>& observations,
                                  const RigCalibrationOptions& options = {});

// The chordal mean of rigid transforms: the rotation nearest to the mean rotation matrix, the
// mean translation. Throws std::invalid_argument for none.
Rigid3 AverageTransforms(const std::vector<Rigid3>& transforms);

}  // namespace ostnav::calibration
