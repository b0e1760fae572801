#pragma once
// First-order propagation of pose covariances through compositions, inverses and points.
//
// Convention (core/timed_pose.h): a pose estimate T with covariance Sigma (6x6) means
//   T_true = Exp(xi) * T,   xi = [rotation (rad); translation (mm)] ~ N(0, Sigma),
// a perturbation on the left, expressed in the "To" frame of T. Exp is the exponential of SE(3):
// the rotation Exp(w) and the translation V(w) v (see Se3Exp).
//
// For A = a_to_b and B = c_to_a (so A * B = c_to_b):
//   Exp(xa) A Exp(xb) B = Exp(xa) Exp(Ad_A xb) A B   ~   Exp(xa + Ad_A xb) A B,
// hence Sigma_AB = Sigma_A + Ad_A Sigma_B Ad_A^T when A and B are independent.

#include "core/rigid_transform.h"
#include "core/timed_pose.h"

#include <Eigen/Core>

namespace ostnav {

// A tangent vector of SE(3): [rotation vector (rad); translation (mm)].
using PoseTangent = Eigen::Matrix<double, 6, 1>;
using PoseAdjoint = Eigen::Matrix<double, 6, 6>;

// The exponential of SE(3) and its inverse (rotation angles below pi).
Rigid3 Se3Exp(const PoseTangent& xi);
PoseTangent Se3Log(const Rigid3& transform);

// Ad_T with T Exp(xi) T^-1 = Exp(Ad_T xi); for T = (R, t): [[R, 0], [t^ R, R]].
PoseAdjoint Adjoint(const Rigid3& transform);

// Covariance of a_to_b * c_to_a (= c_to_b) for independent a_to_b and c_to_a.
PoseCovariance ComposeCovariance(const Rigid3& a_to_b, const PoseCovariance& a_to_b_covariance,
                                 const PoseCovariance& c_to_a_covariance);

// Covariance of a_to_b^-1 (= b_to_a): Ad_{b_to_a} Sigma Ad_{b_to_a}^T.
PoseCovariance InverseCovariance(const Rigid3& a_to_b, const PoseCovariance& a_to_b_covariance);

// 3x3 covariance (mm^2) in frame B of the point a_to_b * point_in_a, for a point known exactly in
// A, and for a point with its own covariance in A (independent of the transform).
Eigen::Matrix3d TransformedPointCovariance(const Rigid3& a_to_b,
                                           const PoseCovariance& a_to_b_covariance,
                                           const Eigen::Vector3d& point_in_a);
Eigen::Matrix3d TransformedPointCovariance(const Rigid3& a_to_b,
                                           const PoseCovariance& a_to_b_covariance,
                                           const Eigen::Vector3d& point_in_a,
                                           const Eigen::Matrix3d& point_covariance_in_a);

// Empty if `covariance` is finite, symmetric (within 1e-9 relative) and has no negative diagonal
// element; otherwise the reason. Used where covariances enter from outside.
std::string CovarianceProblem(const PoseCovariance& covariance);

}  // namespace ostnav
