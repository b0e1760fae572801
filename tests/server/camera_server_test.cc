// The tracking server on a camera-only device set: a camera device (made by MakeDevice from the
// config) reads rendered frames from an image folder; ReferenceToCamA is published OK and matches
// the rendered truth, goes MISSING while a hand covers the view, and comes back when the plate
// is visible again. A camera that is not there leaves the server running, MISSING, saying why.

#include "server/tracking_server.h"

#include "camera_test_support.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "server/devices/camera/camera_intrinsics.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <unistd.h>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPlate = R"({"body": "Reference", "family": "tag36h11", "tags": [
    {"id": 20, "size_mm": 40, "translation_mm": [-35, -35, 0]},
    {"id": 21, "size_mm": 40, "translation_mm": [-35, 35, 0]},
    {"id": 22, "size_mm": 40, "translation_mm": [35, -35, 0]},
    {"id": 23, "size_mm": 40, "translation_mm": [35, 35, 0]}]})";

class CameraServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetLogLevel(LogLevel::kError);
    static std::atomic<int> counter{0};
    folder_ = fs::temp_directory_path() / ("ostnav_camera_server_" + std::to_string(getpid()) +
                                           "_" + std::to_string(counter++));
    fs::create_directories(folder_ / "frames");
    std::ofstream(folder_ / "CamA-intrinsics.json")
        << FormatCameraIntrinsics(camera_test::IntrinsicsOf(camera_test::TestCamera()));
    std::ofstream(folder_ / "reference-tags.json") << kPlate;
  }
  void TearDown() override {
    fs::remove_all(folder_);
    SetLogLevel(LogLevel::kInfo);
  }

  DeviceSetConfig Config(const std::string& source, const std::string& roi) {
    const std::string json = R"({"devices": [{"name": "CamA", "type": "camera", "camera": {
        "intrinsics": "CamA-intrinsics.json", "camera_frame": "CamA",
        "bodies": ["reference-tags.json"], "source": )" +
                             source + R"(, "roi": )" + roi + R"(}}],
        "publish": ["ReferenceToCamA", "CamAToReference"]})";
    return ParseDeviceSetConfig(json, folder_ / "cameras.json");
  }

  fs::path folder_;
};

struct Collected {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<PublishedFrame> frames;
};

