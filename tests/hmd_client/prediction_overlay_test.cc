// Latency compensation through HmdApp's frame path (hmd_client/frame_pipeline.h): a head moving
// as the simulator moves one (sim/motion.h head-like, 20 mm and 10 degrees RMS), tracked at
// 60 Hz with pose noise (0.1 mm, 0.03 degrees per axis), drawn at 90 Hz, each sample reaching the
// client 5 ms after its measurement and each frame reaching the display 15 ms after it starts (a
// pipeline delay of at least 20 ms). The overlay error is where a target is drawn against where the
// true head pose at the moment of display projects it, with prediction off, constant velocity and
// Kalman.

#include "hmd_client/frame_pipeline.h"
#include "hmd_client/scene_meshes.h"
#include "hmd_client/stereo_renderer.h"
#include "sim/motion.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

namespace ostnav::hmd {
namespace {

constexpr const char* kScene = R"({
  "eyes": { "width": 320, "height": 256,
            "intrinsics": { "fx": 350, "fy": 350, "cx": 159.5, "cy": 127.5 }, "ipd_mm": 64 },
  "transforms": {
    "live": [ { "name": "HMDToTracker", "max_age_s": 0.25 } ],
    "static": [ { "name": "ImageToReference",
                  "matrix": [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1] },
                { "name": "ReferenceToTracker",
                  "matrix": [1, 0, 0, -40,  0, 1, 0, -60,  0, 0, 1, -900,  0, 0, 0, 1] } ]
  },
  "models": [ { "name": "target", "shape": { "type": "sphere", "center": [0, 0, 0], "radius_mm": 8 },
                "colour": [1.0, 0.0, 1.0] } ],
  "uncertainty": { "show": false }
})";

constexpr double kTrackerRateHz = 60;
constexpr double kDisplayRateHz = 90;  // so the frames drift against the tracker's
constexpr double kTransportDelayS = 0.005;
constexpr double kDisplayLatencyS = 0.015;
const Eigen::Vector3d kTargetInTracker(-40, -60, -900);

struct OverlayErrors {
  std::vector<double> px;
  std::vector<double> mm;  // the pixel error at the target's depth
  double mean_age_ms = 0;
  double Mean(const std::vector<double>& v) const {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  }
  double Percentile95(std::vector<double> v) const {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(0.95 * static_cast<double>(v.size() - 1))];
  }
};

class PredictionOverlayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    window_ = testing::MakeHiddenWindow();
    config_ = ParseSceneConfig(kScene, "/tmp/prediction-scene.json");
    config_.prediction.display_latency_s = kDisplayLatencyS;
    renderer_ = std::make_unique<StereoRenderer>(config_.eyes.width, config_.eyes.height);
    ids_ = UploadSceneMeshes(config_, *renderer_);
    eyes_ = EyesFromConfig(config_.eyes);
  }

  // Runs 10 s of frames at 90 Hz. Every 30th frame
  // (when the target is well inside the display) is also rendered, and the target's rendered
  // centroid checked against the drawn position. ASSERTs need a void function: the result goes into
  // `errors`.
  void Run(PosePredictorOptions::Method method, OverlayErrors& errors) {
    SceneConfig config = config_;
    config.prediction.method = method;
    FramePipeline pipeline(config, ids_);
    // Base: 450 mm above the target, looking down at it (HMD z along the tracker's -z).
    const Rigid3 base = FromRotationVector(Eigen::Vector3d(3.14159265358979, 0, 0),
                                           Eigen::Vector3d(-40, -60, -450));
    const std::unique_ptr<sim::Motion> head = sim::MakeHeadLike(base, 20.0, 10.0, 3);
    std::mt19937 rng(11);
    std::normal_distribution<double> translation_noise(0.0, 0.1);  // mm per axis
    std::normal_distribution<double> angle_noise(0.0, 0.0005);     // rad per axis (0.03 deg)
    const SpaamMatrix left = SpaamFromGl(eyes_.left);
    int next_sample = 0;
    int rendered = 0;
    for (int f = 0; f < 900; ++f) {
      const double frame_start_s = 2.0 + f / kDisplayRateHz;
      // Every measurement that has reached the client by now.
      while ((next_sample / kTrackerRateHz) + kTransportDelayS <= frame_start_s) {
        const double t = next_sample / kTrackerRateHz;
        TimedPose sample;
        sample.timestamp_s = t;
        sample.status = PoseStatus::kOk;
        const Eigen::Vector3d dr(angle_noise(rng), angle_noise(rng), angle_noise(rng));
        const Eigen::Vector3d dt(translation_noise(rng), translation_noise(rng),
                                 translation_noise(rng));
        sample.transform = head->ToolToTracker(t) * FromRotationVector(dr, dt);
        pipeline.AddSample("HMDToTracker", sample);
        ++next_sample;
      }
      const FramePipelineFrame frame = pipeline.Build(frame_start_s);
      if (f < 45) continue;  // the predictors settle
      EXPECT_NEAR(frame.display_time_s, frame_start_s + kDisplayLatencyS, 1e-12);
      EXPECT_NE(frame.scene.list.hud.find("pose age"), std::string::npos);
      EXPECT_TRUE(frame.pose_age_s && *frame.pose_age_s >= 0.020 - 1e-9 &&
                  *frame.pose_age_s <= 0.020 + 1.0 / kTrackerRateHz + 1e-9)
          << frame.scene.list.hud;
      EXPECT_EQ(frame.scene.scene, Visibility::kNormal);
      ASSERT_EQ(frame.scene.list.items.size(), 1u);
      const Eigen::Vector3d drawn_in_hmd =
          frame.scene.list.items[0].object_to_hmd * Eigen::Vector3d::Zero();
      const Eigen::Vector3d true_in_hmd =
          head->ToolToTracker(frame.display_time_s).inverse() * kTargetInTracker;
      const auto drawn = ProjectWithSpaam(left, drawn_in_hmd);
      const auto truth = ProjectWithSpaam(left, true_in_hmd);
      ASSERT_TRUE(drawn && truth && drawn->in_front && truth->in_front);
      const double error_px = (drawn->pixel - truth->pixel).norm();
      errors.px.push_back(error_px);
      errors.mm.push_back(error_px * true_in_hmd.z() / config.eyes.intrinsics.fx);
      const bool well_inside = drawn->pixel.minCoeff() > 25 &&
                               drawn->pixel.x() < config.eyes.width - 25 &&
                               drawn->pixel.y() < config.eyes.height - 25;
      if (f % 30 == 0 && well_inside) {
        // What the renderer draws is what the pipeline placed: the GL path adds no error.
        renderer_->Render(frame.scene.list, eyes_);
        const cv::Mat image = renderer_->ReadSideBySide();
        const cv::Mat left_eye = image(cv::Rect(0, 0, config.eyes.width, config.eyes.height));
        // The magenta target only (not the HUD text's anti-aliased edges), intensity-weighted,
        // within 25 px of where it should be.
        double sum = 0, su = 0, sv = 0;
        for (int v = 0; v < left_eye.rows; ++v) {
          for (int u = 0; u < left_eye.cols; ++u) {
            const cv::Vec3b p = left_eye.at<cv::Vec3b>(v, u);
            if (p[1] > 10 || p[0] < 20 || p[2] < 20) continue;
            if ((Eigen::Vector2d(u, v) - drawn->pixel).norm() > 25) continue;
            sum += p[2];
            su += p[2] * u;
            sv += p[2] * v;
          }
        }
        ASSERT_GT(sum, 0);
        EXPECT_LT((Eigen::Vector2d(su / sum, sv / sum) - drawn->pixel).norm(), 0.5);
        ++rendered;
      }
    }
    EXPECT_GE(rendered, 10);
    errors.mean_age_ms = 1000.0 * pipeline.pose_age().mean_s;
  }

  std::unique_ptr<GlWindow> window_;
  SceneConfig config_;
  std::unique_ptr<StereoRenderer> renderer_;
  SceneMeshIds ids_;
  EyePair eyes_;
};

TEST_F(PredictionOverlayTest, PredictionReducesTheOverlayErrorOfAMovingHead) {
  OverlayErrors off, velocity, kalman;
  Run(PosePredictorOptions::Method::kOff, off);
  Run(PosePredictorOptions::Method::kConstantVelocity, velocity);
  Run(PosePredictorOptions::Method::kKalman, kalman);
  ASSERT_FALSE(HasFatalFailure());
  for (const auto& [name, e] : {std::pair{"off", &off}, std::pair{"constant velocity", &velocity},
                                std::pair{"Kalman", &kalman}}) {
    std::cout << "measured: prediction " << name << ": overlay error mean " << e->Mean(e->px)
              << " px (" << e->Mean(e->mm) << " mm at the target), 95th percentile "
              << e->Percentile95(e->px) << " px (" << e->Percentile95(e->mm)
              << " mm); pose age at display " << e->mean_age_ms << " ms mean\n";
  }
  std::cout << "measured: constant velocity reduces the mean overlay error by "
            << 100.0 * (1.0 - velocity.Mean(velocity.px) / off.Mean(off.px)) << " %, Kalman by "
            << 100.0 * (1.0 - kalman.Mean(kalman.px) / off.Mean(off.px)) << " %\n";
  // The head moves tens of degrees per second: without prediction the overlay trails by pixels.
  EXPECT_GT(off.Mean(off.px), 1.5);
  EXPECT_LT(velocity.Mean(velocity.px), 0.6 * off.Mean(off.px));
  EXPECT_LT(kalman.Mean(kalman.px), 0.6 * off.Mean(off.px));
  EXPECT_LT(velocity.Percentile95(velocity.px), off.Percentile95(off.px));
  EXPECT_LT(kalman.Percentile95(kalman.px), off.Percentile95(off.px));
}

}  // namespace
}  // namespace ostnav::hmd
