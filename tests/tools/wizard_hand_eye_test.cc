// `ostnav-calibrate live hand-eye` driven by script against a real ostnav-server on the virtual
// operating room: the simulated Vicra and one rendered 1280x720 camera (CamA, tag36h11 frames
// streamed over OpenIGTLink IMAGE) that the server starts itself from a scenario written here.
// The Reference carries markers and tags; the server's camera device knows the tags as their own
// body, "ReferenceTags" (the demo's reference layout under another name), so it streams
// ReferenceTagsToCamA beside the tracker's ReferenceToTracker. The Reference moves head-like
// (20 mm and 8 degrees RMS). Accepted: the saved CamAToTracker is compared with the scenario's
// camera pose and ReferenceTagsToReference with its tags_to_tool; rejected (--no): no file.
// Free ports everywhere (other tests run at the same time).
#include "core/rigid_transform.h"
#include "core/tcp.h"
#include "core/transform_repository.h"
#include "tests/support/live_processes.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

const std::string kRoms = std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/";
const std::string kConfigs = std::string(OSTNAV_SOURCE_DIR) + "/configs/";
const char* kSecret = "hand-eye wizard test secret";

// The truth, as the scenario below states it: CamA's pose in the room (the tracker's frame) and
// the tags' layout frame in the Reference's marker frame.
const Rigid3 kCamAToTracker = FromRotationVector(
    Eigen::Vector3d(-4.4025, 157.7258, 24.2179) * M_PI / 180, Eigen::Vector3d(-250, -200, -300));
const Rigid3 kTagsToReference =
    FromRotationVector(Eigen::Vector3d(0, 0, 0.05), Eigen::Vector3d(0, 4, -3));

using test::ReadFile;
using test::WriteFile;

int FreePort() {
  TcpListener probe(0);
  return probe.port();
}

Rigid3 ReadCalibration(const fs::path& file, const std::string& from, const std::string& to) {
  TransformRepository repository;
  repository.LoadStatic(file);
  const TransformResult result = repository.Get(from, to, 0.0);
  EXPECT_TRUE(result.ok()) << result.reason;
  return result.pose.transform;
}

double AngleDeg(const Rigid3& a, const Rigid3& b) {
  return RotationAngleBetween(a.linear(), b.linear()) * 180 / M_PI;
}

using Outcome = test::ProgramOutcome;

class LiveHandEyeWizard : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("ostnav_hand_eye_wizard_" + std::string(info->name()) +
                                        "_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "calibrations");
    WriteFile(dir_ / "secret.txt", std::string(kSecret) + "\n");
    fs::copy_file(kConfigs + "calibrations/CamA-intrinsics.json",
                  dir_ / "calibrations" / "CamA-intrinsics.json");
    // The demo's reference tags as a body of their own.
    std::string layout = ReadFile(kConfigs + "sim/demo-reference-tags.json");
    const std::string body = "\"body\": \"Reference\"";
    const std::size_t at = layout.find(body);
    ASSERT_NE(at, std::string::npos);
    layout.replace(at, body.size(), "\"body\": \"ReferenceTags\"");
    WriteFile(dir_ / "reference-tags.json", layout);
  }
  void TearDown() override {
    StopServer();
    fs::remove_all(dir_);
  }

  fs::path Path(const std::string& name) const { return dir_ / name; }

  void StartServer() {
    const Eigen::AngleAxisd tags(kTagsToReference.linear());
    const Eigen::Vector3d tags_rotation_deg = tags.axis() * tags.angle() * 180 / M_PI;
    std::ostringstream tags_pose;
    tags_pose.precision(17);
    tags_pose << "{\"translation_mm\": [" << kTagsToReference.translation().x() << ", "
              << kTagsToReference.translation().y() << ", " << kTagsToReference.translation().z()
              << "], \"rotation_vector_deg\": [" << tags_rotation_deg.x() << ", "
              << tags_rotation_deg.y() << ", " << tags_rotation_deg.z() << "]}";
    const int camera_port = FreePort();
    WriteFile(Path("scenario.json"), R"({
  "tracker": {"model": "vicra"},
  "seed": 5,
  "tools": [
    {"name": "Reference", "rom": ")" + kRoms +
                                         R"(8700339.rom",
     "motion": {"type": "head_like",
                "pose": {"translation_mm": [-40, -60, -900], "rotation_vector_deg": [0, -90, 0]},
                "amplitude_mm": 20, "amplitude_deg": 8, "seed": 3}}
  ],
  "cameras": [
    {"name": "CamA",
     "pose": {"translation_mm": [-250, -200, -300], "rotation_vector_deg": [-4.4025, 157.7258, 24.2179]},
     "width": 1280, "height": 720, "fx": 1000, "fy": 1000, "cx": 639.5, "cy": 359.5,
     "distortion": [-0.05, 0.02, 0, 0, 0], "rate_hz": 15, "igtl_port": )" +
                                         std::to_string(camera_port) + R"(,
     "blur_px": 0.8, "noise_grey": 2, "exposure": 1.0}
  ],
  "tag_bodies": [
    {"tool": "Reference", "layout": "reference-tags.json", "tags_to_tool": )" +
                                         tags_pose.str() + R"(}
  ]
})");
    WriteFile(Path("config.json"), R"({
  "server": {"bind_address": "127.0.0.1", "port": 18944, "control_secret": ")" +
                                       std::string(kSecret) + R"("},
  "devices": [
    {"name": "Tracker", "type": "ndi", "model": "vicra", "transport": "tcp",
     "tcp": {"host": "127.0.0.1", "port": )" +
                                       std::to_string(FreePort()) + R"(},
     "reply_format": "BX", "simulate": "scenario.json"},
    {"name": "CamA", "type": "camera",
     "camera": {"intrinsics": "calibrations/CamA-intrinsics.json", "camera_frame": "CamA",
                "bodies": ["reference-tags.json"],
                "source": {"type": "igtl", "host": "127.0.0.1", "port": )" +
                                       std::to_string(camera_port) + R"(, "device_name": "CamA"},
                "frame_rate_hz": 15,
                "detector": {"family": "tag36h11", "decimate": 2, "sigma": 0, "refine_edges": true},
                "pixel_noise_px": 0.25,
                "roi": {"enabled": true, "full_frame_every": 10, "margin_px": 40}}}
  ],
  "tools": [{"name": "Reference", "device": "Tracker", "rom": ")" +
                                       kRoms + R"(8700339.rom"}],
  "publish": ["ReferenceToTracker", "ReferenceTagsToCamA"],
  "log": {"level": "warning"}
})");
    // --port 0: a free port (never the fixed ones other tests use).
    ASSERT_TRUE(server_.Start(Path("config.json"), dir_, 30)) << server_.Log();
    port_ = server_.port();
  }

  void StopServer() { server_.Stop(); }

  Outcome Wizard(const std::string& arguments) const {
    return test::RunProgram(
        "ostnav-calibrate live hand-eye --server 127.0.0.1:" + std::to_string(port_) +
            " --secret-file " + Path("secret.txt").string() +
            " --timeout-s 150 --tracker ReferenceToTracker --camera ReferenceTagsToCamA " +
            arguments,
        Path("wizard"), 200);
  }

  fs::path dir_;
  test::ServerProcess server_;
  int port_ = 0;
};

