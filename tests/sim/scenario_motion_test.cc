// Every motion type a scenario can name, read from JSON and checked against what it must do,
// including one that replays a real PLUS recording.
#include "sim/scenario.h"

#include "core/config_reader.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace ostnav::sim {
namespace {

Scenario Parse(const std::string& tools) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ostnav_motion_test";
  std::filesystem::create_directories(dir);
  return ParseScenario(R"({"tracker": {"model": "spectra"}, "tools": [)" + tools + "]}",
                       dir / "scenario.json");
}

TEST(ScenarioMotions, RecordedReplaysAPlusFileFromItsFirstOkFrame) {
  const std::string file =
      std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/Prostate10_tracker.igs.mha";
  const Scenario s = Parse(R"({"name": "Probe", "rom": "8700339.rom", "motion":
      {"type": "recorded", "file": ")" +
                           file + R"(", "transform": "ToolToTracker"}})");
  // Frame 0 (t = 1.0 s in the file) is scenario time 0; frame 1 (t = 1.5 s) is 0.5 s later.
  EXPECT_NEAR(s.ToolToTracker(0, 0.0).translation().x(), 229.828, 1e-9);
  EXPECT_NEAR(s.ToolToTracker(0, 0.5).translation().x(), 230.051, 1e-9);
  EXPECT_NEAR(s.ToolToTracker(0, 0.25).translation().x(), 0.5 * (229.828 + 230.051), 1e-9);
  // A transform the file does not have is named in the error.
  try {
    Parse(R"({"name": "Probe", "rom": "8700339.rom", "motion":
        {"type": "recorded", "file": ")" +
          file + R"(", "transform": "StylusToTracker"}})");
    FAIL() << "a missing transform was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("StylusToTracker"), std::string::npos) << e.what();
  }
}

TEST(ScenarioMotions, TouchPointsPutTheTipOnEachPoint) {
  const Scenario s = Parse(R"({"name": "Stylus", "rom": "8700340.rom", "motion":
      {"type": "touch_points", "points_mm": [[0, 0, -1200], [40, 10, -1250]],
       "tip_mm": [0, 0, -160], "pose": {"translation_mm": [0, 0, 0], "rotation_vector_deg": [0, 180, 0]},
       "move_s": 1, "dwell_s": 2}})");
  const Eigen::Vector3d tip(0, 0, -160);
  EXPECT_LT((s.ToolToTracker(0, 2.0) * tip - Eigen::Vector3d(0, 0, -1200)).norm(), 1e-9);
  EXPECT_LT((s.ToolToTracker(0, 5.0) * tip - Eigen::Vector3d(40, 10, -1250)).norm(), 1e-9);
}

TEST(ScenarioMotions, SweepHeadLikeAndSpinAreRead) {
  const Scenario s = Parse(R"(
      {"name": "A", "rom": "8700339.rom", "motion": {"type": "sweep",
       "from": {"translation_mm": [0, 0, -1000]}, "to": {"translation_mm": [100, 0, -1000]},
       "period_s": 4}},
      {"name": "B", "rom": "8700340.rom", "motion": {"type": "head_like",
       "pose": {"translation_mm": [0, 0, -1100]}, "amplitude_mm": 5, "amplitude_deg": 2}},
      {"name": "C", "rom": "8700449.rom", "motion": {"type": "spin",
       "pose": {"translation_mm": [0, 50, -1100]}, "tip_mm": [0, 0, -150], "shaft": [0, 0, 1],
       "spin_deg": 45, "period_s": 2}})");
  ASSERT_EQ(s.tools.size(), 3u);
  // The sweep is at its far end half a period in.
  EXPECT_NEAR(s.ToolToTracker(0, 2.0).translation().x(), 100, 1e-9);
  EXPECT_NEAR(s.ToolToTracker(0, 0.0).translation().x(), 0, 1e-9);
  // Head-like motion stays near its base pose.
  EXPECT_LT((s.ToolToTracker(1, 3.7).translation() - Eigen::Vector3d(0, 0, -1100)).norm(), 40);
  // The spin keeps the tip where it is.
  const Eigen::Vector3d tip(0, 0, -150);
  EXPECT_LT((s.ToolToTracker(2, 0.3) * tip - s.ToolToTracker(2, 0.0) * tip).norm(), 1e-9);
}

}  // namespace
}  // namespace ostnav::sim
