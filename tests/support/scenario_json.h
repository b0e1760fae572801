#pragma once
// Scenario JSON pieces for tests that write simulator scenarios (tests/support/): a vector as
// "[x, y, z]" at full precision and a pose as the scenario's
// {"translation_mm": [...], "rotation_vector_deg": [...]}.
#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <string>

namespace ostnav::test {

std::string Json3(const Eigen::Vector3d& v);
std::string JsonPose(const Rigid3& pose);

}  // namespace ostnav::test
