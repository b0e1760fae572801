// The live camera wizard (`ostnav-calibrate live camera`) driven by script, no human: a real
// ostnav-server process on the virtual operating room (it starts ostnav-sim itself), whose
// scenario has a camera-only "Board" tool carrying a chessboard that a technician's hand moves
// through the image and tilts (a recorded motion written here); the simulated camera streams the
// rendered board over OpenIGTLink IMAGE to the server's camera device, the server captures the
// views, and the wizard answers with --yes / --no. The saved intrinsics are checked against the
// scenario's camera; a rejected run must leave the old file byte-identical; a board the camera
// never sees must say so.
#include "calibration/camera_calibration.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/tcp.h"
#include "tests/support/live_processes.h"
#include "tests/support/scenario_json.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

const std::string kRoms = std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/";
const char* kSecret = "camera wizard test secret";
constexpr double kPi = 3.14159265358979323846;

// The scenario's camera (the truth): 640x480 with barrel distortion of about 10 px at the image
// corners; fx and fy differ a little so a swap would show.
constexpr double kFx = 600, kFy = 604, kCx = 322.5, kCy = 236.0;
const std::vector<double> kDistortion = {-0.12, 0.08, 0.0, 0.0, 0.0};
// What the server's intrinsics file says before the wizard runs (a rough guess).
const char* kOldIntrinsics = R"({"fx": 560.0, "fy": 560.0, "cx": 320.0, "cy": 240.0,
 "distortion": [], "rms_px": 0.0, "per_image_px": [], "width": 640, "height": 480}
)";
// The board: 9x6 inner corners of 25 mm; its tool's origin at the board's centre.
const char* kBoard = "chessboard:9x6:25";
const Eigen::Vector3d kBoardCentreInBoard(100.0, 62.5, 0.0);

using test::ReadFile;
using test::WriteFile;

using test::Json3;
using test::JsonPose;

// BoardToRoom (the camera is at the room's origin, looking along +z) with the board's centre at
// (x, y, z) mm, tilted by (about_x, about_y) degrees. The board's z axis points away from the
// camera, so its printed side faces it.
Rigid3 BoardPose(double x, double y, double z, double about_x_deg, double about_y_deg) {
  const Eigen::Vector3d rotation(about_x_deg * kPi / 180, about_y_deg * kPi / 180, 0);
  return FromRotationVector(rotation, Eigen::Vector3d(x, y, z));
}

// A technician's hand: the board moved from station to station (0.35 s, eased) and held still
// at each (0.25 s), after a first hold while the server and the wizard start. The stations visit
// the 3x3 image regions and eight tilts of 25 to 30 degrees, at two distances.
void WriteBoardPath(const fs::path& path, double first_hold_s) {
  std::vector<Rigid3> stations;
  const double xs[3] = {-85, 0, 85}, ys[3] = {-55, 0, 55};
  const double tilts[8][2] = {{30, 0},  {0, 30},   {-30, 0},  {0, -30},
                              {25, 25}, {-25, 25}, {25, -25}, {-25, -25}};
  stations.push_back(BoardPose(0, 0, 500, 0, 0));
  for (int i = 0; i < 24; ++i) {
    const int cell = (i * 4) % 9;  // 0 4 8 3 7 2 6 1 5 ...: every region, far apart in turn
    stations.push_back(BoardPose(xs[cell % 3], ys[cell / 3], i % 2 == 0 ? 520 : 440,
                                 tilts[i % 8][0], tilts[i % 8][1]));
  }
  constexpr double kStep = 0.02, kMoveS = 0.35, kHoldS = 0.25;
  Sequence sequence;
  double t = 0;
  auto add = [&](const Rigid3& pose) {
    SequenceFrame frame;
    frame.timestamp_s = t;
    frame.frame_number = static_cast<std::int64_t>(sequence.frames.size());
    frame.transforms.push_back({"BoardToTracker", pose.matrix(), PoseStatus::kOk});
    sequence.frames.push_back(std::move(frame));
    t += kStep;
  };
  for (double s = 0; s < first_hold_s; s += kStep) add(stations.front());
  for (std::size_t i = 1; i < stations.size(); ++i) {
    for (double s = 0; s < kMoveS; s += kStep) {
      const double f = s / kMoveS;
      const double eased = f * f * (3 - 2 * f);
      // Rotation by slerp and translation linearly (as sim/motion.h's Interpolate).
      const Eigen::Quaterniond a(stations[i - 1].linear()), b(stations[i].linear());
      Rigid3 pose = Rigid3::Identity();
      pose.linear() = a.slerp(eased, b).toRotationMatrix();
      pose.translation() =
          (1 - eased) * stations[i - 1].translation() + eased * stations[i].translation();
      add(pose);
    }
    for (double s = 0; s < kHoldS; s += kStep) add(stations[i]);
  }
  WriteSequenceFile(path, sequence);
}

