#pragma once
// Combined point + surface registration (seed system S1, step 6): paired fiducials first, then
// ICP on points collected on the anatomy, with the fiducials kept in the problem so that the
// surface may refine the registration but not drag it away from the fiducials.
//
// Frames: "moving" is where the points were measured (the patient reference frame, with the
// tracked stylus), "fixed" is the image, where the fiducials were located and the surface model
// lives. The result is MovingToFixed (e.g. ReferenceToImage).
//
//  1. RegisterPairedPoints(fiducials) gives fiducials_to_fixed, the paired-point estimate.
//  2. ICP from there, each iteration also fitting every fiducial pair as a point-to-point term of
//     weight `fiducial_weight` (a surface point weighs at most 1).
//  3. Check: the final registration maps every measured fiducial within `fle_bound_mm` of where
//     the paired-point registration mapped it. A fiducial moved farther means the surface and the
//     fiducials disagree (the reference moved between the two collections, skin shift, a wrong
//     model): the result says so and which fiducials, it is not silently accepted.

#include "core/rigid_transform.h"
#include "registration/closest_point.h"
#include "registration/icp.h"
#include "registration/paired_point.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::registration {

struct CombinedRegistrationOptions {
  IcpOptions icp;
  double fiducial_weight = 10;  // per fiducial pair, relative to one surface point
  double fle_bound_mm = 1.0;    // largest accepted fiducial movement; about 2x the FLE RMS
};

struct CombinedRegistrationResult {
  Rigid3 moving_to_fixed = Rigid3::Identity();  // the combined registration
  PairedPointResult paired;                     // the fiducials alone
  IcpResult icp;                                // the surface refinement (with fiducial terms)

  // |moving_to_fixed * fiducial_i - paired.moving_to_fixed * fiducial_i|, per fiducial.
  std::vector<double> fiducial_movement_mm;
  double max_fiducial_movement_mm = 0;
  bool fiducials_within_bound = false;
  // True when the ICP converged and every fiducial stayed within the bound.
  bool accepted = false;
  std::string message;  // what was found, naming any fiducial that moved too far
};

// Throws RefusedInput for what RegisterPairedPoints or RegisterPointsToSurface refuse, or a
// non-positive FLE bound or negative fiducial weight.
CombinedRegistrationResult RegisterFiducialsAndSurface(
    const std::vector<Eigen::Vector3d>& fiducials_moving,
    const std::vector<Eigen::Vector3d>& fiducials_fixed,
    const std::vector<Eigen::Vector3d>& surface_points_moving, const ClosestPointTree& surface,
    const CombinedRegistrationOptions& options = {});

}  // namespace ostnav::registration
