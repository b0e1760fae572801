#pragma once
// Pivot calibration: where is the tip of a tracked tool, given poses recorded while the tip rests
// in a divot and the tool is tilted around it?
//
// Input: poses StylusToReference = [R_i | t_i] (or StylusToTracker when no reference frame is
// used; the caller composes inverse(ReferenceToTracker) * StylusToTracker per frame).
// Model: the tip, fixed in the tool frame at p_tip, maps to one point of the reference frame:
//   R_i * p_tip + t_i = p_pivot   for every pose,
// i.e. the stacked linear system [R_i | -I] [p_tip; p_pivot] = -t_i (Yaniv 2015's algebraic
// one-step method, also used by PLUS, IGSTK and scikit-surgery).
//
// What this adds over those toolkits:
//  - refusal (RefusedInput, with the reason) of too few usable poses, too little rotation, a
//    rank-deficient system (e.g. spinning about the shaft only), non-finite or non-rigid poses;
//  - per-pose residual distances |R_i p_tip + t_i - p_pivot| with the same meaning for every
//    method (scikit-surgery's differ by method), an inlier mask, and an RMS over the inliers;
//  - per-pose outlier handling (RANSAC, or PLUS-like 3-sigma rejection of whole poses rather
//    than single rows), then an optional Ceres refinement with a robust loss;
//  - a quality flag: a result with a high RMS or too few inliers is kPoor and must not be shown
//    as a confident tip.

#include "calibration/pivot_refinement.h"
#include "core/timed_pose.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::calibration {

enum class PivotMethod {
  kAlgebraic,       // least squares on every usable pose (column-pivoting QR)
  kSphereFit,       // sphere fitted to the tool origins, then p_tip = mean R_i^T (p_pivot - t_i)
  kRansac,          // minimal samples of 3 poses, consensus within inlier_threshold_mm, refit
  kSigmaRejection,  // refit while dropping poses whose residual exceeds mean + k sigma
};
std::string_view ToString(PivotMethod method);

enum class PivotQuality { kGood, kPoor };

struct PivotOptions {
  PivotMethod method = PivotMethod::kRansac;
  // Then refine with Ceres and a robust loss over every usable pose (see pivot_refinement.h).
  bool refine = true;
  PivotRefinementOptions refinement;

  // Refusals.
  int min_usable_poses = 10;              // OK poses needed (and inliers needed after rejection)
  double min_rotation_spread_deg = 15.0;  // PLUS's limit; see PivotResult::rotation_spread_deg
  // Smallest singular value of the stacked system divided by sqrt(pose count). The tip error
  // grows as 1 / this value; 0 means the tip is unobservable along some direction (all rotations
  // about one axis). About 0.1 for a 15 degree tilt.
  double min_normalized_singular_value = 0.02;

  // Outliers. A pose is an inlier when its residual distance is at most this (RANSAC consensus,
  // and the final classification after a Ceres refinement). 1 mm suits a Vicra (0.25 mm RMS).
  double inlier_threshold_mm = 1.0;
  // At most this many samples; RANSAC stops earlier once a sample of 3 inliers has been drawn
  // with probability 1 - 1e-6 at the best inlier fraction seen (about 10 samples at 92 %).
  int ransac_iterations = 200;
  std::uint32_t ransac_seed = 1;
  double rejection_sigmas = 3.0;  // kSigmaRejection: drop residual > mean + k * stddev

  // Quality: kPoor when the inlier RMS exceeds this (PLUS's HIGH_ERROR is 5 mm; a Vicra pivot
  // gives 0.3-0.6 mm) or when fewer than this fraction of the usable poses are inliers.
  double poor_rms_mm = 1.0;
  double min_inlier_fraction = 0.5;
};

struct PivotResult {
  Eigen::Vector3d tip_in_tool_mm = Eigen::Vector3d::Zero();  // translation of StylusTipToStylus
  Eigen::Vector3d pivot_in_reference_mm = Eigen::Vector3d::Zero();
  PivotMethod method = PivotMethod::kAlgebraic;
  bool refined = false;  // a Ceres refinement ran

  // Per usable (OK) pose, in input order: its index in the input, its residual distance
  // |R_i p_tip + t_i - p_pivot| (mm) and whether it is an inlier.
  std::vector<std::size_t> pose_index;
  std::vector<double> residual_mm;
  std::vector<bool> inlier;
  // Root mean square of residual_mm over the inliers. With RANSAC or a refinement the inliers
  // are the poses within inlier_threshold_mm, so this RMS cannot exceed the threshold; noisy
  // tracking then shows as a low inlier fraction, which is also judged (min_inlier_fraction).
  double rms_mm = 0;
  int usable_count = 0;
  int inlier_count = 0;
  int skipped_count = 0;  // input poses that were not OK (not used)

  // Rotation spread: the largest angle (deg) between any pose's rotation and the mean rotation
  // (the chordal L2 mean: the rotation nearest to the average of the rotation matrices), over the
  // usable poses and over the inliers.
  double rotation_spread_deg = 0;
  double inlier_rotation_spread_deg = 0;
  // Conditioning of the stacked inlier system [R_i | -I].
  double smallest_singular_value = 0;
  double normalized_smallest_singular_value = 0;  // divided by sqrt(inlier count)
  double condition_number = 0;

  PivotQuality quality = PivotQuality::kPoor;
  std::string quality_reason;  // empty when kGood
  bool confident() const { return quality == PivotQuality::kGood; }
};

// Throws RefusedInput (reason in the message) for: an OK pose with a non-finite number or a
// non-orthonormal rotation (its index is named), fewer than min_usable_poses OK poses (or
// inliers), a rotation spread below min_rotation_spread_deg, a rank-deficient system. Throws
// std::invalid_argument for options out of range.
PivotResult CalibratePivot(const std::vector<TimedPose>& stylus_to_reference,
                           const PivotOptions& options = {});

// The rotation spread as defined in PivotResult, in degrees, of a non-empty list of rotations.
double RotationSpreadDeg(const std::vector<Eigen::Matrix3d>& rotations);

}  // namespace ostnav::calibration
