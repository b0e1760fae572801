#include "tests/support/scenario_json.h"

#include <Eigen/Geometry>

#include <sstream>

namespace ostnav::test {

std::string Json3(const Eigen::Vector3d& v) {
  std::ostringstream text;
  text.precision(17);
  text << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return text.str();
}

std::string JsonPose(const Rigid3& pose) {
  const Eigen::AngleAxisd angle_axis(pose.linear());
  std::string text = "{\"translation_mm\": ";
  text += Json3(pose.translation());
  text += ", \"rotation_vector_deg\": ";
  text += Json3(angle_axis.axis() * DegreesFromRadians(angle_axis.angle()));
  text += "}";
  return text;
}

}  // namespace ostnav::test
