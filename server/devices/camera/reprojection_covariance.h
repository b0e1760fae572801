#pragma once
// How uncertain a pose from PnP is: the first-order covariance from the reprojection Jacobian and
// a calibrated pixel noise, in the TimedPose convention (core/timed_pose.h): [rotation (rad);
// translation (mm)], a left perturbation in the camera frame,
// object_to_camera_true = Exp(xi) * object_to_camera.
//
// Two kinds of pixel error enter it:
//   - independent corner noise of sd sigma_px per coordinate: sigma_px^2 (J^T J)^-1;
//   - an error shared by every corner of the view, a common shift d of all pixels with covariance
//     C (2x2, px^2): the pose moves by A d with A = (J^T J)^-1 J^T S, S the stacked 2x2
//     identities, so it adds A C A^T. No residual shows such an error (the pose absorbs it), and
//     with many corners it dominates the lateral position: a principal point error, and the
//     apriltag library's own corner bias (SharedOffsetCovariance below).
//
// J stacks, for every object point p (camera frame p_c = object_to_camera * p), the derivative of
// its ideal pixel with respect to xi: d pixel / d p_c * [-[p_c]x, I]. The pixels are the ideal
// (undistorted) ones; the noise there equals the image noise up to the lens's local stretch
// (within 1 % for a webcam's mild distortion).

#include "core/rigid_transform.h"
#include "core/timed_pose.h"
#include "server/devices/camera/camera_intrinsics.h"

#include <Eigen/Core>

#include <vector>

namespace ostnav::server {

using ReprojectionJacobian = Eigen::Matrix<double, Eigen::Dynamic, 6>;

// 2N x 6: rows 2i, 2i+1 are the u, v of point i. Points must be in front of the camera.
ReprojectionJacobian PoseReprojectionJacobian(const std::vector<Eigen::Vector3d>& object_points,
                                              const Rigid3& object_to_camera, double fx, double fy);

// sigma_px^2 (J^T J)^-1 + A C A^T (above), C = shared_offset_px2. Eigenvalues of J^T J below
// 1e-12 of the largest are raised to that floor, so a degenerate view gives huge variances, never
// a crash or a falsely small one.
PoseCovariance ReprojectionCovariance(
    const std::vector<Eigen::Vector3d>& object_points, const Rigid3& object_to_camera, double fx,
    double fy, double sigma_px, const Eigen::Matrix2d& shared_offset_px2 = Eigen::Matrix2d::Zero());

// The sd of the apriltag library's corner error shared by every corner of a view (px per axis),
// measured on renders whose truth is exact (the renderer's pixel convention checked to 0.001 px:
// a dark square's centroid against its outline's): at decimation 2 and blur 0.4-0.8 px the
// per-view mean corner error has sd 0.029 px in u and 0.022 px in v after its independent part
// (within-view variance / 15) is taken out, with a mean of (-0.017, -0.014) px; at decimation 1
// it is not above the independent part. 80 views of a four-tag plate at 400-750 mm each.
inline constexpr double kDetectorSharedOffsetPx = 0.03;

// C for a camera: the principal point's variance from its calibration (cx_sd_px, cy_sd_px; 0 when
// the file has none) plus detector_shared_px^2 on each axis.
Eigen::Matrix2d SharedOffsetCovariance(const CameraIntrinsics& intrinsics,
                                       double detector_shared_px);

}  // namespace ostnav::server
