#pragma once
// A pose as the system carries it: the transform, whether it can be trusted, when it was measured
// and, where known, how uncertain it is.

#include "core/pose_status.h"
#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <optional>

namespace ostnav {

// 6x6 covariance of a pose, in the tangent space ordered [rotation (rad); translation (mm)], as a
// perturbation applied on the left (in the "To" frame): T_true = Exp(xi) * T_estimate.
// See core/pose_covariance.h for how it propagates through compositions.
using PoseCovariance = Eigen::Matrix<double, 6, 6>;

struct TimedPose {
  Rigid3 transform = Rigid3::Identity();
  PoseStatus status = PoseStatus::kInvalid;
  double timestamp_s = 0.0;  // on the process clock (core/clock.h)
  std::optional<PoseCovariance> covariance;

  bool ok() const { return status == PoseStatus::kOk; }
};

}  // namespace ostnav
