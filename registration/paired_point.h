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
  double fre_mm = 0;                   // root mean square of the residual distances
  std::vector<double> residuals_mm;    // |moving_to_fixed * moving_i - fixed_i| per point
  // Distance of fiducial i from its partner when the registration is computed WITHOUT it: a
  // bad fiducial stands out here much more than in residuals_mm. Empty when N < 4.
  std::vector<double> leave_one_out_mm;
};

// Throws RefusedInput (with the reason) for: sizes that differ, fewer than 3 pairs, non-finite
// coordinates, coincident points, collinear points (in either set), negative or all-zero weights.
// `weights` (optional, one per pair) weight each pair's squared residual.
PairedPointResult RegisterPairedPoints(const std::vector<Eigen::Vector3d>& moving,
                                       const std::vector<Eigen::Vector3d>& fixed,
                                       const std::vector<double>& weights = {});

// Predicted RMS target registration error at `target` (in the fixed frame, mm) for a fiducial
// configuration `fixed_fiducials` (mm) and an isotropic fiducial localisation error `fle_rms_mm`:
//   TRE^2(r) = FLE^2 / N * (1 + 1/3 * sum_k d_k^2 / f_k^2)
// where d_k is the distance of the target from principal axis k of the fiducial configuration and
// f_k the RMS distance of the fiducials from that axis (Fitzpatrick 1998, eq. 46).
double PredictTreRms(const std::vector<Eigen::Vector3d>& fixed_fiducials, double fle_rms_mm,
                     const Eigen::Vector3d& target);

// Expected FRE for a given FLE: FRE^2 = (1 - 2/N) FLE^2 (Fitzpatrick 1998, eq. 10); and its
// inverse, the FLE estimated from an observed FRE.
double ExpectedFreRms(int n_fiducials, double fle_rms_mm);
double EstimateFleFromFre(int n_fiducials, double fre_rms_mm);

}  // namespace ostnav::registration
