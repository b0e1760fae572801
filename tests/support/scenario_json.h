#pragma once
// Scenario JSON pieces for tests that write simulator scenarios (tests/support/): a vector as
// "[x, y, z]" at full precision and a pose as the scenario's
// {"translation_mm": [...], "rotation_vector_deg": [...]}; and a whole room with its server
// config.
#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <filesystem>
#include <string>

namespace ostnav::test {

std::string Json3(const Eigen::Vector3d& v);
std::string JsonPose(const Rigid3& pose);

// The stylus room of the live programs' tests: `dir`/scenario.json, a simulated Vega at 60 Hz
// (noise seed `seed`) with the Reference (8700339.rom) static at `reference_to_tracker` and the
// Stylus (8700340.rom) moved by `stylus_motion` (a scenario motion object); and `dir`/config.json,
// an ostnav-server serving them (its simulator on a free TCP port) with the shared secret
// `secret`, `dir`/calibrations/StylusTipToStylus.json in force, publishing StylusToTracker,
// ReferenceToTracker and StylusTipToReference. `rom_dir` holds the .rom files (ending in '/').
void WriteStylusRoom(const std::filesystem::path& dir, const std::string& rom_dir,
                     const Rigid3& reference_to_tracker, const std::string& stylus_motion, int seed,
                     const std::string& secret);

}  // namespace ostnav::test
