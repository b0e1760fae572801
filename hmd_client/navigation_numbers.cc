#include "hmd_client/navigation_numbers.h"

#include <algorithm>
#include <cmath>

namespace ostnav::hmd {

NavigationNumbers ComputeNavigationNumbers(const Rigid3& tip_to_image,
                                           const Eigen::Vector3d& entry_in_image,
                                           const Eigen::Vector3d& target_in_image) {
  const Eigen::Vector3d tip = tip_to_image.translation();
  const Eigen::Vector3d forward = tip_to_image.linear().col(2);  // +Z of the tip frame
  const Eigen::Vector3d plan = (target_in_image - entry_in_image).normalized();
  NavigationNumbers numbers;
  numbers.tip_to_target_mm = (target_in_image - tip).norm();
  // atan2 of |a x b| and a.b stays accurate near 0 and 180 degrees, unlike acos.
  numbers.angle_to_trajectory_deg =
      DegreesFromRadians(std::atan2(forward.cross(plan).norm(), forward.dot(plan)));
  numbers.tip_to_trajectory_line_mm = (tip - entry_in_image).cross(plan).norm();
  return numbers;
}

}  // namespace ostnav::hmd