using Outcome = test::ProgramOutcome;

// A scratch folder with a scenario (a Vega with a static reference, the camera, the board), a
// device set (the simulated Vega and the camera fed by the simulator's IMAGE stream), the old
// intrinsics file and a secret; ostnav-server runs on it as a child process.
class CameraWizard : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_camera_wizard_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "calibrations");
    WriteFile(dir_ / "secret.txt", std::string(kSecret) + "\n");
    WriteFile(IntrinsicsFile(), kOldIntrinsics);
  }
  void TearDown() override {
    StopServer();
    fs::remove_all(dir_);
  }

  fs::path Path(const std::string& name) const { return dir_ / name; }
  fs::path IntrinsicsFile() const { return dir_ / "calibrations" / "CamA-intrinsics.json"; }

  // Starts ostnav-server; `board_facing` false turns the board's back to the camera (never seen).
  void StartServer(bool board_facing) {
    WriteBoardPath(Path("board-path.igs.mha"), 3.0);
    int sim_port = 0, camera_port = 0;
    {
      TcpListener probe_sim(0), probe_camera(0);  // free ports for the simulator
      sim_port = probe_sim.port();
      camera_port = probe_camera.port();
    }
    // The board's frame in its tool's: centred, and turned half round about y when it must not
    // face the camera.
    Rigid3 board_to_tool = Rigid3::Identity();
    board_to_tool.translation() = -kBoardCentreInBoard;
    if (!board_facing)
      board_to_tool =
          FromRotationVector(Eigen::Vector3d(0, kPi, 0), Eigen::Vector3d::Zero()) * board_to_tool;
    std::ostringstream distortion;
    for (std::size_t i = 0; i < kDistortion.size(); ++i) {
      distortion << (i ? ", " : "") << kDistortion[i];
    }
    WriteFile(Path("scenario.json"),
              R"({
  "tracker": {"model": "vega", "frame_rate_hz": 30},
  "seed": 5,
  "tools": [
    {"name": "Reference", "rom": ")" +
                  kRoms + R"(8700339.rom",
     "motion": {"type": "static", "pose": {"translation_mm": [0, 0, -1500]}}},
    {"name": "Board", "motion": {"type": "recorded", "file": "board-path.igs.mha",
                                 "transform": "BoardToTracker"}}
  ],
  "cameras": [{"name": "CamA", "pose": {"translation_mm": [0, 0, 0]},
               "width": 640, "height": 480, "fx": )" +
                  std::to_string(kFx) + R"(, "fy": )" + std::to_string(kFy) + R"(, "cx": )" +
                  std::to_string(kCx) + R"(, "cy": )" + std::to_string(kCy) + R"(,
               "distortion": [)" +
                  distortion.str() + R"(],
               "rate_hz": 10, "igtl_port": )" +
                  std::to_string(camera_port) +
                  R"(, "blur_px": 0.7, "noise_grey": 2}],
  "boards": [{"tool": "Board", "board": ")" +
                  kBoard + R"(", "board_to_tool": )" + JsonPose(board_to_tool) + R"(}]
})");
    // The camera device tracks a tag body (it needs one); the board scenario shows no tags.
    WriteFile(Path("reference-tags.json"), R"({"body": "ReferenceTags", "family": "tag36h11",
 "tags": [{"id": 0, "size_mm": 40, "translation_mm": [0, 0, 0], "rotation_deg": [0, 0, 0]}]})");
    WriteFile(Path("config.json"), R"({
  "server": {"bind_address": "127.0.0.1", "port": 18944, "control_secret": ")" +
                                       std::string(kSecret) + R"("},
  "devices": [{"name": "Tracker", "type": "ndi", "model": "vega", "transport": "tcp",
               "tcp": {"host": "127.0.0.1", "port": )" +
                                       std::to_string(sim_port) + R"(},
               "simulate": "scenario.json"},
              {"name": "CamA", "type": "camera",
               "camera": {"intrinsics": "calibrations/CamA-intrinsics.json",
                          "camera_frame": "CamA", "bodies": ["reference-tags.json"],
                          "source": {"type": "igtl", "host": "127.0.0.1", "port": )" +
                                       std::to_string(camera_port) + R"(,
                                     "device_name": "CamA"},
                          "frame_rate_hz": 10, "validity_s": 0.5}}],
  "tools": [{"name": "Reference", "device": "Tracker", "rom": ")" +
                                       kRoms + R"(8700339.rom"}],
  "publish": ["ReferenceToTracker"],
  "log": {"level": "warning"}
})");
    // --port 0: a free port (never the fixed ones other tests use).
    ASSERT_TRUE(server_.Start(Path("config.json"), dir_, 20)) << server_.Log();
    port_ = server_.port();
  }

  void StopServer() { server_.Stop(); }

  // ostnav-calibrate live camera against the server, bounded by `timeout` (coreutils).
  Outcome Wizard(const std::string& arguments) const {
    return test::RunProgram(
        "ostnav-calibrate live camera --server 127.0.0.1:" + std::to_string(port_) +
            " --secret-file " + Path("secret.txt").string() + " --camera CamA --board " + kBoard +
            " " + arguments,
        Path("wizard"), 90);
  }

  fs::path dir_;
  test::ServerProcess server_;
  int port_ = 0;
};

