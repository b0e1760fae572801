#include "registration/combined_registration.h"

#include "core/refused_input.h"

#include <algorithm>
#include <cmath>

namespace ostnav::registration {

CombinedRegistrationResult RegisterFiducialsAndSurface(
    const std::vector<Eigen::Vector3d>& fiducials_moving,
    const std::vector<Eigen::Vector3d>& fiducials_fixed,
    const std::vector<Eigen::Vector3d>& surface_points_moving, const ClosestPointTree& surface,
    const CombinedRegistrationOptions& options) {
  if (!(options.fle_bound_mm > 0) || !std::isfinite(options.fle_bound_mm)) {
    throw RefusedInput("combined registration: the FLE bound must be a positive number of mm");
  }
  if (!(options.fiducial_weight >= 0) || !std::isfinite(options.fiducial_weight)) {
    throw RefusedInput("combined registration: the fiducial weight must be finite and >= 0");
  }
  CombinedRegistrationResult result;
  result.paired = RegisterPairedPoints(fiducials_moving, fiducials_fixed);

  IcpAnchors anchors;
  anchors.in_points_frame = fiducials_moving;
  anchors.in_surface_frame = fiducials_fixed;
  anchors.weight = options.fiducial_weight;
  result.icp = RegisterPointsToSurface(surface_points_moving, surface,
                                       result.paired.moving_to_fixed, options.icp, anchors);
  result.moving_to_fixed = result.icp.points_to_surface;

  std::string moved_too_far;
  for (size_t i = 0; i < fiducials_moving.size(); ++i) {
    const double movement = (result.moving_to_fixed * fiducials_moving[i] -
                             result.paired.moving_to_fixed * fiducials_moving[i])
                                .norm();
    result.fiducial_movement_mm.push_back(movement);
    result.max_fiducial_movement_mm = std::max(result.max_fiducial_movement_mm, movement);
    if (movement > options.fle_bound_mm) {
      moved_too_far += (moved_too_far.empty() ? "" : ", ") + std::to_string(i + 1) + " (" +
                       FormatShortest(std::round(movement * 100) / 100) + " mm)";
    }
  }
  result.fiducials_within_bound = moved_too_far.empty();
  result.accepted = result.icp.converged && result.fiducials_within_bound;

  if (!result.icp.converged) {
    result.message = std::string("surface refinement failed: ") + ToString(result.icp.stop) +
                     (result.icp.message.empty() ? "" : " (" + result.icp.message + ")");
  } else if (!result.fiducials_within_bound) {
    result.message = "the surface pulls the registration away from the fiducials: fiducial " +
                     moved_too_far + " moved more than " + FormatShortest(options.fle_bound_mm) +
                     " mm from the paired-point registration";
  } else {
    result.message = "fiducials and surface agree: largest fiducial movement " +
                     FormatShortest(std::round(result.max_fiducial_movement_mm * 100) / 100) +
                     " mm; " + result.icp.message;
  }
  return result;
}

}  // namespace ostnav::registration
