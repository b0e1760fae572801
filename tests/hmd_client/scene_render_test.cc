// The scene through the real GL path: the B2 placement and the frame-chain placement render the
// same image, and tracking loss hides the affected objects in the very next frame with a banner.

#include "hmd_client/live_transforms.h"
#include "hmd_client/scene_frame.h"
#include "hmd_client/scene_meshes.h"
#include "hmd_client/snapshot.h"
#include "hmd_client/stereo_renderer.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

namespace ostnav::hmd {
namespace {

constexpr const char* kScene = R"({
  "eyes": { "width": 480, "height": 384,
            "intrinsics": { "fx": 520, "fy": 520, "cx": 239.5, "cy": 191.5 }, "ipd_mm": 64 },
  "transforms": {
    "live": [ { "name": "HMDToTracker", "max_age_s": 0.1 },
              { "name": "ReferenceToTracker", "max_age_s": 0.1 },
              { "name": "StylusTipToReference", "max_age_s": 0.1 } ],
    "static": [ { "name": "ImageToReference",
                  "matrix": [0, -1, 0, 5,  1, 0, 0, -7,  0, 0, 1, 20,  0, 0, 0, 1] } ]
  },
  "models": [ { "name": "skull", "shape": { "type": "sphere", "center": [0, 0, 0], "radius_mm": 40 },
                "colour": [0.2, 0.4, 1.0], "opacity": 0.7 },
              { "name": "block", "shape": { "type": "box", "center": [0, -60, 0], "size_mm": [30, 20, 40] },
                "colour": [0.0, 1.0, 0.0] } ],
  "plan": { "entry": [30, 30, 60], "target": [0, 0, 0], "colour": [0, 1, 1], "target_colour": [1, 0, 1] },
  "instrument": { "tip_frame": "StylusTip", "length_mm": 100, "radius_mm": 2, "colour": [1, 1, 0] }
})";

TimedPose Pose(const Rigid3& transform, double t, PoseStatus status = PoseStatus::kOk) {
  TimedPose pose;
  pose.transform = transform;
  pose.timestamp_s = t;
  pose.status = status;
  return pose;
}

// The eyes look along the tracker's -z at the patient, 500 mm away.
Rigid3 HmdToTracker(double head_turn) {
  return FromRotationVector(Eigen::Vector3d(3.14159265358979, 0, 0),
                            Eigen::Vector3d(-40, -60, -400)) *
         FromRotationVector(Eigen::Vector3d(0.02 * head_turn, 0.05 * head_turn, 0),
                            Eigen::Vector3d(5 * head_turn, 0, 0));
}

Rigid3 ReferenceToTracker(double patient_move) {
  return FromRotationVector(Eigen::Vector3d(0.1 * patient_move, 0.05, 0.2 * patient_move),
                            Eigen::Vector3d(-40 + 8 * patient_move, -60, -900));
}

// The stylus tip 30 mm from the target along the plan's entry side, pointing at it.
Rigid3 TipToImage() {
  const Eigen::Vector3d entry(30, 30, 60);
  const Eigen::Vector3d forward = -entry.normalized();
  const Eigen::Quaterniond q =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), forward);
  Rigid3 tip = Rigid3::Identity();
  tip.linear() = q.toRotationMatrix();
  tip.translation() = -30.0 * forward;
  return tip;
}

struct Scene {
  SceneConfig config;
  TransformRepository repository;
  std::unique_ptr<SceneFrameBuilder> builder;

  Scene(StereoRenderer& renderer, Placement placement) {
    config = ParseSceneConfig(kScene, "/tmp/scene.json");
    config.placement = placement;
    PrepareRepository(config, repository);
    builder = std::make_unique<SceneFrameBuilder>(config, UploadSceneMeshes(config, renderer));
  }
  void Feed(double t, double head, double patient, PoseStatus stylus = PoseStatus::kOk) {
    repository.UpdateLive("HMDToTracker", Pose(HmdToTracker(head), t));
    repository.UpdateLive("ReferenceToTracker", Pose(ReferenceToTracker(patient), t));
    repository.UpdateLive("StylusTipToReference",
                          Pose(config.statics[0].transform * TipToImage(), t, stylus));
  }
};

cv::Mat Render(StereoRenderer& renderer, const DrawList& list, const EyePair& eyes) {
  renderer.Render(list, eyes);
  return renderer.ReadSideBySide();
}

// Pixels of the instrument's colour (bright yellow): red and green high, blue low.
int YellowPixels(const cv::Mat& bgr) {
  int count = 0;
  for (int v = 0; v < bgr.rows; ++v) {
    for (int u = 0; u < bgr.cols; ++u) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
      if (p[2] > 120 && p[1] > 120 && p[0] < 60) ++count;
    }
  }
  return count;
}

// Pixels of the banner's red within rows [0, rows) of columns [u0, u1).
int BannerRedPixels(const cv::Mat& bgr, int u0, int u1, int rows) {
  int count = 0;
  for (int v = 0; v < rows; ++v) {
    for (int u = u0; u < u1; ++u) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
      if (p[2] > 150 && p[1] < 60 && p[0] < 60) ++count;
    }
  }
  return count;
}

