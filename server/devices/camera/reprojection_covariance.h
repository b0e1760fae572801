#pragma once
// How uncertain a pose from PnP is: the first-order covariance from the reprojection Jacobian and
// a calibrated pixel noise, Sigma = sigma_px^2 (J^T J)^-1, in the TimedPose convention
// (core/timed_pose.h): [rotation (rad); translation (mm)], a left perturbation in the camera
// frame, object_to_camera_true = Exp(xi) * object_to_camera.
//
// J stacks, for every object point p (camera frame p_c = object_to_camera * p), the derivative of
// its ideal pixel with respect to xi: d pixel / d p_c * [-[p_c]x, I]. The pixels are the ideal
// (undistorted) ones; the noise there equals the image noise up to the lens's local stretch
// (within 1 % for a webcam's mild distortion).

#include "core/rigid_transform.h"
#include "core/timed_pose.h"

#include <Eigen/Core>

#include <vector>

namespace ostnav::server {

using ReprojectionJacobian = Eigen::Matrix<double, Eigen::Dynamic, 6>;

// 2N x 6: rows 2i, 2i+1 are the u, v of point i. Points must be in front of the camera.
ReprojectionJacobian PoseReprojectionJacobian(const std::vector<Eigen::Vector3d>& object_points,
                                              const Rigid3& object_to_camera, double fx, double fy);

// sigma_px^2 (J^T J)^-1; eigenvalues of J^T J below 1e-12 of the largest are raised to that floor,
// so a degenerate view gives huge variances, never a crash or a falsely small one.
PoseCovariance ReprojectionCovariance(const std::vector<Eigen::Vector3d>& object_points,
                                      const Rigid3& object_to_camera, double fx, double fy,
                                      double sigma_px);

}  // namespace ostnav::server
