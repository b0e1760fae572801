// The phased motion of a scripted session (sim/motion.h MakePhases, the scenario's "phases"):
// each phase runs its own motion on its own clock, one after another, and the last goes on;
// the demo's session (configs/sim/demo-session.json) reads and stays in the Vicra's volume.
#include "core/config_reader.h"
#include "sim/motion.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace ostnav::sim {
namespace {

Rigid3 At(const Eigen::Vector3d& translation) {
  Rigid3 pose = Rigid3::Identity();
  pose.translation() = translation;
  return pose;
}

TEST(MotionPhases, EachPhaseOnItsOwnClockAndTheLastGoesOn) {
  std::vector<MotionPhase> phases;
  phases.push_back({2.0, MakeStatic(At({1, 0, 0}))});
  // One way from (0,0,0) to (10,0,0) in 1 s (a sweep's half period), starting at its own t = 0.
  phases.push_back({1.0, MakeSweep(At({0, 0, 0}), At({10, 0, 0}), 2.0)});
  phases.push_back({0.5, MakeSweep(At({0, 5, 0}), At({0, 15, 0}), 4.0)});
  const std::unique_ptr<Motion> motion = MakePhases(std::move(phases));
  EXPECT_NEAR(motion->ToolToTracker(0.0).translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(motion->ToolToTracker(1.999).translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(motion->ToolToTracker(2.0).translation().x(), 0.0, 1e-12);  // the sweep's start
  EXPECT_NEAR(motion->ToolToTracker(2.5).translation().x(), 5.0, 1e-9);   // halfway
  EXPECT_NEAR(motion->ToolToTracker(3.0).translation().y(), 5.0, 1e-12);  // the last one's start
  // Past its duration the last phase goes on with its own motion (at its t = 2: the far end).
  EXPECT_NEAR(motion->ToolToTracker(5.0).translation().y(), 15.0, 1e-9);
}

TEST(MotionPhases, RefusesNoPhasesAndPhasesWithoutDuration) {
  EXPECT_THROW(MakePhases({}), std::invalid_argument);
  std::vector<MotionPhase> zero;
  zero.push_back({0.0, MakeStatic(Rigid3::Identity())});
  EXPECT_THROW(MakePhases(std::move(zero)), std::invalid_argument);
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "phases.json";
  try {
    ParseScenario(R"({"tracker": {"model": "vicra"}, "tools": [{"name": "Stylus",
        "rom": "8700340.rom", "motion": {"type": "phases", "phases": [
          {"duration_s": 1, "motion": {"type": "static", "pose": {"translation_mm": [0, 0, -900]}}},
          {"duration_s": 1, "motion": {"type": "statik"}}]}}]})",
                  file);
    FAIL() << "an unknown motion type inside a phase was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("phases[1].motion.type"), std::string::npos) << e.what();
  }
}

// The demo's scripted session: both tools wholly in the volume at every instant of it (a marker
// outside ends a hands-free landmark).
TEST(MotionPhases, TheDemoSessionStaysInTheVicrasVolume) {
  const Scenario scenario =
      LoadScenario(std::string(OSTNAV_SOURCE_DIR) + "/configs/sim/demo-session.json");
  ASSERT_EQ(scenario.tools.size(), 2u);
  for (std::size_t i = 0; i < scenario.tools.size(); ++i) {
    for (double t = 0; t < 50; t += 0.01) {
      std::vector<Eigen::Vector3d> markers;
      for (const Eigen::Vector3d& marker : scenario.tools[i].geometry.markers_mm) {
        markers.push_back(scenario.ToolToTracker(i, t) * marker);
      }
      ASSERT_EQ(ClassifyMarkers(scenario.tracker.volume, markers,
                                scenario.tools[i].geometry.minimum_markers),
                VolumeState::kInside)
          << scenario.tools[i].name << " at " << t << " s";
    }
  }
}

}  // namespace
}  // namespace ostnav::sim