TEST(SceneRenderTest, B2PlacementRendersTheSameImageAsTheFrameChain) {
  const auto window = testing::MakeHiddenWindow();
  SceneConfig probe = ParseSceneConfig(kScene, "/tmp/scene.json");
  const EyePair eyes = EyesFromConfig(probe.eyes);
  StereoRenderer renderer(probe.eyes.width, probe.eyes.height);
  Scene chain(renderer, Placement::kFrameChain);
  Scene b2(renderer, Placement::kB2);
  b2.Feed(1.0, 0, 0);
  ASSERT_TRUE(b2.builder->ImageToHmd(b2.repository, 1.0).ok());  // S1's "before" (A1, A3, B1)
  chain.Feed(2.0, 1.0, 1.0);                                     // head and patient moved
  b2.Feed(2.0, 1.0, 1.0);
  const cv::Mat by_chain = Render(renderer, chain.builder->Build(chain.repository, 2.0).list, eyes);
  const cv::Mat by_b2 = Render(renderer, b2.builder->Build(b2.repository, 2.0).list, eyes);
  WriteSnapshot(by_b2, probe.eyes.width, std::string(OSTNAV_BINARY_DIR) + "/scene_render_test");

  ASSERT_GT(cv::countNonZero(by_chain.reshape(1)), 5000) << "the scene must be in view";
  cv::Mat difference;
  cv::absdiff(by_chain, by_b2, difference);
  double max_difference = 0;
  cv::minMaxLoc(difference.reshape(1), nullptr, &max_difference);
  const int differing = cv::countNonZero(difference.reshape(1) > 8);
  std::printf("B2 vs frame chain: %d channel values differ by more than 8, max difference %.0f\n",
              differing, max_difference);
  // The two compositions differ only by floating-point rounding: at most a few edge pixels.
  EXPECT_LE(differing, 20);
}

TEST(SceneRenderTest, MissingStylusDisappearsInTheNextFrameAndTheBannerShows) {
  const auto window = testing::MakeHiddenWindow();
  SceneConfig probe = ParseSceneConfig(kScene, "/tmp/scene.json");
  const EyePair eyes = EyesFromConfig(probe.eyes);
  const int w = probe.eyes.width;
  StereoRenderer renderer(w, probe.eyes.height);
  Scene scene(renderer, Placement::kFrameChain);

  scene.Feed(1.0, 0, 0);
  const cv::Mat tracked = Render(renderer, scene.builder->Build(scene.repository, 1.0).list, eyes);
  EXPECT_GT(YellowPixels(tracked(cv::Rect(0, 0, w, tracked.rows))), 100);
  EXPECT_GT(YellowPixels(tracked(cv::Rect(w, 0, w, tracked.rows))), 100);
  EXPECT_EQ(BannerRedPixels(tracked, 0, 2 * w, 20), 0);

  scene.Feed(1.02, 0, 0, PoseStatus::kMissing);  // the next sample says: stylus not seen
  const SceneFrame lost_frame = scene.builder->Build(scene.repository, 1.02);
  const cv::Mat lost = Render(renderer, lost_frame.list, eyes);
  WriteSnapshot(lost, w, std::string(OSTNAV_BINARY_DIR) + "/scene_render_test_lost");
  EXPECT_EQ(YellowPixels(lost), 0);
  // The banner is a red band across the top of both eyes.
  EXPECT_GT(BannerRedPixels(lost, 0, w, 20), w * 10);
  EXPECT_GT(BannerRedPixels(lost, w, 2 * w, 20), w * 10);
  // The anatomy is still there (the patient and the head are tracked).
  EXPECT_GT(cv::countNonZero(lost(cv::Rect(0, 80, w, 200)).reshape(1)), 1000);
}

TEST(SceneRenderTest, StaleHeadPoseHidesEverythingInTheNextFrame) {
  const auto window = testing::MakeHiddenWindow();
  SceneConfig probe = ParseSceneConfig(kScene, "/tmp/scene.json");
  const EyePair eyes = EyesFromConfig(probe.eyes);
  const int w = probe.eyes.width;
  const int h = probe.eyes.height;
  StereoRenderer renderer(w, h);
  Scene scene(renderer, Placement::kFrameChain);
  scene.Feed(1.0, 0, 0);
  // 0.15 s later only the patient and the stylus were updated: the HMD pose is stale (0.1 s).
  scene.repository.UpdateLive("ReferenceToTracker", Pose(ReferenceToTracker(0), 1.15));
  const SceneFrame frame = scene.builder->Build(scene.repository, 1.15);
  ASSERT_TRUE(frame.list.items.empty());
  const cv::Mat image = Render(renderer, frame.list, eyes);
  WriteSnapshot(image, w, std::string(OSTNAV_BINARY_DIR) + "/scene_render_test_stale");
  EXPECT_GT(BannerRedPixels(image, 0, w, 20), w * 10);
  // Below the banner and the numbers nothing is drawn: black, see-through.
  EXPECT_EQ(cv::countNonZero(image(cv::Rect(0, 150, 2 * w, h - 150)).reshape(1)), 0);
}

}  // namespace
}  // namespace ostnav::hmd
