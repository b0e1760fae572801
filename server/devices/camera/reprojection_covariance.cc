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
                                      double sigma_px) {
  const ReprojectionJacobian j = PoseReprojectionJacobian(object_points, object_to_camera, fx, fy);
  const Eigen::Matrix<double, 6, 6> information = j.transpose() * j;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(information);
  const Eigen::Matrix<double, 6, 1> values = eigen.eigenvalues();
  const double floor = values.maxCoeff() * 1e-12;
  Eigen::Matrix<double, 6, 1> inverse_values;
  // A direction the view does not constrain gets a huge variance, never a zero one.
  for (int k = 0; k < 6; ++k) inverse_values[k] = 1.0 / std::max(values[k], floor);
  PoseCovariance covariance = sigma_px * sigma_px * eigen.eigenvectors() *
                              inverse_values.asDiagonal() * eigen.eigenvectors().transpose();
  return 0.5 * (covariance + covariance.transpose());
}

}  // namespace ostnav::server