calibration::PinholeCamera TrueCamera() {
  calibration::PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = kFx;
  camera.fy = kFy;
  camera.cx = kCx;
  camera.cy = kCy;
  camera.distortion = kDistortion;
  return camera;
}

// The largest pixel difference between where the two cameras see the same rays, over a grid of
// pixels within `fraction` of the image's half diagonal from its centre: the distortion (and
// focal length, centre) compared where it matters, not coefficient by coefficient (k2 and k3
// trade off against each other outside the region the board covered).
double LargestPixelDifference(const calibration::PinholeCamera& truth,
                              const calibration::PinholeCamera& estimate, double fraction) {
  const double half_diagonal = std::hypot(truth.width / 2.0, truth.height / 2.0);
  std::vector<Eigen::Vector2d> pixels;
  for (int y = 0; y <= truth.height; y += 20) {
    for (int x = 0; x <= truth.width; x += 20) {
      if (std::hypot(x - truth.width / 2.0, y - truth.height / 2.0) <= fraction * half_diagonal) {
        pixels.emplace_back(x, y);
      }
    }
  }
  const std::vector<Eigen::Vector2d> ideal = truth.Undistort(pixels);
  double largest = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray((ideal[i].x() - truth.cx) / truth.fx,
                              (ideal[i].y() - truth.cy) / truth.fy, 1.0);
    largest = std::max(largest, (estimate.Project(ray) - pixels[i]).norm());
  }
  return largest;
}

// ------------------------------------------------------------------------------------------------

