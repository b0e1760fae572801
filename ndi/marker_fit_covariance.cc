#include "ndi/marker_fit_covariance.h"

#include "core/pose_covariance.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>
#include <string>

namespace ostnav::ndi {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

MarkerFitCovariance::MarkerFitCovariance(const std::vector<Eigen::Vector3d>& markers_in_tool_mm,
                                         double marker_noise_rms_mm) {
  if (!std::isfinite(marker_noise_rms_mm) || marker_noise_rms_mm <= 0) {
    throw std::invalid_argument("marker fit covariance: the marker noise must be positive, not " +
                                std::to_string(marker_noise_rms_mm) + " mm");
  }
  if (markers_in_tool_mm.size() < 3) {
    throw std::invalid_argument(
        "marker fit covariance: " + std::to_string(markers_in_tool_mm.size()) +
        " markers; a rigid fit needs at least three");
  }
  // In the tool frame (T = identity) the Jacobian of marker i is [-[p_i]x, I]; the information
  // of a right perturbation in the tool frame is the same sum.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Eigen::Vector3d& p : markers_in_tool_mm) {
    Eigen::Matrix<double, 3, 6> jacobian;
    jacobian << -Skew(p), Eigen::Matrix3d::Identity();
    information += jacobian.transpose() * jacobian;
  }
  const double per_axis_variance = marker_noise_rms_mm * marker_noise_rms_mm / 3.0;
  information /= per_axis_variance;
  // Collinear markers leave the rotation about their line unobservable: a singular information.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(information);
  if (eigen.eigenvalues().minCoeff() <= 1e-9 * eigen.eigenvalues().maxCoeff()) {
    throw std::invalid_argument(
        "marker fit covariance: the markers are collinear, so the rotation about their line is "
        "not observable");
  }
  in_tool_ = information.llt().solve(PoseCovariance::Identity());
  in_tool_ = 0.5 * (in_tool_ + in_tool_.transpose());
}

PoseCovariance MarkerFitCovariance::InTracker(const Rigid3& tool_to_tracker) const {
  // T Exp(eta) = Exp(Ad_T eta) T.
  const PoseAdjoint adjoint = Adjoint(tool_to_tracker);
  PoseCovariance covariance = adjoint * in_tool_ * adjoint.transpose();
  return 0.5 * (covariance + covariance.transpose());
}

}  // namespace ostnav::ndi
