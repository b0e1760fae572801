#include "server/devices/camera/reprojection_covariance.h"

#include <Eigen/Eigenvalues>

#include <algorithm>

namespace ostnav::server {

ReprojectionJacobian PoseReprojectionJacobian(const std::vector<Eigen::Vector3d>& object_points,
                                              const Rigid3& object_to_camera, double fx,
                                              double fy) {
  ReprojectionJacobian jacobian(2 * object_points.size(), 6);
  for (std::size_t i = 0; i < object_points.size(); ++i) {
    const Eigen::Vector3d p = object_to_camera * object_points[i];
    const double inv_z = 1.0 / p.z();
    Eigen::Matrix<double, 2, 3> d_pixel_d_point;
    d_pixel_d_point << fx * inv_z, 0, -fx * p.x() * inv_z * inv_z,  //
        0, fy * inv_z, -fy * p.y() * inv_z * inv_z;
    Eigen::Matrix<double, 3, 6> d_point_d_xi;
    d_point_d_xi << 0, p.z(), -p.y(), 1, 0, 0,  // -[p]x, I
        -p.z(), 0, p.x(), 0, 1, 0,              //
        p.y(), -p.x(), 0, 0, 0, 1;
    jacobian.middleRows<2>(2 * i) = d_pixel_d_point * d_point_d_xi;
  }
  return jacobian;
}

PoseCovariance ReprojectionCovariance(const std::vector<Eigen::Vector3d>& object_points,
                                      const Rigid3& object_to_camera, double fx, double fy,
                                      double sigma_px, const Eigen::Matrix2d& shared_offset_px2) {
  const ReprojectionJacobian j = PoseReprojectionJacobian(object_points, object_to_camera, fx, fy);
  const Eigen::Matrix<double, 6, 6> information = j.transpose() * j;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(information);
  const Eigen::Matrix<double, 6, 1> values = eigen.eigenvalues();
  const double floor = values.maxCoeff() * 1e-12;
  Eigen::Matrix<double, 6, 1> inverse_values;
  // A direction the view does not constrain gets a huge variance, never a zero one.
  for (int k = 0; k < 6; ++k) inverse_values[k] = 1.0 / std::max(values[k], floor);
  const Eigen::Matrix<double, 6, 6> inverse_information =
      eigen.eigenvectors() * inverse_values.asDiagonal() * eigen.eigenvectors().transpose();
  PoseCovariance covariance = sigma_px * sigma_px * inverse_information;
  if (!shared_offset_px2.isZero()) {
    // J^T S: the sum of every point's 2x6 block, transposed (S stacks 2x2 identities).
    Eigen::Matrix<double, 6, 2> jt_s = Eigen::Matrix<double, 6, 2>::Zero();
    for (Eigen::Index i = 0; i + 1 < j.rows(); i += 2) jt_s += j.middleRows<2>(i).transpose();
    const Eigen::Matrix<double, 6, 2> a = inverse_information * jt_s;  // pose change per px shift
    covariance += a * shared_offset_px2 * a.transpose();
  }
  return 0.5 * (covariance + covariance.transpose());
}

Eigen::Matrix2d SharedOffsetCovariance(const CameraIntrinsics& intrinsics,
                                       double detector_shared_px) {
  const double floor2 = detector_shared_px * detector_shared_px;
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  c(0, 0) = intrinsics.cx_sd_px * intrinsics.cx_sd_px + floor2;
  c(1, 1) = intrinsics.cy_sd_px * intrinsics.cy_sd_px + floor2;
  return c;
}

}  // namespace ostnav::server
