// The scene file's prediction and display sections: read as written, defaults when absent, and
// a wrong value refused with the file, the field and the reason.

#include "hmd_client/scene_config.h"
#include "core/config_reader.h"

#include <gtest/gtest.h>

#include <string>

namespace ostnav::hmd {
namespace {

std::string Scene(const std::string& extra) {
  return R"({ "eyes": { "width": 64, "height": 48,
                        "intrinsics": { "fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5 } },
              "transforms": {} )" +
         extra + "}";
}

TEST(SceneConfigTest, PredictionAndDisplayModeAreRead) {
  const SceneConfig config =
      ParseSceneConfig(Scene(R"(, "prediction": { "method": "kalman", "display_latency_s": 0.011 },
                 "display": { "mode": "window_per_eye", "monitor": 1, "right_monitor": 2 })"),
                       "/tmp/scene.json");
  EXPECT_EQ(config.prediction.method, PosePredictorOptions::Method::kKalman);
  EXPECT_DOUBLE_EQ(config.prediction.display_latency_s, 0.011);
  EXPECT_EQ(config.display.mode, DisplayMode::kWindowPerEye);
  EXPECT_EQ(config.display.monitor, 1);
  EXPECT_EQ(config.display.right_monitor, 2);
  const SceneConfig off =
      ParseSceneConfig(Scene(R"(, "prediction": { "method": "off" })"), "/tmp/scene.json");
  EXPECT_EQ(off.prediction.method, PosePredictorOptions::Method::kOff);
  const SceneConfig defaults = ParseSceneConfig(Scene(""), "/tmp/scene.json");
  EXPECT_EQ(defaults.prediction.method, PosePredictorOptions::Method::kConstantVelocity);
  EXPECT_DOUBLE_EQ(defaults.prediction.display_latency_s, 0.02);
  EXPECT_EQ(defaults.display.mode, DisplayMode::kSideBySide);
}

TEST(SceneConfigTest, WrongPredictionOrModeIsRefusedWithTheField) {
  for (const std::string& bad : {std::string(R"(, "prediction": { "method": "magic" })"),
                                 std::string(R"(, "prediction": { "display_latency_s": 2 })"),
                                 std::string(R"(, "display": { "mode": "anaglyph" })")}) {
    try {
      ParseSceneConfig(Scene(bad), "/tmp/scene.json");
      FAIL() << bad;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("/tmp/scene.json"), std::string::npos) << what;
      EXPECT_TRUE(what.find("method") != std::string::npos ||
                  what.find("display_latency_s") != std::string::npos ||
                  what.find("mode") != std::string::npos)
          << what;
    }
  }
}

}  // namespace
}  // namespace ostnav::hmd
