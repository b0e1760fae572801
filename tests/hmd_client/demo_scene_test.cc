// The demo scene (configs/demo-scene.json, models from models/) with the poses the demo server
// streams (configs/demo.json runs the simulator's default scenario): the phantom's skin and bone,
// the plan and the stylus are all in view of both eyes, and each shows on the display.

#include "hmd_client/live_transforms.h"
#include "hmd_client/scene_frame.h"
#include "hmd_client/scene_meshes.h"
#include "hmd_client/stereo_renderer.h"
#include "registration/triangle_mesh.h"
#include "sim/scenario.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <iostream>

namespace ostnav::hmd {
namespace {

const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);  // configs/calibrations/StylusTipToStylus

struct Demo {
  SceneConfig config = LoadSceneConfig(std::string(OSTNAV_SOURCE_DIR) + "/configs/demo-scene.json");
  EyePair eyes = EyesFromConfig(config.eyes);
  TransformRepository repository;
  Rigid3 reference_to_tracker;
  Rigid3 tip_to_reference;

  Demo() {
    const sim::Scenario scenario = sim::DefaultScenario();
    reference_to_tracker = scenario.ToolToTracker(0, 0.0);
    Rigid3 tip_to_stylus = Rigid3::Identity();
    tip_to_stylus.translation() = kTipInStylus;
    tip_to_reference =
        reference_to_tracker.inverse() * scenario.ToolToTracker(1, 0.0) * tip_to_stylus;
    PrepareRepository(config, repository);
    for (const auto& [name, pose] : {std::pair{"ReferenceToTracker", reference_to_tracker},
                                     std::pair{"StylusTipToReference", tip_to_reference}}) {
      TimedPose sample;
      sample.transform = pose;
      sample.timestamp_s = 1.0;
      sample.status = PoseStatus::kOk;
      repository.UpdateLive(name, sample);
    }
  }

  Rigid3 ImageToHmd() const { return repository.Get("Image", "HMD", 1.0).pose.transform; }
};

cv::Mat Render(const Demo& demo, const SceneConfig& config) {
  StereoRenderer renderer(config.eyes.width, config.eyes.height);
  SceneFrameBuilder builder(config, UploadSceneMeshes(config, renderer));
  const SceneFrame frame = builder.Build(demo.repository, 1.0);
  EXPECT_EQ(frame.scene, Visibility::kNormal);
  if (config.instrument) {
    EXPECT_EQ(frame.instrument, Visibility::kNormal);
  }
  EXPECT_TRUE(frame.list.banner.empty());
  renderer.Render(frame.list, demo.eyes);
  return renderer.ReadSideBySide();
}

// Pixels that differ between two renders, in one eye.
int Differing(const cv::Mat& a, const cv::Mat& b, int x0, int width) {
  int count = 0;
  for (int v = 0; v < a.rows; ++v) {
    for (int u = x0; u < x0 + width; ++u) {
      const cv::Vec3b p = a.at<cv::Vec3b>(v, u);
      const cv::Vec3b q = b.at<cv::Vec3b>(v, u);
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 30) ++count;
    }
  }
  return count;
}

TEST(DemoSceneTest, PhantomPlanAndStylusAreInViewOfBothEyesAndShow) {
  const auto window = testing::MakeHiddenWindow();
  Demo demo;
  const int width = demo.config.eyes.width;
  const int height = demo.config.eyes.height;
  const Rigid3 image_to_hmd = demo.ImageToHmd();
  const Rigid3 tip_to_hmd =
      image_to_hmd * demo.repository.Get("StylusTip", "Image", 1.0).pose.transform;

  // In view: every vertex of both models, the plan's ends and the stylus tip project inside
  // both eyes' displays.
  const auto inside = [&](const Eigen::Vector3d& in_hmd, const GlEyeMatrices& eye) {
    const auto p = ProjectWithSpaam(SpaamFromGl(eye), in_hmd);
    return p && p->in_front && p->pixel.x() >= 0 && p->pixel.y() >= 0 &&
           p->pixel.x() <= width - 1 && p->pixel.y() <= height - 1;
  };
  for (const ModelConfig& model : demo.config.models) {
    const registration::TriangleMesh mesh = registration::LoadTriangleMesh(*model.file);
    ASSERT_GT(mesh.triangles.size(), 1000u) << model.name;
    int outside = 0;
    for (const Eigen::Vector3d& v : mesh.vertices) {
      if (!inside(image_to_hmd * v, demo.eyes.left) || !inside(image_to_hmd * v, demo.eyes.right))
        ++outside;
    }
    EXPECT_EQ(outside, 0) << model.name;
  }
  const std::vector<Eigen::Vector3d> points = {image_to_hmd * demo.config.plan->entry_in_image,
                                               image_to_hmd * demo.config.plan->target_in_image,
                                               tip_to_hmd.translation()};
  for (const Eigen::Vector3d& p : points) {
    EXPECT_TRUE(inside(p, demo.eyes.left) && inside(p, demo.eyes.right)) << p.transpose();
  }

  // On the display: the stylus tip is yellow where it projects (nothing lies in front of it).
  const cv::Mat all = Render(demo, demo.config);
  for (const GlEyeMatrices* eye : {&demo.eyes.left, &demo.eyes.right}) {
    const int x0 = eye == &demo.eyes.left ? 0 : width;
    const Eigen::Vector2d tip =
        ProjectWithSpaam(SpaamFromGl(*eye), tip_to_hmd.translation())->pixel;
    const cv::Vec3b p = all.at<cv::Vec3b>(static_cast<int>(std::lround(tip.y())),
                                          x0 + static_cast<int>(std::lround(tip.x())));
    EXPECT_GT(p[2], 150);
    EXPECT_GT(p[1], 150);
    EXPECT_LT(p[0], 100);
  }
  // Each object changes the picture in both eyes: rendered without it, many pixels differ.
  const auto without = [&](const std::string& what) {
    SceneConfig config = demo.config;
    if (what == "plan") config.plan.reset();
    if (what == "stylus") config.instrument.reset();
    for (ModelConfig& model : config.models) {
      if (model.name == what) model.visible = false;
    }
    return Render(demo, config);
  };
  for (const std::string what : {"skin", "bone", "plan", "stylus"}) {
    const cv::Mat image = without(what);
    const int left = Differing(all, image, 0, width);
    const int right = Differing(all, image, width, width);
    std::cout << "measured: demo scene: " << what << " covers " << left << " px of the left eye, "
              << right << " px of the right\n";
    EXPECT_GT(left, 500) << what;
    EXPECT_GT(right, 500) << what;
  }
}

}  // namespace
}  // namespace ostnav::hmd