// Accepted: CamAToTracker within 1.5 mm and 0.2 degree of the scenario's camera pose (what a
// technician would accept for a camera 0.65 m from the body; 40 pairs reach 0.14-0.95 mm and
// 0.03 degree on an idle or loaded machine, and 1.08-1.11 mm in 3 of about 20 runs at load 10-15,
// where the time alignment has more jitter to absorb), the tags on the Reference within 1 mm and
// 0.2 degree, both saved as version 1. The NDI driver stamps the Vicra's frames on arrival, about
// 21 ms after the measurement, the camera at exposure: the capture aligns the two in time (the
// wizard says by how much), which paired at the stamps left CamAToTracker 29.7 mm and 3.6 degrees
// off.
TEST_F(LiveHandEyeWizard, AcceptedSavesCameraToTrackerNearTheScenariosCamera) {
  StartServer();
  const Outcome o = Wizard("--poses 40 --accept-rotation-deg 1.0 --accept-translation-mm 4 --yes");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err << ReadFile(Path("server.err"));
  EXPECT_NE(o.out.find("Reference OK  ReferenceTags OK"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("] 40 of 40"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("per-pair residuals"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("time alignment: each camera pose paired with the tracker's"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("saved CamAToTracker version 1"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("saved ReferenceTagsToReference version 1"), std::string::npos) << o.out;

  const Rigid3 cam = ReadCalibration(Path("calibrations/CamAToTracker.json"), "CamA", "Tracker");
  const double cam_mm = (cam.translation() - kCamAToTracker.translation()).norm();
  const double cam_deg = AngleDeg(cam, kCamAToTracker);
  EXPECT_LT(cam_mm, 1.5) << cam.matrix() << "\n" << o.out;
  EXPECT_LT(cam_deg, 0.2) << o.out;
  const Rigid3 tags = ReadCalibration(Path("calibrations/ReferenceTagsToReference.json"),
                                      "ReferenceTags", "Reference");
  const double tags_mm = (tags.translation() - kTagsToReference.translation()).norm();
  const double tags_deg = AngleDeg(tags, kTagsToReference);
  EXPECT_LT(tags_mm, 1.0) << tags.matrix();
  EXPECT_LT(tags_deg, 0.2);
  std::cout << "[ measured ] hand-eye CamAToTracker error " << cam_mm << " mm, " << cam_deg
            << " deg; ReferenceTagsToReference error " << tags_mm << " mm, " << tags_deg
            << " deg\n";
}

// Rejected with --no: the result is shown, nothing is written.
TEST_F(LiveHandEyeWizard, RejectedWritesNothing) {
  StartServer();
  const Outcome o = Wizard("--poses 12 --accept-rotation-deg 5 --no");
  ASSERT_EQ(o.exit_code, 3) << o.out << o.err << ReadFile(Path("server.err"));
  EXPECT_NE(o.out.find("CamAToTracker: "), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("rejected: nothing is saved"), std::string::npos) << o.out;
  EXPECT_FALSE(fs::exists(Path("calibrations/CamAToTracker.json")));
  EXPECT_FALSE(fs::exists(Path("calibrations/ReferenceTagsToReference.json")));
}

}  // namespace
}  // namespace ostnav
