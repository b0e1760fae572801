#include "ndi/checked_pose.h"

#include <cmath>
#include <string>

namespace ostnav::ndi::detail {

Result<Rigid3> CheckedPose(const NdiPose& pose, std::string_view reply, int handle) {
  auto where = [&] { return std::string(reply) + ", handle " + std::to_string(handle); };
  for (const double value : pose) {
    if (!std::isfinite(value)) return Malformed(where() + ": a number is not finite");
  }
  const double norm =
      std::sqrt(pose[0] * pose[0] + pose[1] * pose[1] + pose[2] * pose[2] + pose[3] * pose[3]);
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    return Malformed(where() + ": quaternion norm " + std::to_string(norm) + " is not 1");
  }
  try {
    return FromNdi(pose);
  } catch (const GeometryError& e) {  // not expected after the checks above; kept total
    return Malformed(where() + ": " + e.what());
  }
}

}  // namespace ostnav::ndi::detail
