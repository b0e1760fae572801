// A scenario camera streamed over OpenIGTLink (sim/camera_stream.h), read by a plain loopback
// client: IMAGE frames on the camera's time grid whose timestamps are the truth's exposure times,
// tag poses detected in them (the server's detector and IPPE, as a real client would) matching
// the truth, and clients that vanish or stop reading survived.
#include "sim/camera_stream.h"
#include "core/clock.h"
#include "core/sequence_file.h"
#include "core/tcp.h"
#include "igtl/connection.h"
#include "igtl/image_message.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/tag_detector.h"
#include "server/devices/camera/tag_pose.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

namespace ostnav::sim {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRateHz = 10;
constexpr double kTimeToleranceS = 2e-6;  // Unix seconds in a double: about 4e-7 s resolution

// A camera at the room origin looking along +z; a camera-only plate with one 40 mm tag sweeping
// 40 mm sideways (4 mm per frame) 500 mm in front of it, tilted 30 degrees.
std::string ScenarioText(int width, int height, double f) {
  std::string text = R"({
    "tracker": {"model": "vicra"},
    "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [0, 0, -900]}}},
      {"name": "Plate",
       "motion": {"type": "sweep",
                  "from": {"translation_mm": [-20, 0, 500], "rotation_vector_deg": [0, 30, 0]},
                  "to": {"translation_mm": [20, 0, 500], "rotation_vector_deg": [0, 30, 0]},
                  "period_s": 2}}
    ],
    "cameras": [{"name": "CamA", "pose": {"translation_mm": [0, 0, 0]},
                 "width": WIDTH, "height": HEIGHT, "fx": F, "fy": F, "cx": CX, "cy": CY,
                 "distortion": [-0.05, 0.02, 0, 0, 0], "rate_hz": 10, "igtl_port": 0}],
    "tag_bodies": [{"tool": "Plate", "layout": "plate-tags.json"}]
  })";
  auto replace = [&](const std::string& key, double value) {
    std::ostringstream number;
    number << value;
    text.replace(text.find(key), key.size(), number.str());
  };
  replace("WIDTH", width);
  replace("HEIGHT", height);
  replace("F", f);
  replace("F", f);
  replace("CX", (width - 1) / 2.0);
  replace("CY", (height - 1) / 2.0);
  return text;
}

class CameraStreamTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ostnav_camera_stream_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "plate-tags.json")
        << R"({"body": "Plate", "tags": [{"id": 7, "size_mm": 40, "translation_mm": [0, 0, 0],
                                          "rotation_deg": [0, 0, 0]}]})";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::shared_ptr<const Scenario> Load(int width, int height, double f) const {
    return std::make_shared<const Scenario>(
        ParseScenario(ScenarioText(width, height, f), dir_ / "scenario.json"));
  }

  fs::path dir_;
};

// Receives up to `count` IMAGE messages within `deadline_s` (bounded either way).
std::vector<igtl::Message> ReceiveImages(igtl::Connection& connection, std::size_t count,
                                         double deadline_s) {
  std::vector<igtl::Message> images;
  const double end = NowSeconds() + deadline_s;
  while (images.size() < count && NowSeconds() < end) {
    if (auto message = connection.Receive(0.2)) {
      if (message->type == igtl::kImageType) images.push_back(std::move(*message));
    }
  }
  return images;
}

// Frames k apart on the camera's grid: the time difference is a whole number of periods.
bool OnTheGrid(double a_s, double b_s) {
  const double periods = (b_s - a_s) * kRateHz;
  return periods > 0.5 && std::abs(periods - std::round(periods)) * (1 / kRateHz) < 1e-5;
}

double RotationDegrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180 / kPi;
}

