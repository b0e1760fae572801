// Live transforms predicted to the display time: a constant-velocity motion is extrapolated
// exactly, and a prediction past the transform's maximum age is MISSING.

#include "hmd_client/display_prediction.h"

#include <gtest/gtest.h>

namespace ostnav::hmd {
namespace {

constexpr const char* kScene = R"({
  "eyes": { "width": 64, "height": 64,
            "intrinsics": { "fx": 60, "fy": 60, "cx": 31.5, "cy": 31.5 } },
  "transforms": { "live": [ { "name": "HMDToTracker", "max_age_s": 0.1 } ] }
})";

TEST(DisplayPredictionTest, ConstantVelocityReachesTheDisplayTimeAndGoesStaleAfterTheMaximumAge) {
  const SceneConfig config = ParseSceneConfig(kScene, "/tmp/scene.json");
  TransformRepository display;
  DisplayPrediction prediction(config, PosePredictorOptions::Method::kConstantVelocity, display);
  for (int i = 0; i <= 5; ++i) {
    TimedPose sample;
    sample.status = PoseStatus::kOk;
    sample.timestamp_s = 1.0 + 0.01 * i;
    sample.transform = Rigid3(Eigen::Translation3d(100.0 * 0.01 * i, 0, -400));  // 100 mm/s
    prediction.AddSample("HMDToTracker", sample);
  }
  prediction.PublishAt(1.07);  // 20 ms after the newest sample
  const TransformResult ahead = display.Get("HMD", "Tracker", 1.07);
  ASSERT_TRUE(ahead.ok()) << ahead.reason;
  EXPECT_NEAR(ahead.pose.transform.translation().x(), 7.0, 1e-6);
  prediction.PublishAt(1.2);  // 150 ms after the newest sample, past its 100 ms maximum age
  EXPECT_EQ(display.Get("HMD", "Tracker", 1.2).pose.status, PoseStatus::kMissing);
}

}  // namespace
}  // namespace ostnav::hmd
