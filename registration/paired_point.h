#pragma once
// Paired-point rigid registration: the rigid transform MovingToFixed that best maps each moving
// point onto its partner in the fixed set, in the least-squares sense (Arun 1987 / Umeyama 1991
// SVD with the reflection fix of Fitzpatrick: R = U diag(1, 1, det(U V^T)) V^T), with the
// quality measures a navigation system must show: FRE, per-fiducial residuals, leave-one-out
// residuals, and the predicted target registration error (Fitzpatrick, West & Maurer 1998).
//
// Typical use: moving = fiducials located with the tracked stylus (reference frame), fixed = the
// same fiducials in the CT image, result = ReferenceToImage.

#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <vector>

namespace ostnav::registration {

struct PairedPointResult {
  Rigid3 moving_to_fixed = Rigid3::Identity();
  double fre_mm = 0;                 // root mean square of the residual distances (unweighted)
  std::vector<double> residuals_mm;  // |moving_to_fixed * moving_i - fixed_i| per point
  // Distance of fiducial i from its partner when the registration is computed WITHOUT it: a
  // bad fiducial stands out here much more than in residuals_mm. Empty when N < 4 (or when
  // turned off in PairedPointOptions). +infinity for a fiducial without which the remaining pairs
  // are degenerate (fewer than 3 with positive weight, coincident or collinear).
  std::vector<double> leave_one_out_mm;
};

// What RegisterPairedPoints computes besides the transform. Leave-one-out costs one more 3x3 SVD
// per pair: an ICP inner loop that only needs the transform turns it off.
struct PairedPointOptions {
  bool leave_one_out = true;
};

// Throws RefusedInput (with the reason) for: sizes that differ, fewer than 3 pairs, non-finite
// coordinates, coincident points, collinear points (in either set), negative or all-zero weights.
// `weights` (optional, one per pair) weight each pair's squared residual.
PairedPointResult RegisterPairedPoints(const std::vector<Eigen::Vector3d>& moving,
                                       const std::vector<Eigen::Vector3d>& fixed,
                                       const std::vector<double>& weights = {});
PairedPointResult RegisterPairedPoints(const std::vector<Eigen::Vector3d>& moving,
                                       const std::vector<Eigen::Vector3d>& fixed,
                                       const std::vector<double>& weights,
                                       const PairedPointOptions& options);

// A point set is collinear when the second-largest eigenvalue of its centred scatter matrix is
// below this fraction of the largest, i.e. its RMS spread along the second principal axis is below
// 1 % of that along the first. This is IGSTK's ratio (igstkLandmark3DRegistration.cxx sets 1e-4):
// at 1 % the rotation about the line is determined only to about FLE / spread, several degrees or
// worse for real trackers and fiducial spans, so the registration would be meaningless even
// though the SVD still returns one.
inline constexpr double kCollinearEigenvalueRatio = 1e-4;
// A point set is coincident when its RMS distance from its centroid is below
// max(kCoincidentMm, kCoincidentRelative * largest |coordinate|): far below any tracker's
// resolution, and the relative part keeps rounding of large coordinates from passing as spread.
inline constexpr double kCoincidentMm = 1e-6;
inline constexpr double kCoincidentRelative = 1e-9;

// Predicted RMS target registration error at `target` (in the fixed frame, mm) for a fiducial
// configuration `fixed_fiducials` (mm) and an isotropic fiducial localisation error `fle_rms_mm`:
//   TRE^2(r) = FLE^2 / N * (1 + 1/3 * sum_k d_k^2 / f_k^2)
// where d_k is the distance of the target from principal axis k of the fiducial configuration and
// f_k the RMS distance of the fiducials from that axis (Fitzpatrick 1998, eq. 46).
// Throws RefusedInput for fewer than 3 fiducials, a coincident or collinear configuration (f_k
// would be 0), a negative FLE or non-finite numbers.
double PredictTreRms(const std::vector<Eigen::Vector3d>& fixed_fiducials, double fle_rms_mm,
                     const Eigen::Vector3d& target);

// Expected FRE for a given FLE: FRE^2 = (1 - 2/N) FLE^2 (Fitzpatrick 1998, eq. 10); and its
// inverse, the FLE estimated from an observed FRE. Both throw RefusedInput for N <= 2 (FRE is
// then always 0) and for a negative or non-finite error.
double ExpectedFreRms(int n_fiducials, double fle_rms_mm);
double EstimateFleFromFre(int n_fiducials, double fre_rms_mm);

}  // namespace ostnav::registration
