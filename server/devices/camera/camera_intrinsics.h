#pragma once
// A camera's calibrated pinhole model and lens distortion, as read from its calibration file, and
// the one operation the pose code needs from it: taking detected (distorted) pixels to the ideal
// pixels of the same camera without distortion.
//
// Calibration JSON (written by `ostnav-calibrate camera`, or by hand):
//   {"fx": 1400.2, "fy": 1399.8, "cx": 959.1, "cy": 540.3,
//    "distortion": [k1, k2, p1, p2, k3],     // OpenCV's order; 0, 4, 5, 8, 12 or 14 numbers
//    "rms_px": 0.21, "per_image_px": [0.19, 0.23, ...],
//    "width": 1920, "height": 1080,          // optional: the image size it was calibrated at
//    "principal_point_sd_px": [0.4, 0.3]}   // optional: standard errors of cx, cy (OpenCV's
//                                           // stdDeviationsIntrinsics); files without it load
// Pixel convention: OpenCV's, the centre of the top-left pixel is (0, 0).

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace ostnav::server {

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> distortion;  // OpenCV's coefficients; empty: none
  double rms_px = 0;               // RMS reprojection error of the calibration
  std::vector<double> per_image_px;
  int width = 0, height = 0;  // 0 when not given
  // Standard errors of cx, cy from the calibration (0 when not given): a principal point error
  // shifts every corner of a view alike, which the pose covariance must include
  // (reprojection_covariance.h).
  double cx_sd_px = 0, cy_sd_px = 0;

  Eigen::Matrix3d CameraMatrix() const;
};

// Throws ConfigError (core/config_reader.h) naming the file, the field and the reason.
CameraIntrinsics LoadCameraIntrinsics(const std::filesystem::path& file);
CameraIntrinsics ParseCameraIntrinsics(const std::string& text, const std::filesystem::path& file);
// The calibration JSON for `intrinsics` (the format above).
std::string FormatCameraIntrinsics(const CameraIntrinsics& intrinsics);

// The ideal pixels (same fx, fy, cx, cy, no distortion) of distorted pixels, iterated to 1e-10.
std::vector<Eigen::Vector2d> UndistortPixels(const CameraIntrinsics& intrinsics,
                                             const std::vector<Eigen::Vector2d>& pixels);

}  // namespace ostnav::server
