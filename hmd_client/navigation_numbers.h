#pragma once
// The numbers the surgeon reads while navigating, all in the image frame (mm, degrees at the
// edge): how far the instrument tip is from the planned target, and how far the instrument's
// axis is tilted from the planned trajectory.

#include "core/rigid_transform.h"

#include <Eigen/Core>

namespace ostnav::hmd {

struct NavigationNumbers {
  double tip_to_target_mm = 0;
  double angle_to_trajectory_deg = 0;    // 0 when the instrument points along entry -> target
  double tip_to_trajectory_line_mm = 0;  // perpendicular distance from the tip to the plan's line
};

// `tip_to_image` is the instrument's tip frame (origin at the tip, +Z forward out of the tip) in
// the image frame. Entry and target must differ.
NavigationNumbers ComputeNavigationNumbers(const Rigid3& tip_to_image,
                                           const Eigen::Vector3d& entry_in_image,
                                           const Eigen::Vector3d& target_in_image);

}  // namespace ostnav::hmd
