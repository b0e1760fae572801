#pragma once
// Camera intrinsics from views of a calibration board (calibration/calibration_board.h), with
// OpenCV's calibrateCamera (Zhang's method, then Levenberg-Marquardt over every view), and the
// intrinsics file the server reads (server/devices/camera/camera_intrinsics.h's format):
//   {"fx", "fy", "cx", "cy", "distortion": [k1, k2, p1, p2, k3], "rms_px", "per_image_px",
//    "width", "height", "principal_point_sd_px": [sd cx, sd cy]}
//
//   std::vector<CameraCalibrationView> views = ...;   // board points and their pixels per image
//   const CameraCalibrationResult r = CalibrateCamera(views, 1920, 1080);
//   SaveIntrinsics("camA.json", r);                    // atomic, the previous kept as camA.json.N
//
// Pixel convention: OpenCV's, the centre of the top-left pixel is (0, 0). Distortion: OpenCV's
// coefficients in its order.

#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::calibration {

// A pinhole camera with lens distortion.
struct PinholeCamera {
  int width = 0, height = 0;  // 0 when not known
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> distortion;  // OpenCV's order; empty for none

  // Pixel of a point in the camera frame (mm, z > 0), with distortion.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;
  // The ideal pixels (same fx, fy, cx, cy, no distortion) of distorted pixels.
  std::vector<Eigen::Vector2d> Undistort(const std::vector<Eigen::Vector2d>& pixels) const;
};

// The board points one image shows, and where.
struct CameraCalibrationView {
  std::string name;                           // the image file, for messages
  std::vector<Eigen::Vector3d> board_points;  // board frame, mm (z = 0)
  std::vector<Eigen::Vector2d> pixels;
};

struct CameraCalibrationOptions {
  int min_views = 10;
  // Zhang's method cannot tell the focal length from the distance when every board is seen at
  // the same angle: the board normals of two views must differ by at least this much.
  double min_tilt_spread_deg = 20;
  bool fix_k3 = false;  // five coefficients k1 k2 p1 p2 k3 (k3 held at 0 when fixed)
};

struct CameraCalibrationResult {
  PinholeCamera camera;
  double rms_px = 0;  // over every point of every view
  // Standard errors of cx, cy (OpenCV's calibrateCamera with stdDeviationsIntrinsics, from the
  // Jacobian and the residuals' variance): a principal point error shifts every pixel of a view
  // alike, which the pose covariance includes (server/devices/camera/reprojection_covariance.h).
  Eigen::Vector2d principal_point_sd_px = Eigen::Vector2d::Zero();
  std::vector<double> per_image_px;  // RMS per view, in the order given
  std::vector<std::string> view_names;
  std::vector<Rigid3> board_to_camera;  // per view
  double tilt_spread_deg = 0;           // largest angle between two views' board normals
  double max_tilt_deg = 0;              // largest angle of a board normal from the optical axis
};

// Throws RefusedInput (core/refused_input.h) with the reason for too few views, a view with
// fewer than 6 points, or too little tilt; std::invalid_argument for inconsistent input.
CameraCalibrationResult CalibrateCamera(const std::vector<CameraCalibrationView>& views, int width,
                                        int height, const CameraCalibrationOptions& options = {});

// The intrinsics file: exactly the keys the server reads.
std::string FormatIntrinsicsJson(const CameraCalibrationResult& result);
// Writes it atomically, the previous version kept as path.N; returns where it was kept.
std::optional<std::filesystem::path> SaveIntrinsics(const std::filesystem::path& path,
                                                    const CameraCalibrationResult& result);
// Reads an intrinsics file (the same format). Throws ConfigError naming the file, field, reason.
PinholeCamera LoadIntrinsics(const std::filesystem::path& path);

}  // namespace ostnav::calibration