// Accepted: the new intrinsics file holds the scenario's camera within the tolerances below, the
// previous file kept beside it byte for byte.
TEST_F(CameraWizard, AcceptedSavesIntrinsicsNearTheScenarioCamera) {
  StartServer(/*board_facing=*/true);
  const Outcome o = Wizard("--views 12 --accept-rms-px 0.5 --timeout-s 45 --yes");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("step 1: hold the board chessboard:9x6:25 in front of camera CamA"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("board SEEN"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("] 12 of 12 views"), std::string::npos) << o.out;  // the progress bar
  EXPECT_NE(o.out.find("per-view RMS reprojection error"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("view_12.png"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("saved the intrinsics of CamA version 2"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("in force from the camera's next frame"), std::string::npos) << o.out;

  // The old file kept as it was; the new one is what the server's camera reads.
  EXPECT_EQ(ReadFile(IntrinsicsFile().string() + ".1"), kOldIntrinsics);
  const calibration::PinholeCamera saved = calibration::LoadIntrinsics(IntrinsicsFile());
  // Tolerances: a 640x480 camera from 12 noise-free-geometry views with 2 grey levels of noise
  // and 0.7 px blur; OpenCV's calibrateCamera recovers the focal lengths within a fraction of a
  // percent and the centre within a pixel or two.
  EXPECT_NEAR(saved.fx, kFx, 0.005 * kFx);
  EXPECT_NEAR(saved.fy, kFy, 0.005 * kFy);
  EXPECT_NEAR(saved.cx, kCx, 2.0);
  EXPECT_NEAR(saved.cy, kCy, 2.0);
  ASSERT_EQ(saved.distortion.size(), 5u);
  EXPECT_NEAR(saved.distortion[0], kDistortion[0], 0.03);
  // Where the board was (the inner 80 % of the half diagonal), the estimated camera sees every
  // ray within 3 px of the truth (measured: about 2 px, most of it the centre's offset of a
  // pixel or so, which a pose fitted through the same camera absorbs).
  const double difference_px = LargestPixelDifference(TrueCamera(), saved, 0.8);
  EXPECT_LT(difference_px, 3.0);
  std::cout << o.out << "[ measured ] camera wizard: fx " << saved.fx << " (true " << kFx
            << "), fy " << saved.fy << " (" << kFy << "), cx " << saved.cx << " (" << kCx
            << "), cy " << saved.cy << " (" << kCy << "), k1 " << saved.distortion[0] << " ("
            << kDistortion[0] << "), k2 " << saved.distortion[1] << " (" << kDistortion[1]
            << "); largest ray difference in the inner 80 %: " << difference_px << " px\n";
}

// Rejected (--no): the intrinsics file is byte-identical and no version was added.
TEST_F(CameraWizard, RejectedLeavesTheOldFileByteIdentical) {
  StartServer(/*board_facing=*/true);
  const Outcome o = Wizard("--views 10 --timeout-s 45 --no");
  ASSERT_EQ(o.exit_code, 3) << o.out << o.err;
  EXPECT_NE(o.out.find("rejected: nothing is saved"), std::string::npos) << o.out;
  EXPECT_EQ(ReadFile(IntrinsicsFile()), kOldIntrinsics);
  EXPECT_FALSE(fs::exists(IntrinsicsFile().string() + ".1"));
}

// The board's back to the camera: every frame without it; the capture times out and the wizard
// says the board was never found, saving nothing.
TEST_F(CameraWizard, BoardNeverSeenSaysSo) {
  StartServer(/*board_facing=*/false);
  const Outcome o = Wizard("--views 10 --timeout-s 8 --yes");
  ASSERT_EQ(o.exit_code, 2) << o.out << o.err;
  EXPECT_NE(o.out.find("board NOT SEEN"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("the board chessboard:9x6:25 was not found in any of the"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("frames of CamA"), std::string::npos) << o.out;
  EXPECT_EQ(ReadFile(IntrinsicsFile()), kOldIntrinsics);
  EXPECT_FALSE(fs::exists(IntrinsicsFile().string() + ".1"));
}

// Refusals: each is refused input (exit 2) with a message naming the problem, and nothing is
// saved. A camera the server does not have is refused by the server, which names the cameras it
// has; a board the calibration cannot parse and a view count outside 10..200 are refused by the
// wizard before it connects (no server, nothing rendered).
TEST_F(CameraWizard, UnknownCameraIsRefusedNamingTheServersCameras) {
  StartServer(/*board_facing=*/true);
  const Outcome o =
      test::RunProgram("ostnav-calibrate live camera --server 127.0.0.1:" + std::to_string(port_) +
                           " --secret-file " + Path("secret.txt").string() +
                           " --camera CamZ --board " + kBoard + " --timeout-s 5 --yes",
                       Path("wizard"), 30);
  EXPECT_EQ(o.exit_code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find("no camera device named 'CamZ' (cameras of this server: CamA)"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(ReadFile(IntrinsicsFile()), kOldIntrinsics);
  EXPECT_FALSE(fs::exists(IntrinsicsFile().string() + ".1"));
}

// The wizard with `arguments` and no server to reach (port 1): only a refusal before
// connecting can exit 2.
Outcome CameraWizardWithoutServer(const fs::path& dir, const std::string& arguments) {
  return test::RunProgram("ostnav-calibrate live camera --server 127.0.0.1:1 --secret-file " +
                              (dir / "secret.txt").string() + " --camera CamA " + arguments,
                          dir / "wizard", 30);
}

TEST_F(CameraWizard, BadBoardIsRefusedNamingIt) {
  const Outcome o = CameraWizardWithoutServer(dir_, "--board chessboard:9x6 --yes");
  EXPECT_EQ(o.exit_code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find("--board chessboard:9x6: expected"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("chessboard:COLSxROWS:SQUARE_MM"), std::string::npos) << o.err;
  const Outcome unknown = CameraWizardWithoutServer(dir_, "--board circles:4x11:20 --yes");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.out << unknown.err;
  EXPECT_NE(unknown.err.find("--board circles:4x11:20: unknown board kind 'circles'"),
            std::string::npos)
      << unknown.err;
  EXPECT_EQ(ReadFile(IntrinsicsFile()), kOldIntrinsics);
}

TEST_F(CameraWizard, ViewsOutsideTenTo200AreRefused) {
  for (const char* views : {"9", "201", "0", "12.5", "many"}) {
    const Outcome o = CameraWizardWithoutServer(
        dir_, std::string("--board ") + kBoard + " --views " + views + " --yes");
    EXPECT_EQ(o.exit_code, 2) << views << ": " << o.out << o.err;
    EXPECT_NE(
        o.err.find(std::string("--views: expected an integer from 10 to 200, got '") + views + "'"),
        std::string::npos)
        << o.err;
  }
  EXPECT_EQ(ReadFile(IntrinsicsFile()), kOldIntrinsics);
}

}  // namespace
}  // namespace ostnav