TEST_F(CameraStreamTest, FramesComeOnTheGridAtTheTruthsTimesWithTheTruthsTagPoses) {
  const auto scenario = Load(1280, 720, 1000);
  const fs::path truth_path = dir_ / "truth-CamA.igs.mha";
  CameraStreamOptions options;
  options.port = 0;
  options.truth_path = truth_path;
  const double start_s = NowSeconds();
  CameraStream stream(scenario, 0, start_s, options);
  igtl::Connection connection = igtl::Connection::Connect("127.0.0.1", stream.port(), 2.0);
  const std::vector<igtl::Message> images = ReceiveImages(connection, 8, 20.0);
  stream.Stop();
  ASSERT_GE(images.size(), 8u) << "frames rendered " << stream.frames_rendered();

  const Sequence truth = ReadSequenceFile(truth_path);
  ASSERT_EQ(truth.frames.size(), static_cast<std::size_t>(stream.frames_rendered()));
  server::CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 1000;
  intrinsics.cx = 639.5;
  intrinsics.cy = 359.5;
  intrinsics.distortion = {-0.05, 0.02, 0, 0, 0};
  server::TagDetector detector;
  double previous_unix_s = 0;
  double worst_mm = 0, worst_deg = 0;
  for (const igtl::Message& message : images) {
    EXPECT_EQ(message.device_name, "CamA");
    const igtl::GreyImage image = igtl::ReadImageMessage(message);
    ASSERT_EQ(image.width, 1280);
    ASSERT_EQ(image.height, 720);
    const double unix_s = FromIgtlTimestamp(message.timestamp);
    if (previous_unix_s > 0) {
      EXPECT_TRUE(OnTheGrid(previous_unix_s, unix_s));
    }
    previous_unix_s = unix_s;

    // The truth frame exposed at this instant, on the scenario clock the stream was given.
    const auto frame = std::find_if(truth.frames.begin(), truth.frames.end(), [&](const auto& f) {
      return std::abs(std::stod(f.fields.at(0).value) - unix_s) < kTimeToleranceS;
    });
    ASSERT_NE(frame, truth.frames.end()) << "no truth frame at " << unix_s;
    EXPECT_NEAR(ProcessSecondsFromUnixSeconds(unix_s) - start_s, frame->timestamp_s,
                kTimeToleranceS);
    EXPECT_NEAR(frame->timestamp_s * kRateHz, static_cast<double>(*frame->frame_number), 1e-6);
    const std::optional<Rigid3> plate_to_camera =
        truth.OkTransform(static_cast<std::size_t>(frame - truth.frames.begin()), "PlateToCamA");
    ASSERT_TRUE(plate_to_camera.has_value());

    const std::vector<server::TagDetection> tags =
        detector.Detect({image.pixels.data(), image.width, image.height, image.width});
    ASSERT_EQ(tags.size(), 1u);
    EXPECT_EQ(tags[0].id, 7);
    const std::vector<Eigen::Vector2d> ideal = server::UndistortPixels(
        intrinsics,
        std::vector<Eigen::Vector2d>(tags[0].corners_px.begin(), tags[0].corners_px.end()));
    const server::TagPose pose =
        server::EstimateTagPose({ideal[0], ideal[1], ideal[2], ideal[3]}, 40, intrinsics);
    const double error_mm =
        (pose.best.tag_to_camera.translation() - plate_to_camera->translation()).norm();
    const double error_deg =
        RotationDegrees(pose.best.tag_to_camera.linear(), plate_to_camera->linear());
    worst_mm = std::max(worst_mm, error_mm);
    worst_deg = std::max(worst_deg, error_deg);
  }
  // Issue 6: under 1 mm at 500 mm for a 40 mm tag (80 px here); and under a degree.
  EXPECT_LT(worst_mm, 1.0);
  EXPECT_LT(worst_deg, 1.0);
  std::cout << "worst of " << images.size() << " frames: " << worst_mm << " mm, " << worst_deg
            << " deg; render " << stream.mean_render_ms() << " ms per frame\n";
}

TEST_F(CameraStreamTest, AVanishedClientIsDroppedAndAClientThatStopsReadingStallsNoOne) {
  const auto scenario = Load(640, 480, 600);
  CameraStreamOptions options;
  options.port = 0;
  CameraStream stream(scenario, 0, NowSeconds(), options);
  {
    igtl::Connection vanishing = igtl::Connection::Connect("127.0.0.1", stream.port(), 2.0);
    ASSERT_EQ(ReceiveImages(vanishing, 1, 10.0).size(), 1u);
  }  // closed here
  // Connected and never read: its socket fills up and its sender blocks.
  const std::unique_ptr<FdStream> stuck = TcpConnect("127.0.0.1", stream.port(), 2.0);
  igtl::Connection reader = igtl::Connection::Connect("127.0.0.1", stream.port(), 2.0);
  std::vector<igtl::Message> images;
  const double end = NowSeconds() + 30.0;
  while ((images.size() < 20 || stream.clients_dropped() < 1) && NowSeconds() < end) {
    for (igtl::Message& m : ReceiveImages(reader, 1, 1.0)) images.push_back(std::move(m));
  }
  EXPECT_GE(stream.clients_dropped(), 1);
  ASSERT_GE(images.size(), 20u);  // 20 frames of 300 kB: the stuck client's buffers are full
  for (std::size_t i = 1; i < images.size(); ++i) {
    EXPECT_TRUE(OnTheGrid(FromIgtlTimestamp(images[i - 1].timestamp),
                          FromIgtlTimestamp(images[i].timestamp)));
  }
  EXPECT_EQ(stream.clients_accepted(), 3);
  stream.Stop();  // returns although one client never read
}

TEST_F(CameraStreamTest, APortInUseIsAClearError) {
  const auto scenario = Load(640, 480, 600);
  TcpListener taken(0);
  CameraStreamOptions options;
  options.port = taken.port();
  try {
    CameraStream stream(scenario, 0, NowSeconds(), options);
    FAIL() << "bound a port that is in use";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(taken.port())), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ostnav::sim
