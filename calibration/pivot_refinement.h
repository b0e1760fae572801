#pragma once
// Ceres refinement of a pivot calibration with a robust loss.
//
// Model: for every pose i (StylusToReference = [R_i | t_i]) the tip, fixed in the tool frame at
// tip_in_tool, sits on one point of the reference frame, pivot_in_reference:
//   e_i = R_i * tip_in_tool + t_i - pivot_in_reference        (mm, reference frame)
// The refinement minimises sum_i rho(|e_i|^2) over the six unknowns, where rho is a Huber or
// Cauchy loss whose scale is a residual distance in mm. A pose whose residual is far beyond the
// scale (a slipped tip, a mis-tracked frame) barely pulls on the solution; Cauchy's influence
// even falls to zero, which is why it is the default.

#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <vector>

namespace ostnav::calibration {

enum class RobustLoss { kHuber, kCauchy };

struct PivotRefinementOptions {
  RobustLoss loss = RobustLoss::kCauchy;
  // Residual distance (mm) where the loss stops being quadratic. About twice the per-pose
  // residual RMS of a good Vicra pivot (0.4-0.5 mm).
  double loss_scale_mm = 1.0;
  int max_iterations = 50;
};

struct PivotEstimate {
  Eigen::Vector3d tip_in_tool_mm = Eigen::Vector3d::Zero();         // tool (stylus) frame
  Eigen::Vector3d pivot_in_reference_mm = Eigen::Vector3d::Zero();  // reference (or tracker) frame
};

// Refines `initial` over all `stylus_to_reference` poses (all must be valid rigid transforms;
// the caller has already removed non-OK poses). Throws std::invalid_argument for bad options or
// an empty pose list.
PivotEstimate RefinePivot(const std::vector<Rigid3>& stylus_to_reference,
                          const PivotEstimate& initial, const PivotRefinementOptions& options = {});

}  // namespace ostnav::calibration
