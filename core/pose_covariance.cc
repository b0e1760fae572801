#include "core/pose_covariance.h"

#include <Eigen/LU>

#include <cmath>

namespace ostnav {
namespace {

Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// V(w) = I + (1 - cos a)/a^2 W + (a - sin a)/a^3 W^2 maps the translation part of a tangent
// vector to the translation of Exp; near a = 0 its Taylor series avoids 0/0.
Eigen::Matrix3d LeftJacobianSo3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  const Eigen::Matrix3d W = Hat(w);
  if (a < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(a)) / (a * a) * W +
         (a - std::sin(a)) / (a * a * a) * W * W;
}

}  // namespace

Rigid3 Se3Exp(const PoseTangent& xi) {
  const Eigen::Vector3d w = xi.head<3>();
  return FromRotationVector(w, LeftJacobianSo3(w) * xi.tail<3>());
}

PoseTangent Se3Log(const Rigid3& transform) {
  const Eigen::Vector3d w = ToRotationVector(transform.linear());
  PoseTangent xi;
  xi.head<3>() = w;
  xi.tail<3>() = LeftJacobianSo3(w).partialPivLu().solve(transform.translation());
  return xi;
}

PoseAdjoint Adjoint(const Rigid3& transform) {
  const Eigen::Matrix3d r = transform.linear();
  PoseAdjoint ad = PoseAdjoint::Zero();
  ad.topLeftCorner<3, 3>() = r;
  ad.bottomLeftCorner<3, 3>() = Hat(transform.translation()) * r;
  ad.bottomRightCorner<3, 3>() = r;
  return ad;
}

PoseCovariance ComposeCovariance(const Rigid3& a_to_b, const PoseCovariance& a_to_b_covariance,
                                 const PoseCovariance& c_to_a_covariance) {
  const PoseAdjoint ad = Adjoint(a_to_b);
  return a_to_b_covariance + ad * c_to_a_covariance * ad.transpose();
}

PoseCovariance InverseCovariance(const Rigid3& a_to_b, const PoseCovariance& a_to_b_covariance) {
  // (Exp(xi) T)^-1 = T^-1 Exp(-xi) = Exp(-Ad_{T^-1} xi) T^-1.
  const PoseAdjoint ad = Adjoint(a_to_b.inverse());
  return ad * a_to_b_covariance * ad.transpose();
}

Eigen::Matrix3d TransformedPointCovariance(const Rigid3& a_to_b,
                                           const PoseCovariance& a_to_b_covariance,
                                           const Eigen::Vector3d& point_in_a) {
  // Exp(xi) q ~ q + w x q + v = q - q^ w + v, with q = a_to_b * point_in_a.
  const Eigen::Vector3d q = a_to_b * point_in_a;
  Eigen::Matrix<double, 3, 6> jacobian;
  jacobian.leftCols<3>() = -Hat(q);
  jacobian.rightCols<3>() = Eigen::Matrix3d::Identity();
  return jacobian * a_to_b_covariance * jacobian.transpose();
}

Eigen::Matrix3d TransformedPointCovariance(const Rigid3& a_to_b,
                                           const PoseCovariance& a_to_b_covariance,
                                           const Eigen::Vector3d& point_in_a,
                                           const Eigen::Matrix3d& point_covariance_in_a) {
  const Eigen::Matrix3d r = a_to_b.linear();
  return TransformedPointCovariance(a_to_b, a_to_b_covariance, point_in_a) +
         r * point_covariance_in_a * r.transpose();
}

std::string CovarianceProblem(const PoseCovariance& covariance) {
  if (!covariance.allFinite()) return "covariance has a number that is not finite";
  const double scale = std::max(covariance.cwiseAbs().maxCoeff(), 1e-300);
  const double asymmetry = (covariance - covariance.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > 1e-9 * scale) {
    return "covariance is not symmetric: max |C - C^T| = " + FormatShortest(asymmetry);
  }
  for (int i = 0; i < 6; ++i) {
    if (covariance(i, i) < 0) {
      return "covariance has a negative variance at index " + std::to_string(i) + ": " +
             FormatShortest(covariance(i, i));
    }
  }
  return {};
}

}  // namespace ostnav
