// The camera as a Device: its thread takes rendered frames from a source and delivers
// ReferenceToCamera with status, time and covariance; an occluded body goes MISSING; Stop ends
// with every body MISSING.

#include "server/devices/camera/camera_device.h"
#include "camera_test_support.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>

namespace ostnav {
namespace {

TagLayout Plate() {
  TagLayout layout;
  layout.body = "Reference";
  int id = 20;
  for (double x : {-35.0, 35.0})
    for (double y : {-35.0, 35.0}) {
      TagPlacement tag;
      tag.id = id++;
      tag.size_mm = 40;
      tag.tag_to_body.translation() = Eigen::Vector3d(x, y, 0);
      layout.tags.push_back(tag);
    }
  return layout;
}

// Renders `frames` frames of the plate at a fixed pose; from `occluded_from` on, a hand covers
// the whole image.
class RenderedSource : public server::CameraFrameSource {
 public:
  RenderedSource(const TagLayout& layout, Rigid3 truth, int frames, int occluded_from)
      : renderer_(camera_test::TestCamera()), frames_(frames), occluded_from_(occluded_from) {
    body_.name = layout.body;
    for (const auto& tag : layout.tags)
      body_.tags.push_back({tag.id, tag.size_mm, tag.tag_to_body});
    body_.body_to_camera = truth;
  }
  std::optional<server::CameraImage> Next() override {
    if (index_ >= frames_) return std::nullopt;
    sim::RenderOptions options;
    options.seed = 500 + index_;
    if (index_ >= occluded_from_) options.occluders.push_back({0, 0, 640, 480, 0.3});
    const sim::RenderedFrame frame = renderer_.Render({body_}, options);
    server::CameraImage image;
    image.width = frame.image.width;
    image.height = frame.image.height;
    image.pixels = frame.image.pixels;
    image.timestamp_s = 0.033 * index_;
    ++index_;
    return image;
  }
  bool Finished() const override { return index_ >= frames_; }

 private:
  sim::TagRenderer renderer_;
  sim::SimTagBody body_;
  int frames_, occluded_from_, index_ = 0;
};

TEST(CameraDevice, ThePosesValidityWindowIsTwoPeriodsAndAnAllowanceUnlessConfigured) {
  const Rigid3 truth = camera_test::TiltedPose(550, 30, 60);
  server::CameraDeviceOptions options;
  options.intrinsics = camera_test::IntrinsicsOf(camera_test::TestCamera());
  options.bodies = {Plate()};
  options.frame_rate_hz = 20;
  {
    server::CameraDevice device(options,
                                std::make_unique<RenderedSource>(options.bodies[0], truth, 1, 1));
    EXPECT_NEAR(device.LiveTransforms()[0].validity_window_s, 2.0 / 20 + 0.05, 1e-12);
  }
  options.validity_s = 0.4;
  server::CameraDevice device(options,
                              std::make_unique<RenderedSource>(options.bodies[0], truth, 1, 1));
  EXPECT_DOUBLE_EQ(device.LiveTransforms()[0].validity_window_s, 0.4);
}

TEST(CameraDevice, DeliversBodyPosesWithCovarianceThenMissingWhenOccludedAndOnStop) {
  const Rigid3 truth = camera_test::TiltedPose(550, 30, 60);
  server::CameraDeviceOptions options;
  options.name = "cam0";
  options.intrinsics = camera_test::IntrinsicsOf(camera_test::TestCamera());
  options.bodies = {Plate()};
  server::CameraDevice device(options,
                              std::make_unique<RenderedSource>(options.bodies[0], truth, 5, 3));
  ASSERT_EQ(device.LiveTransforms().size(), 1u);
  EXPECT_EQ(device.LiveTransforms()[0].name, "ReferenceToCamera");

  std::mutex mutex;
  std::condition_variable changed;
  std::vector<server::DeviceFrame> frames;
  device.Start([&](const server::DeviceFrame& frame) {
    std::lock_guard lock(mutex);
    frames.push_back(frame);
    changed.notify_all();
  });
  {
    std::unique_lock lock(mutex);
    ASSERT_TRUE(
        changed.wait_for(lock, std::chrono::seconds(30), [&] { return frames.size() >= 5; }));
  }
  device.Stop();
  ASSERT_EQ(frames.size(), 6u);  // five frames and the last word
  for (int k = 0; k < 3; ++k) {
    const auto& sample = frames[k].samples.at(0);
    EXPECT_EQ(sample.transform_name, "ReferenceToCamera");
    ASSERT_TRUE(sample.pose.ok()) << "frame " << k;
    EXPECT_LT(camera_test::TranslationError(sample.pose.transform, truth), 1.0);
    ASSERT_TRUE(sample.pose.covariance.has_value());
    EXPECT_GT((*sample.pose.covariance)(5, 5), 0.0);
    EXPECT_DOUBLE_EQ(sample.pose.timestamp_s, 0.033 * k);
  }
  EXPECT_EQ(frames[3].samples.at(0).pose.status, PoseStatus::kMissing);
  EXPECT_EQ(frames[4].samples.at(0).pose.status, PoseStatus::kMissing);
  EXPECT_EQ(frames[5].samples.at(0).pose.status, PoseStatus::kMissing);
  EXPECT_NE(device.Health().find("5 frames"), std::string::npos) << device.Health();
}

// An accepted camera calibration takes effect between frames: poses through a wrong focal
// length are off in depth, through the new one on the truth.
TEST(CameraDevice, NewIntrinsicsAreInForceFromTheNextFrame) {
  const Rigid3 truth = camera_test::TiltedPose(550, 30, 60);
  const server::CameraIntrinsics right = camera_test::IntrinsicsOf(camera_test::TestCamera());
  server::CameraIntrinsics wrong = right;
  wrong.fx *= 1.05;
  wrong.fy *= 1.05;
  server::CameraDeviceOptions options;
  options.name = "cam0";
  options.intrinsics = wrong;
  options.bodies = {Plate()};
  RenderedSource source(options.bodies[0], truth, 3, 3);
  server::CameraDevice device(options,
                              std::make_unique<RenderedSource>(options.bodies[0], truth, 0, 0));
  const server::DeviceFrame before = device.Process(*source.Next());
  ASSERT_TRUE(before.samples.at(0).pose.ok());
  // 5 % too long a focal length puts the plate about 5 % (27 mm) too far.
  EXPECT_GT(camera_test::TranslationError(before.samples[0].pose.transform, truth), 15.0);
  EXPECT_DOUBLE_EQ(device.intrinsics().fx, wrong.fx);

  device.UseIntrinsics(right);
  EXPECT_DOUBLE_EQ(device.intrinsics().fx, wrong.fx);  // not before the next frame
  const server::DeviceFrame after = device.Process(*source.Next());
  ASSERT_TRUE(after.samples.at(0).pose.ok());
  EXPECT_LT(camera_test::TranslationError(after.samples[0].pose.transform, truth), 1.0);
  EXPECT_DOUBLE_EQ(device.intrinsics().fx, right.fx);

  // Intrinsics for another image size: never a pose through them.
  server::CameraIntrinsics other_size = right;
  other_size.width = 1280;
  other_size.height = 720;
  device.UseIntrinsics(other_size);
  EXPECT_EQ(device.Process(*source.Next()).samples.at(0).pose.status, PoseStatus::kInvalid);
}

}  // namespace
}  // namespace ostnav
