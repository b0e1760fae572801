#pragma once
// Fusion of independent estimates of one transform (the same body seen by several cameras of a
// rig, or by a camera and the optical tracker) in information form on SE(3), not by averaging
// matrices:
//   linearise at T0; each estimate i says T_i = Exp(xi_i) T0 with xi_i = Log(T_i T0^-1);
//   Lambda = sum Sigma_i^-1,  delta = Lambda^-1 sum Sigma_i^-1 xi_i,  T0 <- Exp(delta) T0;
//   repeat until delta is negligible; the fused covariance is Lambda^-1.
// With diagonal covariances this is S3's inverse-variance fusion. All estimates must be of the
// same A_to_B with covariances in the TimedPose convention (left perturbation in B): bring
// camera poses into one frame first (body_to_rig = camera_to_rig * body_to_camera, with
// ComposeCovariance from core/pose_covariance.h).

#include "core/rigid_transform.h"
#include "core/timed_pose.h"

#include <vector>

namespace ostnav::server {

struct PoseEstimate {
  Rigid3 transform = Rigid3::Identity();
  PoseCovariance covariance = PoseCovariance::Identity();
};

// Throws std::invalid_argument for no estimates or a covariance that is not positive definite.
PoseEstimate FusePoseEstimates(const std::vector<PoseEstimate>& estimates, int max_iterations = 10);

}  // namespace ostnav::server
