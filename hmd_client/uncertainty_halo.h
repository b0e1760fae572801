#pragma once
// The uncertainty halo: how far from where it is drawn a point (the instrument tip, the planned
// target) may really be, with 95 % probability, in millimetres and in pixels of one eye.
//
// First-order propagation (seed S3: J C J^T): the point's 3x3 covariance is carried through the
// chain of transforms that takes it into the HMD frame, each link adding its own pose covariance
// (core/pose_covariance.h, left perturbation in the link's To frame); the registration adds its
// predicted target registration error (registration/paired_point.h PredictTreRms), taken as
// isotropic: TRE_rms^2 / 3 per axis. On screen the covariance becomes J C J^T with J the 2x3
// Jacobian of the eye's projection at the point.
//
// Which 95 %: the number in millimetres is the radius of the sphere that holds the true point
// with 95 % probability (the error is a 3-D vector; for an isotropic error it is
// sqrt(chi2_3(0.95)) sigma = 2.80 sigma). The halo on screen is the radius of the circle that
// holds the true point's projection with 95 % probability (2-D: what the surgeon sees is the
// error's projection; the part along the line of sight does not move the drawn point; isotropic:
// sqrt(chi2_2(0.95)) sigma = 2.45 sigma). Both are exact for anisotropic Gaussians (the
// probability integral is evaluated numerically, not bounded by the largest axis).

#include "core/rigid_transform.h"
#include "core/timed_pose.h"
#include "hmd_client/eye_projection.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace ostnav {

inline constexpr double kChiSquare95TwoDof = 5.991464547107979;
inline constexpr double kChiSquare95ThreeDof = 7.814727903251178;

// One transform of the chain with its covariance; nullopt = unknown (the halo is then
// incomplete, never silently zero).
struct UncertainLink {
  Rigid3 a_to_b = Rigid3::Identity();
  std::optional<PoseCovariance> covariance;
};
UncertainLink LinkFrom(const TimedPose& pose);
// b_to_a with its covariance (InverseCovariance), e.g. tracker_to_hmd from hmd_to_tracker.
UncertainLink InverseLink(const UncertainLink& link);

struct UncertainPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // mm^2
  bool complete = true;                                  // false if a link's covariance was unknown
};

// Carries the point through the links in order (links[0] maps from the point's frame), treating
// the point and all links as independent.
UncertainPoint PropagatePoint(const UncertainPoint& start, const std::vector<UncertainLink>& links);

// Isotropic covariance of a registration with predicted RMS TRE `tre_rms_mm` (3-D RMS).
Eigen::Matrix3d TreCovariance(double tre_rms_mm);
// The same from the fiducial configuration (fixed frame) and FLE at `target_in_fixed`;
// RefusedInput as PredictTreRms.
Eigen::Matrix3d TreCovariance(const std::vector<Eigen::Vector3d>& fixed_fiducials,
                              double fle_rms_mm, const Eigen::Vector3d& target_in_fixed);

// Radius r with P(|e| <= r) = probability for e ~ N(0, covariance) (exact, numerically).
double RadiusContaining(const Eigen::Matrix3d& covariance, double probability = 0.95);
double RadiusContaining(const Eigen::Matrix2d& covariance, double probability = 0.95);

// J (2x3) of the pixel with respect to the point in the HMD frame, and J C J^T.
Eigen::Matrix<double, 2, 3> ProjectionJacobian(const SpaamMatrix& eye,
                                               const Eigen::Vector3d& point_in_hmd);
Eigen::Matrix2d ScreenCovariance(const SpaamMatrix& eye, const Eigen::Vector3d& point_in_hmd,
                                 const Eigen::Matrix3d& covariance_in_hmd);

struct Halo {
  double radius_95_mm = 0;  // 3-D, see above
  bool on_screen = false;   // in front of the eye (w > 0); the pixel fields are valid only then
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  double radius_95_px = 0;  // 2-D, see above
  bool complete = true;     // false: some covariance was unknown; show "uncertainty unknown"
};

// The halo of a point given in the HMD frame, for one eye (G as from SPAAM or ComposeSpaam, with
// w > 0 in front).
Halo ComputeHalo(const SpaamMatrix& eye, const UncertainPoint& point_in_hmd);

}  // namespace ostnav