TEST_F(CameraServerTest, ReferenceToCamAFollowsTheRenderedTruthGoesMissingWhenCoveredAndComesBack) {
  // Frames 0-5 visible, 6-10 covered by a hand, 11-19 visible again.
  const Rigid3 truth = camera_test::TiltedPose(560, 25, 70, {15, -10, 0});
  sim::TagRenderer renderer(camera_test::TestCamera());
  sim::SimTagBody body;
  body.name = "Reference";
  const TagLayout layout = ParseTagLayout(kPlate, folder_ / "reference-tags.json");
  for (const TagPlacement& tag : layout.tags)
    body.tags.push_back({tag.id, tag.size_mm, tag.tag_to_body});
  body.body_to_camera = truth;
  constexpr int kFrames = 20;
  for (int k = 0; k < kFrames; ++k) {
    sim::RenderOptions options;
    options.seed = 70 + k;
    if (k >= 6 && k <= 10) options.occluders.push_back({0, 0, 640, 480, 0.3});
    const sim::RenderedFrame frame = renderer.Render({body}, options);
    const cv::Mat image(frame.image.height, frame.image.width, CV_8UC1,
                        const_cast<std::uint8_t*>(frame.image.pixels.data()));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    ASSERT_TRUE(cv::imwrite((folder_ / "frames" / name).string(), image));
  }

  TrackingServer server(Config(R"({"type": "folder", "folder": "frames", "rate_hz": 10})",
                               R"({"full_frame_every": 3})"));
  ASSERT_EQ(server.devices().size(), 1u);
  Collected collected;
  FrameBus::Subscription subscription = server.bus().Subscribe([&](const PublishedFrame& frame) {
    std::lock_guard<std::mutex> lock(collected.mutex);
    collected.frames.push_back(frame);
    collected.changed.notify_all();
  });
  server.Start();
  // Every frame of the folder, then the device's last word (all MISSING when the folder ends).
  {
    std::unique_lock<std::mutex> lock(collected.mutex);
    const bool done = collected.changed.wait_for(lock, std::chrono::seconds(30), [&] {
      int camera_frames = 0;
      for (const PublishedFrame& f : collected.frames) camera_frames += f.trigger == "CamA";
      return camera_frames >= kFrames + 1;
    });
    ASSERT_TRUE(done) << "the camera frames did not all arrive";
  }
  const std::string health = server.Health();
  server.Stop();

  std::vector<PoseStatus> runs;  // the statuses of the camera's frames, repeats collapsed
  int ok_frames = 0;
  std::lock_guard<std::mutex> lock(collected.mutex);
  for (const PublishedFrame& frame : collected.frames) {
    if (frame.trigger != "CamA") continue;
    const PublishedTransform* pose = frame.Find("ReferenceToCamA");
    const PublishedTransform* inverse = frame.Find("CamAToReference");
    ASSERT_NE(pose, nullptr);
    ASSERT_NE(inverse, nullptr);
    EXPECT_EQ(pose->pose.status, inverse->pose.status);
    if (runs.empty() || runs.back() != pose->pose.status) runs.push_back(pose->pose.status);
    if (!pose->pose.ok()) continue;
    ++ok_frames;
    EXPECT_LT(camera_test::TranslationError(pose->pose.transform, truth), 1.0);
    EXPECT_LT(camera_test::RotationErrorDeg(pose->pose.transform, truth), 0.5);
    EXPECT_LT(camera_test::TranslationError(inverse->pose.transform.inverse(), truth), 1.0);
  }
  const std::vector<PoseStatus> expected = {PoseStatus::kOk, PoseStatus::kMissing, PoseStatus::kOk,
                                            PoseStatus::kMissing};
  EXPECT_EQ(runs, expected);
  // Visible in 15 frames; after the hand the plate is found by the next full-frame search
  // (every 3 frames), so at most two visible frames pass unseen.
  EXPECT_GE(ok_frames, 13);
  EXPECT_LE(ok_frames, 15);
  EXPECT_NE(health.find("CamA"), std::string::npos) << health;
}

TEST_F(CameraServerTest, ACameraThatIsNotThereLeavesTheServerRunningMissingAndSayingWhy) {
  SetLogLevel(LogLevel::kOff);
  TrackingServerOptions options;
  options.devices.camera_reconnect.first_delay_s = 0.01;
  options.devices.camera_reconnect.max_delay_s = 0.05;
  TrackingServer server(Config(R"({"type": "v4l2", "device": "/dev/video9"})", "{}"), options);
  Collected collected;
  FrameBus::Subscription subscription = server.bus().Subscribe([&](const PublishedFrame& frame) {
    std::lock_guard<std::mutex> lock(collected.mutex);
    collected.frames.push_back(frame);
    collected.changed.notify_all();
  });
  server.Start();
  {
    std::unique_lock<std::mutex> lock(collected.mutex);
    ASSERT_TRUE(collected.changed.wait_for(lock, std::chrono::seconds(10),
                                           [&] { return collected.frames.size() >= 3; }));
    for (const PublishedFrame& frame : collected.frames) {
      EXPECT_EQ(frame.trigger, "watchdog");
      EXPECT_EQ(frame.Find("ReferenceToCamA")->pose.status, PoseStatus::kMissing);
    }
  }
  std::string health;
  for (int i = 0; i < 100; ++i) {
    health = server.Health();
    if (health.find("cannot open /dev/video9") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_NE(health.find("cannot open /dev/video9: No such file or directory"), std::string::npos)
      << health;
  server.Stop();
}

TEST_F(CameraServerTest, UnreadableIntrinsicsStopTheServerWithTheFileNamed) {
  std::ofstream(folder_ / "CamA-intrinsics.json") << R"({"fx": 600})";
  try {
    TrackingServer server(Config(R"({"type": "v4l2"})", "{}"));
    FAIL() << "started";
  } catch (const TrackingServerError& e) {
    EXPECT_NE(std::string(e.what()).find("CamA-intrinsics.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("device \"CamA\""), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ostnav::server
